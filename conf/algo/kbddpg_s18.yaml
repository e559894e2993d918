# KbDDPG (Sec 3.5): KAN actor with the prior policy compiled in, extended by 2 trainable nodes. Every key, as the
# session-18 default (sessions 18-35) had them, chosen by the issue 12 study (docs/learning.md) and trained in
# env=session18 state=session18 predict=session18; the default (conf/algo/kbddpg.yaml) builds on it.
# The paper-literal set-up: algo=kbddpg_paper state=paper env=paper predict=paper.
name: kbddpg
prior: "phi_g - 10*phi_o"   # Sec 4.1 prior over policy_observation entries (k_p = 10)
extra_nodes: 2              # Sec 4.1: KAN nodes added after embedding the prior
kan_impl: lean              # lean (vectorised LeanKAN) | pykan (pykan's MultKAN, the reference, ~7x slower)
spline_grid: unit            # unit: pykan's [-1, 1] grid for every input (the paper) | angles: the bearings' (phi_*) grid on [-pi, pi] (beyond the paper)
lr_actor: 5.0e-4            # Table 1 l_a
lr_critic: 2.0e-3           # Table 1 l_c
betas: [0.9, 0.999]         # Table 1 Adam beta
gamma: 0.9                  # issue 12 study (session 5): the critic sees the search reward's slope at 0.9 (Table 1: 0.99)
tau: 0.005                  # Table 1 soft update
critic_cells: [512, 512]    # Sec 4.1: 512 hidden units
sigma_init: 0.3             # Gaussian exploration noise, annealed
sigma_end: 0.05
annealing_steps: 20000
actor_delay_frames: 5000     # critic-only updates for 10 episodes after warm-up: the actor stays the prior until the critic has learnt
seed: ${seed}               # KAN / spline initialisation seed: the run seed
reward_scale: 0.05           # critic rewards x 0.05 (issue 12 study; paper 1.0: algo=kbddpg_paper)
critic_activation: relu      # relu critic (issue 12 study; paper-literal: tanh, torchrl MLP default)
critic_layer_norm: false     # LayerNorm after each critic hidden layer
critic_privileged: false     # beyond the paper: the critic also reads privileged_obs (needs env.privileged_blocks > 0); the actor never does
action_bound: clamp          # clamp: zero actor gradient outside [-omega_max, omega_max] | inward: passes it where it points back in
correction_gate: target_or_obstacle  # issue 12 study (session 13, beyond the paper): the actor outputs the prior exactly while the target or an obstacle is in view (none | target | target_or_obstacle | target_obstacle_search: also until the first sighting, needs state.search_flag=true | search: the search only); KbDDPG only
avoid_first_range: 0          # beyond the paper (needs correction_gate): where the gate holds the prior and an obstacle is closer than this (cells), the prior reads phi_g = 0
loss: ddpg                   # ddpg (the paper: TorchRL DDPGLoss) | td3 (TorchRL TD3Loss: two critics, smoothed target; beyond the paper)
policy_delay: 1              # actor step every this many critic steps (TD3 uses 2)
n_step: 1                    # critic TD target over n steps (paper: 1-step DDPG); >1: uav_torchrl.algos.nstep, correct at collisions
policy_noise: 0.2            # td3 only: target policy smoothing noise (rad/step) ...
noise_clip: 0.5              # ... clipped at this
prior_weight: 0.3            # issue 12 study (session 13): actor loss -Q/mean|Q| + 0.3 (pi - pi0)^2 keeps the actor near the prior (paper: 0)
actor_average: 0.0           # > 0 (beyond the paper): the run hands on an EMA of the actor weights, decay per update (0.9998: ~5,000 updates)
