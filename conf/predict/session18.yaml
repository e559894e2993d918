# The predictor of the session-18 default (sessions 18-35; predict=session18): the paper's GP (conf/predict/paper.yaml)
# plus the issue 12 study's constant-velocity fallback (docs/learning.md, fifth round). predict=paper drops it; the
# default (conf/predict/default.yaml) builds on it.
defaults:
  - paper
  - _self_
fallback_steps: 20   # beyond the paper (session 7): a loss the GP cannot plan (short track, unfitted GP) is predicted 20 steps at constant velocity (paper: 0, search)
