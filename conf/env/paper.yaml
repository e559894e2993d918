# The environment exactly as Feng et al. (2025) give it (env=paper): the schema uav_torchrl.envs.EnvConfig, whose
# defaults are Table 1's values and, where the paper is silent, our documented choices.
defaults:
  - schema
  - _self_
