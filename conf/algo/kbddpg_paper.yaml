# KbDDPG as the paper states it (Sec 3.5, Table 1; preset=paper): the schema uav_torchrl.config.KanAlgoConfig.
# One choice is ours where the paper is silent: critic-only updates for the first 5,000 frames after the warm-up.
defaults:
  - schema_kan
  - _self_
name: kbddpg
actor_delay_frames: 5000    # critic-only updates for 10 episodes after the warm-up: the actor stays the prior meanwhile
seed: ${oc.select:seed,0}   # KAN / spline initialisation seed: the run seed (0 where none)
