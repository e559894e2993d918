# The environment exactly as Feng et al. (2025) give it (env=paper): the fields of uav_torchrl.envs.EnvConfig (a test keeps
# the two identical). "Table 1" marks the paper's values; the rest are our documented choices.
size: 125               # Table 1 M: world is an M x M grid of cells, centres at integer (x, y)
uav_speed: 3.0          # Table 1 v: UAV speed (cells per unit time)
omega_max: 1.0          # Table 1: heading-rate action omega in [-omega_max, omega_max] (rad per unit time)
fov_radius: 12.0        # Table 1 R: FOV = cells with squared distance to the UAV <= R^2
alpha: 0.015            # Table 1: decay coefficient of the information correlation density, in [0, 1]
max_steps: 500          # Table 1 T: episode length; truncated=True at step T
k1: 200.0               # Table 1: search reward r1 = k1 * (H_t - H_{t-1})
k2: 5.0                 # Table 1: tracking reward r2 = k2 while the target is observed
k3: 25.0                # Table 1: loss penalty r3 = -k3 on the step the target is lost
k4: 200.0               # Table 1: collision penalty r4 = -k4 (leaving the map or entering an obstacle)
k5: 0.0                 # beyond the paper: coverage reward r5 = k5 * cells first seen this step / (2 R v dt); 0 = the paper
k6: 0.0                 # beyond the paper (needs sweep_cue): r6 = k6 * approach to the sweep cue's waypoint / (v dt), target out of view; 0 = the paper
history_length: 100     # Sec 4.1: UAV positions kept for the state extractor (uav_history)
dt: 1.0                 # integration step of both unicycle models (paper leaves it open)
action_accel: false     # true: action = (omega, a), v_{t+1} = v_t + a dt (the paper's full model)
accel_max: 0.5          # |a| bound when action_accel is true
speed_range: [1.0, 5.0] # UAV speed clamp when action_accel is true
num_obstacles: 4        # |Z|: random irregular (star-shaped) polygons per world; 0 = none
obstacle_radius: [5.0, 12.0]   # vertex distance range from a polygon's centre (cells)
num_occlusions: 3       # |B|: line-of-sight occlusion polygons per world (passable, block sensing)
occlusion_radius: [6.0, 12.0]
polygon_vertices: 7     # vertices per polygon (angles jittered, radii random)
obstacle_gap: 6.0       # free corridor kept between obstacles' bounding circles (cells)
placement_tries: 200    # candidate centres per obstacle (x 20 redraws) before a ValueError
start_clearance: 6.0    # UAV starts at least this far from any obstacle cell and the map border
sigma_g: 0.05           # std of Gaussian noise on (rho_g, phi_g), Sec 2.1 n_g ~ N(0, sigma_g^2 I)
sigma_o: 0.05           # std of Gaussian noise on (rho_o, phi_o), Sec 2.1 n_o ~ N(0, sigma_o^2 I)
target_speed: 0.5       # initial target speed; speed stays in [0, 2 * target_speed] (Fig 8/10 vary it)
target_controls:        # set L of (acceleration, heading rate) controls of the target's Markov chain
  - [0.0, 0.0]
  - [0.0, 0.15]
  - [0.0, -0.15]
  - [0.0, 0.4]
  - [0.0, -0.4]
target_p_l: 0.9         # p_l: probability of keeping the current control (others share 1 - p_l)
target_lookahead: 4.0   # velocity-obstacle horizon: the target keeps this free distance ahead (cells)
compile_fov: false       # torch.compile the per-step FOV kernel: ~1.5x faster steps after ~20 s compiling
map_bank: 0              # > 0: draw this many maps (obstacles, occlusions) once and reuse them on resets: cheaper resets, fewer maps; not with the evaluation suite
# beyond the paper: a search cue from the information density; 0 = off (the paper)
search_block: 0          # > 0: emit search_obs = bearing phi_s to the least-visited block of this side (cells)
search_distance_weight: 0.3  # block score: mean density / uniform + this * distance / size
search_score: density    # beyond the paper: unseen = score a block by its seen-ever share instead of its density
sweep_cue: false         # beyond the paper: true = emit search_obs as the bearing phi_s to the coverage planner's current waypoint
sweep_until: always      # with sweep_cue: first_sighting = the cue is 0 once the target has been seen this episode
sweep_from_step: 0       # with sweep_cue: T > 0 = the cue is 0 before step T, the sweep restarts at step T
sweep_skip_covered: 0.0  # with sweep_cue: q > 0 = the cursor skips waypoints whose lanes' sample points are >= q covered
sweep_regions: 2         # sub-regions per side of the sweep, the cue's and the coverage planner's (1 = one serpentine over the whole map)
planner_regions: 0       # the coverage planner's sub-regions per side instead of sweep_regions (0: follow sweep_regions)
privileged_blocks: 0      # > 0 (beyond the paper): emit privileged_obs for an asymmetric critic (algo.critic_privileged)
privileged_coverage: false  # privileged_obs also carries each block's share of never-seen cells (needs privileged_blocks)
# beyond the paper: the local information density in the actor's state; 0 = off (the paper)
density_patch: 0          # K > 0: emit density_obs, Phi * A / (1 + Phi * A) on a K x K body-frame grid; state entries d_0 ..
density_patch_span: 2.0   # the grid spans +- this many FOV radii ahead/behind and left/right
coverage_patch: false     # density_obs also carries the K x K seen-ever flags of the same grid (1 seen, off-map or obstacle)
# beyond the paper: phi_o to the d^-p weighted mean of the obstacle cells within R (no flip in a corner)
obstacle_bearing_power: 0.0  # 0 = the paper: phi_o is the bearing of the nearest obstacle cell
# beyond the paper: a safety filter on the heading rate; 0 = off (the paper)
shield_horizon: 0         # H > 0: fly the nearest rate whose constant-rate arc stays clear of obstacles and the border for H steps (H v dt <= fov_radius)
shield_rates: 11          # with shield_horizon: candidate rates evenly spread over [-omega_max, omega_max], beside the commanded one
