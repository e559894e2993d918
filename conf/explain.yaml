# Read a trained KAN actor back as a formula: python -m uav_torchrl.explain checkpoint=PATH
defaults:
  - env: default
  - run_folder
  - _self_
checkpoint: null        # a training checkpoint.pt of a kbddpg or kan_ddpg run
episodes: 100           # fixed-suite worlds on which the actor and its formula are both flown
suite_seed: 1000        # the suite (uav_torchrl.evaluate's default)
fit_worlds: 16          # worlds whose states fit the edges; as many more check the agreement
weight_simple: 0.8      # pykan suggest_symbolic's complexity weight per edge: 1 simplest function, 0 best fit (longer formula)
hydra:
  run:
    dir: outputs/explain/${now:%Y-%m-%d_%H-%M-%S}
