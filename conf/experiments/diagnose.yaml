# @package _global_
# Diagnostics of a trained actor-critic: python -m uav_torchrl.experiments.diagnose checkpoint=PATH
defaults:
  - /diagnose_schema
  - /env: default
  - /run_folder
  - _self_
hydra:
  job:
    name: diagnose
  run:
    dir: outputs/experiments/diagnose/${now:%Y-%m-%d_%H-%M-%S}
