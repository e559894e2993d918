# The default KbDDPG (Sec 3.5): the KAN actor with a prior compiled in, extended by 2 trainable nodes, with the
# prior, gate and critic settings the study (docs/study.md) kept, each marked "beyond the paper" where it differs.
name: kbddpg
prior: "phi_g - 10*phi_o*target_visible*(1 - sqrt(rho_o)) + 2*phi_s"  # beyond the paper: pursuit, avoiding obstacles only while the target is seen (weight 10 (1 - sqrt(rho_o))), the coverage sweep's bearing phi_s while searching; the filter avoids (Sec 4.1: phi_g - 10*phi_o)
extra_nodes: 2              # Sec 4.1: KAN nodes added after embedding the prior
kan_impl: lean              # lean (vectorised LeanKAN) | pykan (pykan's MultKAN, the reference, ~7x slower)
spline_grid: unit            # unit: pykan's [-1, 1] grid for every input (the paper) | angles: the bearings' (phi_*) grid on [-pi, pi] (beyond the paper)
lr_actor: 5.0e-4            # Table 1 l_a
lr_critic: 2.0e-3           # Table 1 l_c
betas: [0.9, 0.999]         # Table 1 Adam beta
gamma: 0.9                    # beyond the paper: the critic sees the reward's slope at 0.9 (Table 1: 0.99)
tau: 0.005                  # Table 1 soft update
critic_cells: [512, 512]    # Sec 4.1: 512 hidden units
sigma_init: 0.3             # Gaussian exploration noise, annealed
sigma_end: 0.05
annealing_steps: 20000
actor_delay_frames: 5000     # critic-only updates for 10 episodes after warm-up: the actor stays the prior until the critic has learnt
seed: ${seed}               # KAN / spline initialisation seed: the run seed
reward_scale: 0.05            # beyond the paper: critic rewards x 0.05 (the paper: 1.0)
critic_activation: relu       # beyond the paper: a ReLU critic (the paper set-up: tanh, torchrl MLP's default)
critic_layer_norm: false     # LayerNorm after each critic hidden layer
critic_privileged: false     # beyond the paper: the critic also reads privileged_obs (needs env.privileged_blocks > 0); the actor never does
action_bound: clamp          # clamp: zero actor gradient outside [-omega_max, omega_max] | inward: passes it where it points back in
correction_gate: search       # beyond the paper: the actor outputs the prior exactly until the episode's first sighting, the learned correction acts after it (none | target | target_or_obstacle | target_obstacle_search | search)
avoid_first_range: 0          # beyond the paper (needs correction_gate): where the gate holds the prior and an obstacle is closer than this (cells), the prior reads phi_g = 0
loss: ddpg                   # ddpg (the paper: TorchRL DDPGLoss) | td3 (TorchRL TD3Loss: two critics, smoothed target; beyond the paper)
policy_delay: 1              # actor step every this many critic steps (TD3 uses 2)
n_step: 1                    # critic TD target over n steps (paper: 1-step DDPG); >1: uav_torchrl.algos.nstep, correct at collisions
policy_noise: 0.2            # td3 only: target policy smoothing noise (rad/step) ...
noise_clip: 0.5              # ... clipped at this
prior_weight: 0.3             # beyond the paper: actor loss -Q/mean|Q| + 0.3 (pi - pi0)^2 keeps the actor near the prior (the paper: 0)
actor_average: 0.0           # > 0 (beyond the paper): the run hands on an EMA of the actor weights, decay per update (0.9998: ~5,000 updates)
