# python -m uav_torchrl.train [algo=kbddpg] [episodes=100] [env.size=200] ...
defaults:
  - env: default
  - state: default
  - algo: kbddpg
  - _self_
episodes: 10            # training episodes (the paper: 100); the default is a short run
num_envs: 1             # worlds stepped together (the paper trains one at a time)
seed: 0
frames_per_batch: 50    # env steps collected between update rounds
updates_per_frame: 1    # gradient updates per collected env step (Algorithm 1: one per step)
batch_size: 256
buffer_size: 100000
warmup_frames: 500      # frames collected before the first update
checkpoint_every: 10    # episodes between checkpoints (outputs/.../checkpoint.pt, written atomically)
resume: null            # path of a checkpoint.pt to continue from
hydra:
  run:
    dir: outputs/train/${algo.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/train/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
