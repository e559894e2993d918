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


def perturbed_gate_rollout(state: dict, algo: dict, steps: int, seed: int = 2):
    """The prior's own rollout (16 worlds) and a gated KbDDPG actor with randomly perturbed weights on its states:
    (rollout, states [N, width], the actor's actions, the paper prior's actions), for the correction-gate tests."""
    from uav_torchrl.algos import make_actor, make_env
    from uav_torchrl.algos.diagnostics import prior_action
    from uav_torchrl.algos.factory import ActionBound
    from uav_torchrl.baselines import PriorPolicy
    from uav_torchrl.envs import EnvConfig

    env = make_env(EnvConfig(max_steps=steps), state, num_envs=16, seed=seed)
    actor = make_actor(algo, env)
    (bound,) = [m for m in actor.modules() if isinstance(m, ActionBound)]
    td = env.rollout(steps, PriorPolicy(), break_when_any_done=False)
    obs = td["policy_observation"].reshape(-1, td["policy_observation"].shape[-1])
    torch.manual_seed(0)
    with torch.no_grad():
        for p in actor.parameters():
            p.add_(0.5 * torch.randn_like(p))
        out = bound(obs)
    return td, obs, out, prior_action(obs, 12, 10.0, 1.0)


@pytest.fixture
def make_empty_env():
    return empty_env


def run_module(module: str, *overrides: str, cwd, timeout: int = 600, run_dir=None, env=None):
    """Run ``python -m module overrides...`` (a Hydra entry point) in ``cwd`` writing its outputs there (or in
    ``run_dir``), with ``env`` added to the environment."""
    import subprocess
    import sys

    cmd = [sys.executable, "-m", module, *overrides, f"hydra.run.dir={run_dir or cwd}"]
    env = dict(os.environ, MPLBACKEND="Agg", **(env or {}))
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)
