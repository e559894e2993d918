# @package _global_
# Figure 9: python -m uav_torchrl.experiments.fig9_targets [profile=full]
defaults:
  - /fig9_targets_schema
  - /env: paper             # the paper's environment: this figure does not depend on a trained agent
  - /run_folder
  - _self_
profiles:
  quick: {targets: 100, steps: 300}
  full: {targets: 1000, steps: 500}
hydra:
  job:
    name: fig9_targets
  run:
    dir: outputs/experiments/fig9_targets/${profile}/${now:%Y-%m-%d_%H-%M-%S}
