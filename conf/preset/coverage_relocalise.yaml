# @package _global_
# Beyond the paper (issue 12, docs/learning.md "Thirtieth round", session 33), over +preset=coverage_pursuit: a
# prediction that ends without a sighting hands over to an outward spiral round its last point (rings 15 cells apart,
# up to 150 steps), flown by the prior as a prediction. Evaluate with the filter (env.shield_horizon=3): session 32's
# five coverage_pursuit agents flown with it hold the target as the oracle would after their first sighting.
# python -m uav_torchrl.train +preset=coverage_relocalise [seed=S ...]
defaults:
  - coverage_pursuit
  - _self_
predict:
  relocalise_steps: 150
  relocalise_spacing: 15.0
