# @package _global_
# Beyond the paper (issue 12, docs/learning.md "Thirty-fifth round" and "Thirty-sixth round", sessions 44-45): the
# session-36 default's arm (+preset=sweep_learned_tracking) trained on a reward that pays only for what is measured: r =
# r2 + r4, k2 per step with the target in view and -k4 on a collision. The search (k1), target-loss (k3) and new-ground
# (k5) terms are 0 in training. The default since session 45 (5 seeds held out: 317.9 [315.3, 320.6] against its starts'
# 307.9): the default composes exactly to it (tests/test_config.py).
# python -m uav_torchrl.train +preset=tracking_reward [seed=S ...]
defaults:
  - sweep_learned_tracking
  - _self_
env:
  k1: 0.0
  k3: 0.0
  k5: 0.0
