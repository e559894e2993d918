# @package _global_
# Figure 6: python -m uav_torchrl.experiments.fig6_density [profile=full]
defaults:
  - /fig6_density_schema
  - /env: paper             # the paper's environment: this figure does not depend on a trained agent
  - /run_folder
  - _self_
profiles:
  quick: {alphas: [0.005, 0.015, 0.03], steps: [50, 150, 300]}
  full: {alphas: [0.005, 0.01, 0.015, 0.02, 0.03], steps: [50, 150, 300, 450]}
hydra:
  job:
    name: fig6_density
  run:
    dir: outputs/experiments/fig6_density/${profile}/${now:%Y-%m-%d_%H-%M-%S}
