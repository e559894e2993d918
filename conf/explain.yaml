# Read a trained KAN actor back as a formula: python -m uav_torchrl.explain checkpoint=PATH
# The run keys and their defaults: uav_torchrl.config.ExplainConfig.
defaults:
  - explain_schema
  - env: default
  - state: null          # (these three: composed by preset=paper, read by a training only)
  - predict: null
  - algo: null
  - preset: null
  - run_folder
  - _self_
hydra:
  run:
    dir: outputs/explain/${now:%Y-%m-%d_%H-%M-%S}
