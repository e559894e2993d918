# The default environment (since session 45): the session-36 environment (conf/env/session36.yaml: the paper's plus the
# issue 12 study's density patch, weighted obstacle bearing, seen-ever flags, safety filter and sweep cue) trained on a
# reward of the measured quantity only (docs/learning.md "Thirty-fifth" and "Thirty-sixth round", sessions 44-45): r =
# r2 + r4, k2 per step with the target in view and -k4 on a collision. Every algorithm trains, and every policy is
# evaluated, in it; only the reward differs from env=session36, so tracking steps, collisions and search read the same
# in both. env=paper drops every study key; env=session36 and env=session18 keep theirs.
defaults:
  - session36
  - _self_
k1: 0.0                       # beyond the paper (session 44): no search reward (paper: 200)
k3: 0.0                       # beyond the paper (session 44): no target-loss penalty (paper: 25)
k5: 0.0                       # beyond the paper (session 44): no coverage reward (session 36: 5; paper: 0)
