env:
  size: 125
  uav_speed: 3.0
  omega_max: 1.0
  fov_radius: 12.0
  alpha: 0.015
  max_steps: 500
  k1: 200.0
  k2: 5.0
  k3: 25.0
  k4: 200.0
  k5: 0.0
  history_length: 100
  dt: 1.0
  action_accel: false
  accel_max: 0.5
  speed_range:
  - 1.0
  - 5.0
  num_obstacles: 4
  obstacle_radius:
  - 5.0
  - 12.0
  num_occlusions: 3
  occlusion_radius:
  - 6.0
  - 12.0
  polygon_vertices: 7
  obstacle_gap: 6.0
  placement_tries: 200
  start_clearance: 6.0
  sigma_g: 0.05
  sigma_o: 0.05
  target_speed: 0.5
  target_controls:
  - - 0.0
    - 0.0
  - - 0.0
    - 0.15
  - - 0.0
    - -0.15
  - - 0.0
    - 0.4
  - - 0.0
    - -0.4
  target_p_l: 0.9
  target_lookahead: 4.0
  compile_fov: false
  map_bank: 0
  sweep_cue: false
  sweep_regions: 2
  planner_regions: 0
  density_patch: 5
  density_patch_span: 2.0
  coverage_patch: true
  obstacle_bearing_power: 2.0
  shield_horizon: 2
  shield_rates: 11
state:
  w0: 1
  d: 4
  u: 3
  num_windows: 12
  normalise: true
  frame: body
  search_flag: true
algo:
  name: ppo
  actor: kan_prior
  prior: phi_g - 10*phi_o
  extra_nodes: 2
  seed: 2
  actor_cells:
  - 128
  - 128
  critic_cells:
  - 128
  - 128
  init_std: 0.2
  lr: 0.0003
  gamma: 0.99
  gae_lambda: 0.95
  clip_epsilon: 0.2
  entropy_coeff: 0.0
  critic_coeff: 0.5
  max_grad_norm: 0.5
  rollout_steps: 32
  epochs: 4
  minibatch_size: 512
  reward_scale: 0.01
predict:
  w: 20
  m: 10
  m_max: 20
  max_episodes: 50
  sigma_thresh: 36.0
  lengthscale: null
  noise: null
  learn_subset: 200
  learn_iters: 20
  fit_pairs: 1500
  refit_every: 10
  accel_window: 7
  velocity_window: 4
  fallback_steps: 20
  relocalise_steps: 150
  relocalise_spacing: 15.0
overwrite: false
episodes: 5120
num_envs: 256
seed: 2
frames_per_batch: 50
updates_per_frame: 1.0
batch_size: 256
device: cpu
adam: fused
buffer_size: 100000
warmup_frames: 500
checkpoint_every: 2560
resume: null
use_predictor: true
eval_every: 2560
eval_episodes: 32
eval_suite_seed: 1000
final_eval_episodes: 100
logger: csv
wandb_online: false
progress: false
flush_denormal: true
