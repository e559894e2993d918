# Table 2 and Figure 5: python -m uav_torchrl.experiments.prediction [profile=full]
defaults:
  - prediction_schema
  - env: paper              # the paper's environment and GP: Table 2 / Figure 5 do not depend on the trained agent
  - predict: paper
  - run_folder
  - _self_
profiles:
  quick: {sizes: [0, 50, 500], events: 256, collect_worlds: 32}
  full: {sizes: [0, 50, 100, 500, 1000, 1500], events: 2000, collect_worlds: 64}
hydra:
  run:
    dir: outputs/experiments/table2_prediction/${profile}/${now:%Y-%m-%d_%H-%M-%S}
