# @package _global_
# Beyond the paper (issue 12, docs/learning.md "Thirty-second round", sessions 35-36): +preset=sweep_relocalise with the
# prior held only until the episode's first sighting (algo.correction_gate=search): the search is the compiled sweep,
# and after the first sighting the learned correction acts everywhere, the safety filter avoiding. The first arm whose
# training lifts a ~300 start (5 seeds, held out: 313.1 [310.1, 316.2] against its start's 307.8). Evaluate with the
# filter (env.shield_horizon=3). The default of sessions 36-44 (its env is env=session36; planner_regions: the coverage
# planner baseline keeps the paper's 2 x 2 sub-regions while the cue sweeps one).
# python -m uav_torchrl.train +preset=sweep_learned_tracking [seed=S ...]
defaults:
  - sweep_relocalise
  - _self_
env:
  planner_regions: 2
algo:
  correction_gate: search
