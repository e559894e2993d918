# @package _global_
# Figures 11/12: python -m uav_torchrl.experiments.fig11_12_training [profile=full] [sweep_dir=PATH]
defaults:
  - /env: default
  - /run_folder
  - _self_
profile: quick
sweep_dir: null         # a `train --multirun` sweep folder to aggregate instead of training here (a path or a list of paths)
algos: [kbddpg, ddpg, ddpgfd, kan_ddpg]
smooth: 5               # moving-average window (episodes) of the plotted curves
profiles:
  quick:
    seeds: [0, 1]
    episodes: 2
    overrides: {env.max_steps: 30, warmup_frames: 32, batch_size: 32, frames_per_batch: 20, algo.actor_delay_frames: 0}
  full:
    seeds: [0, 1, 2, 3, 4]
    episodes: 100
hydra:
  job:
    name: fig11_12_training
  run:
    dir: outputs/experiments/fig11_12_training/${profile}/${now:%Y-%m-%d_%H-%M-%S}
