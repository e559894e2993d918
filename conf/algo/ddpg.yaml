# DDPG with an MLP actor (Sec 4.4 baseline); the default's critic settings.
defaults:
  - schema_mlp
  - _self_
name: ddpg
gamma: 0.9                  # beyond the paper, as for the default KbDDPG [0.99]
reward_scale: 0.05          # beyond the paper, as for the default KbDDPG [1.0]
critic_activation: relu     # beyond the paper, as for the default KbDDPG [tanh]
