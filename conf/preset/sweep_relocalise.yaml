# @package _global_
# Beyond the paper (issue 12, docs/learning.md "Thirty-first round", session 34), over +preset=coverage_relocalise: the
# search is the coverage planner's sweep (one serpentine of lanes over the whole map) compiled into the prior, with no
# avoidance term while no target is known (the safety filter avoids), and held there by the correction gate until the
# first sighting; while the target is known the prior is coverage_pursuit's. Evaluate with the filter
# (env.shield_horizon=3). The same search as `evaluate policy=cpp planner_k_p=0 env.sweep_regions=1 env.shield_horizon=3`.
# python -m uav_torchrl.train +preset=sweep_relocalise [seed=S ...]
defaults:
  - coverage_relocalise
  - _self_
env:
  sweep_cue: true
  sweep_regions: 1
state:
  search_flag: true
algo:
  prior: "phi_g - 10*phi_o*target_visible*(1 - sqrt(rho_o)) + 2*phi_s"
  correction_gate: target_obstacle_search
