# @package _global_
# The paper as written (Table 1, Sec 3.1's state, Sec 3.3's predictor, Sec 3.5's KbDDPG with the prior
# phi_g - 10*phi_o, Sec 3.2's reward), every key beyond the paper off:
#   python -m uav_torchrl.train preset=paper   (evaluate, rollout, explain and the experiments: the paper's env)
defaults:
  - override /env: paper
  - override /state: paper
  - override /predict: paper
  - override /algo: kbddpg_paper
