# @package _global_
# A search learned from the paper's reward (beyond the paper): PPO over 256 worlds at once with the paper's KAN as the
# policy's mean (the prior phi_g - 10*phi_o compiled in, its extra nodes learning), the paper's reward with the
# default's density patch, safety filter and GP hand-overs (conf/env/learned_search.yaml), no compiled sweep:
#   python -m uav_torchrl.train preset=learned_search
defaults:
  - override /env: learned_search
  - override /state: default
  - override /predict: default
  - override /algo: ppo
algo:
  actor: kan_prior        # the prior as the start (a tanh MLP from scratch stayed at ~15 tracking steps: docs/results.md)
  init_std: 0.2
  minibatch_size: 512
num_envs: 256
episodes: 5120            # 20 episodes per world: 2.7 M frames (2 x 500 steps x 256 worlds of staggered starts on top)
eval_every: 2560          # every 10 episodes per world: the fixed suite (eval.csv)
eval_episodes: 32
checkpoint_every: 2560
final_eval_episodes: 100
