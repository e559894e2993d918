# Evaluate a policy or a checkpoint on a fixed, seeded suite of worlds:
#   python -m uav_torchrl.evaluate policy=cpp episodes=100 env.size=150 [preset=paper]
# The run keys and their defaults: uav_torchrl.config.EvaluateConfig.
defaults:
  - evaluate_schema
  - env: default
  - state: null          # (these three: composed by preset=paper, read by a training only)
  - predict: null
  - algo: null
  - preset: null         # preset=paper: the paper's env (only a training reads the preset's other groups)
  - run_folder
  - _self_
hydra:
  run:
    dir: outputs/evaluate/${policy}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/evaluate/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
