# @package _global_
# Beyond the paper (issue 12, docs/learning.md "Twentieth round", session 23), over the session-18 default
# (+preset=session18_default, the default then): a reward for
# never-seen ground, r5 = 5 per straight flight's worth of new cells (the tracking reward's k2 per step), and the
# density patch's seen-ever flags in the state so the actor and critic observe what r5 pays for.
# python -m uav_torchrl.train +preset=coverage_reward [seed=S ...]
defaults:
  - session18_default
  - _self_
env:
  k5: 5.0               # the paper: no coverage term (0)
  coverage_patch: true  # the density patch also carries K x K seen-ever flags (d_25 .. d_49 with K = 5)
