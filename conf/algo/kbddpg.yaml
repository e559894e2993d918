# The default KbDDPG: the paper's (algo=kbddpg_paper) with the prior, gate and critic settings the study
# (docs/study.md) kept. Every key below the seed is beyond the paper; the paper's value in brackets.
defaults:
  - schema_kan
  - _self_
name: kbddpg
actor_delay_frames: 5000    # critic-only updates for 10 episodes after the warm-up: the actor stays the prior meanwhile
seed: ${seed}               # KAN / spline initialisation seed: the run seed
prior: "phi_g - 10*phi_o*target_visible*(1 - sqrt(rho_o)) + 2*phi_s"  # pursuit, avoiding obstacles only while the target is seen (weight 10 (1 - sqrt(rho_o))), the coverage sweep's bearing phi_s while searching; the filter avoids [phi_g - 10*phi_o]
gamma: 0.9                  # the critic sees the reward's slope at 0.9 [0.99]
reward_scale: 0.05          # critic rewards x 0.05 [1.0]
critic_activation: relu     # a ReLU critic [tanh, torchrl MLP's default]
correction_gate: search     # the actor outputs the prior exactly until the episode's first sighting, the learned correction acts after it [none]
prior_weight: 0.3           # actor loss -Q/mean|Q| + 0.3 (pi - pi0)^2 keeps the actor near the prior [0]
