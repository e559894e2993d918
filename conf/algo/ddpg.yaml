# DDPG with an MLP actor (Sec 4.4 baseline).
name: ddpg
actor_cells: [256, 256]
lr_actor: 5.0e-4
lr_critic: 2.0e-3
betas: [0.9, 0.999]
gamma: 0.9                  # beyond the paper, as for the default KbDDPG (Table 1: 0.99)
tau: 0.005
critic_cells: [512, 512]
sigma_init: 0.3
sigma_end: 0.05
annealing_steps: 20000
actor_delay_frames: 0        # critic-only updates for this many frames after warm-up
reward_scale: 0.05           # beyond the paper, as for the default KbDDPG (the paper: 1.0)
critic_activation: relu      # beyond the paper, as for the default KbDDPG (the paper set-up: tanh)
critic_layer_norm: false     # LayerNorm after each critic hidden layer
critic_privileged: false     # beyond the paper: the critic also reads privileged_obs (needs env.privileged_blocks > 0); the actor never does
loss: ddpg                   # ddpg (the paper: TorchRL DDPGLoss) | td3 (TorchRL TD3Loss: two critics, smoothed target; beyond the paper)
policy_delay: 1              # actor step every this many critic steps (TD3 uses 2)
n_step: 1                    # critic TD target over n steps (paper: 1-step DDPG); >1: uav_torchrl.algos.nstep, correct at collisions
policy_noise: 0.2            # td3 only: target policy smoothing noise (rad/step) ...
noise_clip: 0.5              # ... clipped at this
prior_weight: 0.0            # > 0: actor loss -Q/mean|Q| + w * mean (pi - pi_start)^2, pi_start = the starting actor (KbDDPG: the prior)
actor_average: 0.0           # > 0 (beyond the paper): the run hands on an EMA of the actor weights, decay per update (0.9998: ~5,000 updates)
