# The default predictor: the paper's GP (conf/predict/paper.yaml) plus the issue 12 study's constant-velocity
# fallback (docs/learning.md, fifth round). predict=paper drops it.
defaults:
  - paper
  - _self_
fallback_steps: 20   # beyond the paper (session 7): a loss the GP cannot plan (short track, unfitted GP) is predicted 20 steps at constant velocity (paper: 0, search)
relocalise_steps: 150  # beyond the paper (session 33): an outward spiral round the last prediction, up to 150 steps (paper: 0, search)
relocalise_spacing: 15.0  # cells between the spiral's rings
