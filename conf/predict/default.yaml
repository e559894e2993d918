# The default GP predictor: the paper's (predict=paper) with two hand-overs beyond the paper when a prediction
# cannot start or has ended (the paper's value in brackets: the UAV searches).
defaults:
  - schema
  - _self_
fallback_steps: 20         # a loss the GP cannot plan (short track, unfitted GP) is predicted 20 steps at constant velocity [0]
relocalise_steps: 150      # a prediction that ends unseen hands over to an outward spiral round its last point, up to 150 steps [0]
relocalise_spacing: 15.0   # cells between the spiral's rings [20]
