# The default environment: the paper's (uav_torchrl.envs.EnvConfig, env=paper) with the inputs, filter and reward
# that the study (docs/study.md) found to help. Every key here is beyond the paper; the paper's value in brackets.
defaults:
  - schema
  - _self_
k1: 0.0                      # no search reward [200]: the default trains on what is measured, r = r2 + r4
k3: 0.0                      # no target-loss penalty [25]
sweep_cue: true              # the bearing phi_s to the coverage sweep's current waypoint in the state [false]
sweep_regions: 1             # the cue sweeps one serpentine over the whole map [2: the planner's 2 x 2 sub-regions]
planner_regions: 2           # the coverage planner baseline keeps the paper's 2 x 2 sub-regions [0: follow sweep_regions]
density_patch: 5             # a 5 x 5 body-frame sample of the information density, d_0 .. d_24, in the state [0]
coverage_patch: true         # the density patch also carries its seen-ever flags [false]
obstacle_bearing_power: 2.0  # phi_o to the d^-2 weighted mean of the obstacle cells within R, no flip in corners [0]
shield_horizon: 2            # the safety filter on the heading rate, 2 steps ahead [0: none]
