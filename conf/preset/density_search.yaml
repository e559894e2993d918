# @package _global_
# Beyond the paper (issue 12 study, docs/learning.md "Fourth round"): the local information density in the
# actor's state and a shorter discount. python -m uav_torchrl.train +preset=density_search [algo=kbddpg ...]
# 5 seeds x 100 episodes, held-out suite 1000: search success 0.75 -> 0.83, coverage +0.065, tracking
# +16 [-2, +35] over its start (level, +0.5, on 500 fresh worlds). Not the default: tracking is not above the prior.
env:
  density_patch: 5     # 5 x 5 body-frame sample of the information density (d_0 .. d_24 in the state)
algo:
  gamma: 0.9           # Table 1: 0.99
