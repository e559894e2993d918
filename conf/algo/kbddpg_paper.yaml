# KbDDPG as the paper states it (Sec 3.5, Table 1): the paper set-up (python -m uav_torchrl.train preset=paper).
# One choice is ours where the paper is silent: critic-only updates for the first 5,000 frames after the warm-up.
name: kbddpg
prior: "phi_g - 10*phi_o"   # Sec 4.1 prior over policy_observation entries (k_p = 10)
extra_nodes: 2              # Sec 4.1: KAN nodes added after embedding the prior
kan_impl: lean              # lean (vectorised LeanKAN) | pykan (pykan's MultKAN, the reference, ~7x slower)
spline_grid: unit            # unit: pykan's [-1, 1] grid for every input (the paper) | angles: the bearings' (phi_*) grid on [-pi, pi] (beyond the paper)
lr_actor: 5.0e-4            # Table 1 l_a
lr_critic: 2.0e-3           # Table 1 l_c
betas: [0.9, 0.999]         # Table 1 Adam beta
gamma: 0.99                 # Table 1
tau: 0.005                  # Table 1 soft update
critic_cells: [512, 512]    # Sec 4.1: 512 hidden units
sigma_init: 0.3             # Gaussian exploration noise, annealed
sigma_end: 0.05
annealing_steps: 20000
actor_delay_frames: 5000     # critic-only updates for 10 episodes after warm-up: the actor stays the prior until the critic has learnt
seed: ${seed}               # KAN / spline initialisation seed: the run seed
reward_scale: 1.0            # rewards the critic learns from are multiplied by this (1 = the paper's Table 1 rewards)
critic_activation: tanh      # critic hidden activation: tanh (torchrl MLP's default, the paper-literal set-up) | relu | leaky_relu
critic_layer_norm: false     # LayerNorm after each critic hidden layer
critic_privileged: false     # beyond the paper: the critic also reads privileged_obs (needs env.privileged_blocks > 0); the actor never does
action_bound: clamp          # clamp: zero actor gradient outside [-omega_max, omega_max] | inward: passes it where it points back in
correction_gate: none         # beyond the paper: target (or target_or_obstacle, target_obstacle_search, search) = the actor outputs the prior exactly while that flag is on; KbDDPG only
avoid_first_range: 0          # beyond the paper (needs correction_gate): where the gate holds the prior and an obstacle is closer than this (cells), the prior reads phi_g = 0
loss: ddpg                   # ddpg (the paper: TorchRL DDPGLoss) | td3 (TorchRL TD3Loss: two critics, smoothed target; beyond the paper)
policy_delay: 1              # actor step every this many critic steps (TD3 uses 2)
n_step: 1                    # critic TD target over n steps (paper: 1-step DDPG); >1: uav_torchrl.algos.nstep, correct at collisions
policy_noise: 0.2            # td3 only: target policy smoothing noise (rad/step) ...
noise_clip: 0.5              # ... clipped at this
prior_weight: 0.0            # > 0: actor loss -Q/mean|Q| + w * mean (pi - pi_start)^2, pi_start = the starting actor (KbDDPG: the prior)
actor_average: 0.0           # > 0 (beyond the paper): the run hands on an EMA of the actor weights, decay per update (0.9998: ~5,000 updates)
