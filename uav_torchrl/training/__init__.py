"""The pieces of the training loop of :mod:`uav_torchrl.train`: the run, its update, logs and checkpoints."""
