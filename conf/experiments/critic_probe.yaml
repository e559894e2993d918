# @package _global_
# Can a critic learn the action slope? python -m uav_torchrl.experiments.critic_probe checkpoint=PATH
defaults:
  - /env: default
  - /run_folder
  - _self_
checkpoint: ???         # a training checkpoint.pt (its critic's shape, reward scale, GP and actor)
actor: start            # start (KbDDPG: the prior behind the run's GP) | trained
sigma: 0.05             # exploration noise of the data (rad/step; the training schedule ends at 0.05)
gamma: null             # null: the checkpoint's discount
worlds: 50              # worlds flown at once ...
episodes: 2             # ... this many episodes each (50 x 2 x 500 steps ~ 50,000 transitions)
updates: 20000          # critic updates
batch_size: 256
lr: 2.0e-3              # Table 1 l_c
tau: 0.005              # Table 1 soft update
seed: 0
grad_pairs: 128         # action-gradient check of the fitted critic (experiments/diagnose's keys)
grad_step: 100
grad_delta: 0.2
grad_repeats: 2
hydra:
  job:
    name: critic_probe
  run:
    dir: outputs/experiments/critic_probe/${now:%Y-%m-%d_%H-%M-%S}
