# @package _global_
# The default of sessions 18-35 (issue 12, docs/learning.md "The default switch (session 18)"), kept so every command
# written before session 36 reproduces: python -m uav_torchrl.train +preset=session18_default [...]. The same as
# env=session18 state=session18 predict=session18 algo=kbddpg_s18; an algo=... on the command line wins over the
# algo below (algo=ddpg +preset=session18_default: DDPG in the session-18 env, state and predictor). The presets of
# sessions 23-34 (coverage_reward ... sweep_relocalise) are written over it.
defaults:
  - override /env: session18
  - override /state: session18
  - override /predict: session18
  - override /algo: kbddpg_s18
  - _self_
