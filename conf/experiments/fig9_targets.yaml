# @package _global_
# Figure 9: python -m uav_torchrl.experiments.fig9_targets [profile=full]
defaults:
  - /env: default
  - _self_
profile: quick
profiles:
  quick: {targets: 100, steps: 300}
  full: {targets: 1000, steps: 500}
seed: 5
hydra:
  job:
    name: fig9_targets
  run:
    dir: outputs/experiments/fig9_targets/${profile}/${now:%Y-%m-%d_%H-%M-%S}
