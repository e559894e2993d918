# The default state extraction: Sec 3.1's (state=paper) with two keys beyond the paper (the paper's value in brackets).
defaults:
  - schema
  - _self_
frame: body          # the history in the UAV's heading frame [world]
search_flag: true    # a last state column `searching`, 1 until the target is first seen this episode (for algo.correction_gate=search) [false]
