# Roll the batched env out under a simple policy, print metrics, save a picture of world 0's episode:
#   python -m uav_torchrl.rollout num_envs=64 env.size=200 [preset=paper]
# The run keys and their defaults: uav_torchrl.config.RolloutConfig.
defaults:
  - rollout_schema
  - env: default
  - state: null          # (these three: composed by preset=paper, read by a training only)
  - predict: null
  - algo: null
  - preset: null
  - run_folder
  - _self_
hydra:
  run:
    dir: outputs/rollout/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/rollout/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
