# The default state extraction (Sec 3.1 with two keys beyond the paper). Keys of
# uav_torchrl.transforms.make_state_transforms (STATE_DEFAULTS).
w0: 1              # W(0): points in the newest window
d: 4               # Table 1: window growth every u windows
u: 3               # Table 1: windows per size
num_windows: 12    # windows I; h_s has 2 I values
normalise: true    # ranges / R, window means / (v * history_length); bearings in radians
frame: body                   # beyond the paper: the history in the UAV's heading frame (the paper: world)
density_gate: false  # beyond the paper (env.density_patch > 0 only)
flag_hold: 0       # beyond the paper: the target flag of the state stays on this many steps after the target was last seen (with algo.correction_gate=target: the prior holds that long after a loss)
search_flag: true             # beyond the paper: a last state column `searching`, 1 until the target is first seen this episode (for algo.correction_gate=search)
