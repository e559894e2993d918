# @package _global_
# Figure 7: python -m uav_torchrl.experiments.fig7_alpha [profile=full] [sweep_dir=PATH]
defaults:
  - /fig7_alpha_schema
  - /env: default
  - /run_folder
  - /state: null         # (these three: composed by preset=paper, used by the experiment's trainings)
  - /predict: null
  - /algo: null
  - /preset: null        # preset=paper: the paper's set-up
  - _self_
profiles:
  quick:
    alphas: [0.005, 0.015, 0.03]
    seeds: [0]
    train_episodes: 2
    episodes: 4
    overrides: {env.max_steps: 60, warmup_frames: 50, batch_size: 32, frames_per_batch: 20}
  full:
    alphas: [0.005, 0.01, 0.015, 0.02, 0.03]
    seeds: [0, 1, 2]
    train_episodes: 100
    episodes: 100
hydra:
  job:
    name: fig7_alpha
  run:
    dir: outputs/experiments/fig7_alpha/${profile}/${now:%Y-%m-%d_%H-%M-%S}
