# KAN-DDPG (Sec 4.4): the KbDDPG KAN structure, randomly initialised, no prior; the default's critic settings.
defaults:
  - schema_kan
  - _self_
name: kan_ddpg
seed: ${seed}               # KAN / spline initialisation seed: the run seed
gamma: 0.9                  # beyond the paper, as for the default KbDDPG [0.99]
reward_scale: 0.05          # beyond the paper, as for the default KbDDPG [1.0]
critic_activation: relu     # beyond the paper, as for the default KbDDPG [tanh]
