# python -m uav_torchrl.train [algo=kbddpg] [episodes=100] [env.size=200] ...
defaults:
  - env: default
  - state: default
  - algo: kbddpg
  - predict: default
  - preset: null         # preset=paper: the paper as written (conf/preset/paper.yaml)
  - run_folder
  - _self_
episodes: 20            # training episodes (the paper: 100); the default is a short run (the actor moves from episode 12)
num_envs: 1             # worlds stepped together (the paper trains one at a time)
seed: 0
frames_per_batch: 50    # env steps collected between update rounds
updates_per_frame: 1    # gradient updates per collected env step (Algorithm 1: one per step); fractions allowed (0.25: one per 4 steps)
batch_size: 256
device: cpu             # cpu | cuda | cuda:N | auto (CUDA when present): env, networks, replay buffer (the GP stays on the CPU)
adam: fused             # torch.optim.Adam kernel: fused (default; ~4x faster optimiser steps here) | foreach | for_loop
buffer_size: 100000
warmup_frames: 500      # frames collected before the first update
checkpoint_every: 10    # episodes between checkpoints (outputs/.../checkpoint.pt, written atomically)
resume: null            # path of a checkpoint.pt to continue from (same algo/env/state/predict config)
use_predictor: true     # Sec 3.3: GP fill of the lost target's position (predict.* keys), refitted between episodes
eval_every: 5           # episodes between evaluations on the fixed suite (eval.csv); 0 = off
eval_episodes: 16       # worlds in that suite
eval_suite_seed: 1000   # its seed (the uav_torchrl.evaluate default: the same worlds)
final_eval_episodes: 32 # at the end: the starting and the trained actor on this many suite worlds (before_after.json); 0 = off
logger: csv             # csv | tensorboard | wandb | none: TorchRL logger under <run>/logs (episodes.csv is always written)
wandb_online: false     # wandb runs offline (no network needed) unless true
progress: true          # tqdm progress bar over episodes
flush_denormal: true    # flush float32 denormals to zero while training (decaying Adam moments made fused Adam ~5x slower; same results)
hydra:
  run:
    dir: outputs/train/${algo.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/train/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
