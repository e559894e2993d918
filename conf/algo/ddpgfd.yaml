# DDPGfD (Sec 4.4): DDPG with demonstrations of a demonstrator (here the prior policy) in the buffer and a
# behaviour-cloning term; the default's critic settings.
defaults:
  - schema_ddpgfd
  - _self_
name: ddpgfd
gamma: 0.9                  # beyond the paper, as for the default KbDDPG [0.99]
reward_scale: 0.05          # beyond the paper, as for the default KbDDPG [1.0]
critic_activation: relu     # beyond the paper, as for the default KbDDPG [tanh]
