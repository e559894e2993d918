# The predictor of the session-18 default (kept so every command written in sessions 18-35 reproduces: put env=session18 state=session18 predict=session18 algo=kbddpg_s18 in front of it, or +preset=session18_default).
# Then the default predictor: the paper's GP (conf/predict/paper.yaml) plus the issue 12 study's constant-velocity
# fallback (docs/learning.md, fifth round). predict=paper drops it.
defaults:
  - paper
  - _self_
fallback_steps: 20   # beyond the paper (session 7): a loss the GP cannot plan (short track, unfitted GP) is predicted 20 steps at constant velocity (paper: 0, search)
