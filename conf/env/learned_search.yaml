# The learned-search environment (preset=learned_search): the paper's world and reward (Table 1: k1 = 200, k2 = 5,
# k3 = 25, k4 = 200), with the default's inputs and filter beyond the paper (the paper's value in brackets) and no
# planner's sweep in the state: the search is the agent's own.
defaults:
  - schema
  - _self_
density_patch: 5             # a 5 x 5 body-frame sample of the information density, d_0 .. d_24, in the state [0]
coverage_patch: true         # the density patch also carries its seen-ever flags [false]
obstacle_bearing_power: 2.0  # phi_o to the d^-2 weighted mean of the obstacle cells within R, no flip in corners [0]
shield_horizon: 2            # the safety filter on the heading rate, 2 steps ahead [0: none]
