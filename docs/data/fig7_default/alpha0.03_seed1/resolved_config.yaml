env:
  size: 125
  uav_speed: 3.0
  omega_max: 1.0
  fov_radius: 12.0
  alpha: 0.03
  max_steps: 500
  k1: 0.0
  k2: 5.0
  k3: 0.0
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
  sweep_cue: true
  sweep_regions: 1
  planner_regions: 2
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
  name: kbddpg
  prior: phi_g - 10*phi_o*target_visible*(1 - sqrt(rho_o)) + 2*phi_s
  extra_nodes: 2
  kan_impl: lean
  lr_actor: 0.0005
  lr_critic: 0.002
  betas:
  - 0.9
  - 0.999
  gamma: 0.9
  tau: 0.005
  critic_cells:
  - 512
  - 512
  sigma_init: 0.3
  sigma_end: 0.05
  annealing_steps: 20000
  actor_delay_frames: 5000
  seed: 1
  reward_scale: 0.05
  critic_activation: relu
  correction_gate: search
  loss: ddpg
  policy_delay: 1
  policy_noise: 0.2
  noise_clip: 0.5
  prior_weight: 0.3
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
episodes: 100
num_envs: 1
seed: 1
frames_per_batch: 50
updates_per_frame: 1
batch_size: 256
device: cpu
adam: fused
buffer_size: 100000
warmup_frames: 500
checkpoint_every: 10
resume: null
use_predictor: true
eval_every: 5
eval_episodes: 16
eval_suite_seed: 1000
final_eval_episodes: 32
logger: csv
wandb_online: false
progress: false
flush_denormal: true
