# python -m uav_torchrl.train [preset=paper] [algo=kbddpg] [episodes=100] [env.size=200] ...
# The run keys and their defaults: uav_torchrl.config.TrainConfig; the groups' own files set what differs from
# their schemas (python -m uav_torchrl.train --cfg job prints the composed config).
defaults:
  - train_schema
  - env: default
  - state: default
  - algo: kbddpg
  - predict: default
  - preset: null         # preset=paper: the paper as written (conf/preset/paper.yaml)
  - run_folder
  - _self_
hydra:
  run:
    dir: outputs/train/${algo.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/train/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
