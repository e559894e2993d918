# State extraction as Sec 3.1 states it (world-frame history): the paper set-up (preset=paper).
# State extraction (Sec 3.1): keys of uav_torchrl.transforms.make_state_transforms (STATE_DEFAULTS).
# Table 1 gives d = 4, u = 3 and a 100-step history; the paper's state length 40 is not reachable with
# them (12 windows of w0 = 1 use 84 of 100 points, a 13th would need 101): 12 windows, h_s of 24 values.
w0: 1              # W(0): points in the newest window
d: 4               # Table 1: window growth every u windows
u: 3               # Table 1: windows per size
num_windows: 12    # windows I; h_s has 2 I values
normalise: true    # ranges / R, window means / (v * history_length); bearings in radians
frame: world       # centred history in world axes (Sec 3.1 as written) | body: rotated into the UAV's heading frame
density_gate: false  # beyond the paper (env.density_patch > 0 only)
flag_hold: 0       # beyond the paper: the target flag of the state stays on this many steps after the target was last seen (with algo.correction_gate=target: the prior holds that long after a loss)
search_flag: false  # beyond the paper: a last state column `searching`, 1 until the target is first seen this episode (for algo.correction_gate=target_obstacle_search)
