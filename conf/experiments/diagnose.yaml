# @package _global_
# Diagnostics of a trained actor-critic: python -m uav_torchrl.experiments.diagnose checkpoint=PATH
defaults:
  - /env: default
  - /run_folder
  - _self_
checkpoint: ???         # a training checkpoint.pt
episodes: 16            # held-out worlds the deterministic actor flies (one episode each)
seed: 90000             # their seed (training's periodic diagnostics use 8 worlds of the same seed)
k_p: 10.0               # the prior policy's avoidance coefficient, for |pi - pi0|
grad_pairs: 128         # action-gradient check: paired worlds (two copies of one seed, common random numbers); 0 = off
grad_step: 100          # the step at which one copy takes pi(s) + delta, the other pi(s) - delta
grad_deltas: [0.05, 0.2, 0.5]   # perturbation sizes (rad/step); the check runs once per size
grad_repeats: 2         # futures per pair from the perturbed step (fresh common random numbers each): > 1 measures how much of the Monte-Carlo slope is signal
hydra:
  job:
    name: diagnose
  run:
    dir: outputs/experiments/diagnose/${now:%Y-%m-%d_%H-%M-%S}
