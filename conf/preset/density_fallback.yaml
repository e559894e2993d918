# @package _global_
# Beyond the paper (issue 12 study, docs/learning.md "Fifth round"): +preset=density_search (the local
# information density in the actor's state, discount 0.9) and constant-velocity prediction of the losses the
# GP cannot plan (a short track): python -m uav_torchrl.train +preset=density_fallback [algo=kbddpg ...]
env:
  density_patch: 5     # 5 x 5 body-frame sample of the information density (d_0 .. d_24 in the state)
algo:
  gamma: 0.9           # Table 1: 0.99
predict:
  fallback_steps: 20   # the paper: 0 (a loss after a short track goes straight to search)
