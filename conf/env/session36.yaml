# The environment of the session-36 default (sessions 36-44; env=session36 runs their evaluation commands as measured):
# the paper's (conf/env/paper.yaml, = uav_torchrl.envs.EnvConfig's defaults) plus the env changes of the issue 12 study
# that default's KbDDPG was trained with (docs/learning.md): the session-18 environment (conf/env/session18.yaml: the
# density patch and the weighted obstacle bearing) plus the keys below. The default (conf/env/default.yaml) builds on it.
defaults:
  - session18
  - _self_
k5: 5.0                       # beyond the paper (session 23): a reward for cells first seen (paper: 0)
coverage_patch: true          # beyond the paper (session 23): the density patch also carries its seen-ever flags
shield_horizon: 2             # beyond the paper (session 24): the safety filter on the heading rate (paper: 0, none; the study evaluates with 3)
sweep_cue: true               # beyond the paper (session 16): the bearing phi_s to the coverage sweep's waypoint in the state
sweep_regions: 1              # session 34: the cue sweeps one serpentine over the whole map
planner_regions: 2            # session 36: the coverage planner baseline keeps the paper's 2 x 2 sub-regions
