# @package _global_
# Can a critic learn the action slope? python -m uav_torchrl.experiments.critic_probe checkpoint=PATH
defaults:
  - /critic_probe_schema
  - /env: default
  - /run_folder
  - _self_
hydra:
  job:
    name: critic_probe
  run:
    dir: outputs/experiments/critic_probe/${now:%Y-%m-%d_%H-%M-%S}
