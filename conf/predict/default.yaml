# The default predictor (since session 36): the session-18 one (conf/predict/session18.yaml: the paper's GP plus the
# constant-velocity fallback) plus the outward spiral once a prediction ends. predict=paper drops both.
defaults:
  - session18
  - _self_
relocalise_steps: 150  # beyond the paper (session 33): an outward spiral round the last prediction, up to 150 steps (paper: 0, search)
relocalise_spacing: 15.0  # cells between the spiral's rings
