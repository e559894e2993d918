# @package _global_
# Figures 13/14: python -m uav_torchrl.experiments.fig13_14_scenarios [profile=full] [checkpoint=PATH]
defaults:
  - /env: default
  - /run_folder
  - _self_
profile: quick
checkpoint: null        # a training checkpoint.pt; null = train one with the profile's train block
obstacles: [2, 3, 4, 5] # Fig 13 (size 125)
fig13_steps: 300        # Fig 13: T
sizes: [100, 150, 200, 300]     # Fig 14
size_steps: [300, 300, 500, 700] # Fig 14: T per size (Sec 4.4)
suite_seed: 4000
profiles:
  quick:
    episodes: 2
    train: {episodes: 2, overrides: {env.max_steps: 100, warmup_frames: 100}}
  full:
    episodes: 100
    train: {episodes: 30}
hydra:
  job:
    name: fig13_14_scenarios
  run:
    dir: outputs/experiments/fig13_14_scenarios/${profile}/${now:%Y-%m-%d_%H-%M-%S}
