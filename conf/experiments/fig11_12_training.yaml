# @package _global_
# Figures 11/12: python -m uav_torchrl.experiments.fig11_12_training [profile=full] [sweep_dir=PATH]
defaults:
  - /fig11_12_training_schema
  - /env: default
  - /run_folder
  - /state: null         # (these three: composed by preset=paper, used by the experiment's trainings)
  - /predict: null
  - /algo: null
  - /preset: null        # preset=paper: the paper's set-up
  - _self_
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
