# @package _global_
# Diagnostics of a trained actor-critic: python -m uav_torchrl.experiments.diagnose checkpoint=PATH
defaults:
  - /env: default
  - _self_
checkpoint: ???         # a training checkpoint.pt
episodes: 16            # held-out worlds the deterministic actor flies (one episode each)
seed: 90000             # their seed (training's periodic diagnostics use 8 worlds of the same seed)
k_p: 10.0               # the prior policy's avoidance coefficient, for |pi - pi0|
hydra:
  job:
    name: diagnose
  run:
    dir: outputs/experiments/diagnose/${now:%Y-%m-%d_%H-%M-%S}
