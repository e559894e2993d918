# State extraction as Sec 3.1 states it (state=paper): the schema uav_torchrl.config.StateConfig. Table 1 gives
# d = 4, u = 3 and a 100-step history; the paper's state length 40 is not reachable with them (12 windows of
# w0 = 1 use 84 of 100 points, a 13th would need 101): 12 windows, h_s of 24 values.
defaults:
  - schema
  - _self_
