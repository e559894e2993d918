# Table 2 and Figure 5: python -m uav_torchrl.experiments.prediction [profile=full]
defaults:
  - env: paper              # the paper's environment and GP: Table 2 / Figure 5 do not depend on the trained agent
  - predict: paper
  - run_folder
  - _self_
profile: quick          # quick (CI, ~1 min) | full (the paper's sample sizes)
profiles:
  quick: {sizes: [0, 50, 500], events: 256, collect_worlds: 32}
  full: {sizes: [0, 50, 100, 500, 1000, 1500], events: 2000, collect_worlds: 64}
seed: 0
event_horizon: 150      # steps simulated per occlusion event (events whose target never leaves the zone are not counted)
occlusion_radius: [4.0, 7.0]    # radius range of the scripted occlusion disc (cells): crossing takes <= 28 steps at speed 0.5
hydra:
  run:
    dir: outputs/experiments/table2_prediction/${profile}/${now:%Y-%m-%d_%H-%M-%S}
