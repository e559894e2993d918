# KAN-DDPG (Sec 4.4): the KbDDPG KAN structure, randomly initialised, no prior.
name: kan_ddpg
prior: "phi_g - 10*phi_o"   # Sec 4.1 prior over policy_observation entries (k_p = 10)
extra_nodes: 2              # Sec 4.1: KAN nodes added after embedding the prior
kan_impl: lean              # lean (vectorised LeanKAN) | pykan (pykan's MultKAN, the reference, ~7x slower)
spline_grid: unit            # unit: pykan's [-1, 1] grid for every input (the paper) | angles: the bearings' (phi_*) grid on [-pi, pi] (beyond the paper)
lr_actor: 5.0e-4            # Table 1 l_a
lr_critic: 2.0e-3           # Table 1 l_c
betas: [0.9, 0.999]         # Table 1 Adam beta
gamma: 0.9                  # beyond the paper, as for the default KbDDPG (Table 1: 0.99)
tau: 0.005                  # Table 1 soft update
critic_cells: [512, 512]    # Sec 4.1: 512 hidden units
sigma_init: 0.3             # Gaussian exploration noise, annealed
sigma_end: 0.05
annealing_steps: 20000
actor_delay_frames: 0        # critic-only updates for this many frames after warm-up
seed: ${seed}               # KAN / spline initialisation seed: the run seed
reward_scale: 0.05           # beyond the paper, as for the default KbDDPG (the paper: 1.0)
critic_activation: relu      # beyond the paper, as for the default KbDDPG (the paper set-up: tanh)
critic_layer_norm: false     # LayerNorm after each critic hidden layer
critic_privileged: false     # beyond the paper: the critic also reads privileged_obs (needs env.privileged_blocks > 0); the actor never does
action_bound: clamp          # clamp: zero actor gradient outside [-omega_max, omega_max] | inward: passes it where it points back in
correction_gate: none         # KbDDPG only (a prior to fall back on)
avoid_first_range: 0          # KbDDPG only (acts on the correction gate)
loss: ddpg                   # ddpg (the paper: TorchRL DDPGLoss) | td3 (TorchRL TD3Loss: two critics, smoothed target; beyond the paper)
policy_delay: 1              # actor step every this many critic steps (TD3 uses 2)
n_step: 1                    # critic TD target over n steps (paper: 1-step DDPG); >1: uav_torchrl.algos.nstep, correct at collisions
policy_noise: 0.2            # td3 only: target policy smoothing noise (rad/step) ...
noise_clip: 0.5              # ... clipped at this
prior_weight: 0.0            # > 0: actor loss -Q/mean|Q| + w * mean (pi - pi_start)^2, pi_start = the starting actor (KbDDPG: the prior)
actor_average: 0.0           # > 0 (beyond the paper): the run hands on an EMA of the actor weights, decay per update (0.9998: ~5,000 updates)
