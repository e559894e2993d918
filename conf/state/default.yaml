# The default state extraction (since session 36): the session-18 one (conf/state/session18.yaml, every key with its
# meaning; = uav_torchrl.transforms.STATE_DEFAULTS) with the `searching` column. state=paper is Sec 3.1 as written.
defaults:
  - session18
  - _self_
search_flag: true  # beyond the paper (session 34): a last state column `searching`, 1 until the target is first seen this episode (for algo.correction_gate=search | target_obstacle_search)
