# PPO (beyond the paper): TorchRL's ClipPPOLoss and GAE over many worlds at once (uav_torchrl.training.ppo), a
# Gaussian policy with a tanh MLP mean (actor=kan_prior: KbDDPG's KAN with the prior compiled in as the mean).
defaults:
  - schema_ppo
  - _self_
seed: ${seed}               # network initialisation seed: the run seed
