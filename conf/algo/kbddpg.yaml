# KbDDPG (Sec 3.5): KAN actor with the prior policy compiled in, extended by 2 trainable nodes. The default (since session
# 36, the issue 12 study's +preset=sweep_learned_tracking arm, docs/learning.md): the session-18 KbDDPG
# (conf/algo/kbddpg_s18.yaml, every key with its meaning) with the prior and the gate below, trained in the default env,
# state and predictor. The paper-literal set-up: algo=kbddpg_paper state=paper env=paper predict=paper.
defaults:
  - kbddpg_s18
  - _self_
prior: "phi_g - 10*phi_o*target_visible*(1 - sqrt(rho_o)) + 2*phi_s"  # session 34 (beyond the paper): pursuit, avoiding obstacles only while the target is seen (weight 10 (1 - sqrt(rho_o))), the coverage sweep's bearing phi_s while searching; the filter avoids (Sec 4.1: phi_g - 10*phi_o)
correction_gate: search     # issue 12 study (session 35, beyond the paper): the actor outputs the prior exactly until the episode's first sighting, the learned correction acts after it (session 13's: target_or_obstacle, while the target or an obstacle is in view) (none | target | target_or_obstacle | target_obstacle_search: also until the first sighting, needs state.search_flag=true | search: the search only); KbDDPG only
