# The GP target-trajectory predictor exactly as the paper gives it (predict=paper; Sec 3.3, Table 1, Sec 4.2): the
# schema uav_torchrl.config.PredictConfig.
defaults:
  - schema
  - _self_
