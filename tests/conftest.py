"""Shared helpers: small, deterministic env factories."""

from __future__ import annotations

import os

import pytest
import torch

os.environ.setdefault("MPLBACKEND", "Agg")
# One thread per test process and per subprocess it starts (make test runs one pytest worker per core).
os.environ.setdefault("OMP_NUM_THREADS", "1")
torch.set_num_threads(1)

from uav_torchrl.envs import UAVSearchTrackEnv  # noqa: E402


def empty_env(num_envs: int = 1, seed: int = 0, **kw) -> UAVSearchTrackEnv:
    """A world with no obstacles or occlusions and noise-free sensing."""
    base = dict(num_obstacles=0, num_occlusions=0, sigma_g=0.0, sigma_o=0.0)
    base.update(kw)
    return UAVSearchTrackEnv(num_envs=num_envs, seed=seed, **base)


def flag_inputs(**extra: torch.Tensor):
    """Three policy-state inputs for PolicyObservation(1, in_keys=("h", "o", "g", "ov", "tv", ...)): free
    flight, an obstacle in view, the target in view; ``extra`` adds further in-keys."""
    from tensordict import TensorDict

    base = {
        "h": torch.zeros(3, 2),
        "o": torch.ones(3, 2),
        "g": torch.ones(3, 2),
        "ov": torch.tensor([[False], [True], [False]]),
        "tv": torch.tensor([[False], [False], [True]]),
    }
    return TensorDict({**base, **extra}, batch_size=[3])


@pytest.fixture
def make_empty_env():
    return empty_env


def run_module(module: str, *overrides: str, cwd, timeout: int = 600):
    """Run ``python -m module overrides...`` (a Hydra entry point) in ``cwd`` writing its outputs there."""
    import subprocess
    import sys

    cmd = [sys.executable, "-m", module, *overrides, f"hydra.run.dir={cwd}"]
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)
