# @package _global_
# Beyond the paper (issue 12, docs/learning.md "Twenty-ninth round", session 32), over +preset=coverage_reward: the
# safety filter in training (env.shield_horizon=2, session 24) and a prior that leaves most of the avoidance to it
# while the target is known (seen or predicted): the avoidance weight is 10 (1 - sqrt(rho_o / R)) then, full
# (10, the paper's) while no target is known. Evaluate with the filter too (env.shield_horizon=3: no collision in 5
# seeds; 2, as trained: 5 of 500 held-out worlds): without it this prior flies into walls while tracking.
# python -m uav_torchrl.train +preset=coverage_pursuit [seed=S ...]
defaults:
  - coverage_reward
  - _self_
env:
  shield_horizon: 2
algo:
  prior: "phi_g - 10*phi_o + 10*phi_o*target_visible*sqrt(rho_o)"
