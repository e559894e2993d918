# The environment of the session-18 default (sessions 18-35; env=session18 runs their commands as measured): the
# paper's (conf/env/paper.yaml, = uav_torchrl.envs.EnvConfig's defaults) plus the two env changes of the issue 12 study
# that default's KbDDPG was trained with (docs/learning.md). The default (conf/env/default.yaml) builds on it.
defaults:
  - paper
  - _self_
density_patch: 5              # beyond the paper (session 5): a 5 x 5 body-frame sample of the information density, d_0 .. d_24 in the state (paper: 0)
obstacle_bearing_power: 2.0   # beyond the paper (session 8): phi_o to the d^-2 weighted mean of the obstacle cells within R, no flip in corners (paper: 0, the nearest cell)
