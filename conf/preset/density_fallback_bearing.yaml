# @package _global_
# Beyond the paper (issue 12, docs/learning.md "Sixth round"): +preset=density_fallback plus an obstacle bearing
# phi_o that does not flip between the two walls of a corner (the d^-2 weighted mean direction of the obstacle
# cells within R). python -m uav_torchrl.train +preset=density_fallback_bearing [algo=kbddpg ...]
env:
  density_patch: 5              # 5 x 5 body-frame sample of the information density (d_0 .. d_24 in the state)
  obstacle_bearing_power: 2.0   # the paper: 0 (phi_o to the nearest obstacle cell)
algo:
  gamma: 0.9                    # Table 1: 0.99
predict:
  fallback_steps: 20            # the paper: 0 (a loss after a short track goes straight to search)
