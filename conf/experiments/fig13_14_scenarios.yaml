# @package _global_
# Figures 13/14: python -m uav_torchrl.experiments.fig13_14_scenarios [profile=full] [checkpoint=PATH]
defaults:
  - /fig13_14_scenarios_schema
  - /env: default
  - /run_folder
  - /state: null         # (these three: composed by preset=paper, used by the experiment's trainings)
  - /predict: null
  - /algo: null
  - /preset: null        # preset=paper: the paper's set-up
  - _self_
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
