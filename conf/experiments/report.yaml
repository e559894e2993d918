# @package _global_
# python -m uav_torchrl.experiments.report [strict=false]
defaults:
  - /report_schema
  - _self_
hydra:
  output_subdir: null
  run:
    dir: ${out}
