# @package _global_
# The default of sessions 18-35 (issue 12, docs/learning.md "The default switch (session 18)"), kept so every command
# written before session 36 reproduces: python -m uav_torchrl.train +preset=session18_default [...]. The same as
# env=session18 state=session18 predict=session18 algo=kbddpg_s18 for KbDDPG; for the baselines only the env, state
# and predictor change (the algo keys below are KbDDPG's and the others ignore them). The presets of sessions 23-34
# (coverage_reward ... sweep_relocalise) are written over it.
defaults:
  - override /env: session18
  - override /state: session18
  - override /predict: session18
  - _self_
algo:
  prior: "phi_g - 10*phi_o"
  correction_gate: target_or_obstacle
