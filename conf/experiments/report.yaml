# @package _global_
# python -m uav_torchrl.experiments.report [strict=false]
root: outputs/experiments     # where the experiments write (outputs/experiments/<name>/<profile>/<time>/)
out: outputs/report           # the report folder (README.md + copied figures)
prefer: [full, quick]         # profile order: the newest run of the first profile found is reported
strict: true                  # refuse the whole report when any experiment's inputs are missing
hydra:
  output_subdir: null
  run:
    dir: ${out}
