# The default environment (since session 36): the paper's (conf/env/paper.yaml, = uav_torchrl.envs.EnvConfig's defaults)
# plus the env changes of the issue 12 study that the default KbDDPG is trained with (docs/learning.md; every algorithm
# trains and every policy is evaluated in it). env=paper drops them; env=session18 is the default of sessions 18-35.
defaults:
  - paper
  - _self_
density_patch: 5              # beyond the paper (session 5): a 5 x 5 body-frame sample of the information density, d_0 .. d_24 in the state (paper: 0)
obstacle_bearing_power: 2.0   # beyond the paper (session 8): phi_o to the d^-2 weighted mean of the obstacle cells within R, no flip in corners (paper: 0, the nearest cell)
k5: 5.0                       # beyond the paper (session 23): a reward for cells first seen (paper: 0)
coverage_patch: true          # beyond the paper (session 23): the density patch also carries its seen-ever flags
shield_horizon: 2             # beyond the paper (session 24): the safety filter on the heading rate (paper: 0, none; the study evaluates with 3)
sweep_cue: true               # beyond the paper (session 16): the bearing phi_s to the coverage sweep's waypoint in the state
sweep_regions: 1              # session 34: the cue sweeps one serpentine over the whole map
planner_regions: 2            # session 36: the coverage planner baseline keeps the paper's 2 x 2 sub-regions
