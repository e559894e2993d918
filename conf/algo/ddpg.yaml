# DDPG with an MLP actor (Sec 4.4 baseline).
name: ddpg
actor_cells: [256, 256]
lr_actor: 5.0e-4
lr_critic: 2.0e-3
betas: [0.9, 0.999]
gamma: 0.99
tau: 0.005
critic_cells: [512, 512]
sigma_init: 0.3
sigma_end: 0.05
annealing_steps: 20000
actor_delay_frames: 0        # critic-only updates for this many frames after warm-up
