# @package _global_
# Figures 8 and 10: python -m uav_torchrl.experiments.fig8_10_search [profile=full] [checkpoint=PATH]
defaults:
  - /fig8_10_search_schema
  - /env: default
  - /run_folder
  - /state: null         # (these three: composed by preset=paper, used by the experiment's trainings)
  - /predict: null
  - /algo: null
  - /preset: null        # preset=paper: the paper's set-up
  - _self_
profiles:
  quick:
    speeds: [0.5, 0.75]
    episodes: 8
    train: {episodes: 2, overrides: {env.max_steps: 100, warmup_frames: 100, predict.refit_every: 1}}
  full:
    speeds: [0.0, 0.25, 0.5, 0.75, 1.0, 1.5]
    episodes: 200
    train: {episodes: 30}
hydra:
  job:
    name: fig8_10_search
  run:
    dir: outputs/experiments/fig8_10_search/${profile}/${now:%Y-%m-%d_%H-%M-%S}
