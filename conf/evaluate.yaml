# Evaluate a policy on a fixed, seeded suite of worlds:
#   python -m uav_torchrl.evaluate policy=cpp episodes=100 env.size=150
defaults:
  - env: default
  - run_folder
  - _self_
policy: prior           # prior | cpp | random_walk | straight | oracle (the prior on the true target bearing: a tracking ceiling, reads ground truth)
checkpoint: null        # a training checkpoint.pt: evaluate its trained actor instead of `policy`
episodes: 100           # episodes (one world each) in the suite
batch_size: 128         # worlds stepped together; the suite does not depend on it
suite_seed: 1000        # seeds the suite: every policy sees the same maps, starts and target paths
relocalise_window: 20   # a loss counts as re-localised if the target is seen again within this many steps
k_p: 10.0               # prior policy's avoidance coefficient (Table 1)
planner_k_p: 10.0       # the coverage planner's avoidance weight (policy=cpp only; 0 with env.shield_horizon > 0: the safety filter alone avoids)
pictures: 3             # episode pictures of the first worlds
video: 0                # episode videos of the first this many worlds (needs the video extra)
video_format: mp4       # mp4 (imageio-ffmpeg) | gif (Pillow)
progress: true          # tqdm progress bar
hold_prior: 0           # beyond the paper, kbddpg checkpoint: fly the prior while the target is known and K steps after it was last seen (0 = as trained)
actor_weights: auto     # with a checkpoint: auto (its weight average where trained with algo.actor_average > 0, else its last actor) | last | average
after_sighting: policy  # beyond the paper, a ceiling: oracle = from each episode's first sighting on, fly the oracle (true target bearing, k_p) instead; the policy keeps its own search
relocalise_steps: null  # with a checkpoint trained with the predictor: override its predict.relocalise_steps (beyond the paper: the spiral after a prediction ends; null = as trained)
relocalise_spacing: null  # likewise predict.relocalise_spacing (cells between the spiral's rings)
compare_start: false    # with a kbddpg checkpoint: also fly its start (the prior behind its GP), paired (before_after.json)
device: cpu             # cpu | cuda | cuda:N | auto (CUDA when present): env and actor run there
hydra:
  run:
    dir: outputs/evaluate/${policy}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/evaluate/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
