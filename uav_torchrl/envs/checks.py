"""Reusable env checks in the spirit of PettingZoo's ``api_test`` / ``seed_test``: run them on any
variant of the env (other configs, transformed envs) before trusting its results."""

from __future__ import annotations

from collections.abc import Callable

import torch
from tensordict import TensorDictBase
from torchrl.envs import EnvBase
from torchrl.envs.utils import check_env_specs

from .search_track_env import REWARD_TERMS


def _actions(env: EnvBase, steps: int, seed: int) -> list[torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    spec = env.action_spec
    low, high = spec.space.low, spec.space.high
    return [low + (high - low) * torch.rand(low.shape, generator=g) for _ in range(steps)]


def api_test(env: EnvBase, steps: int = 50) -> None:
    """Specs hold (TorchRL's ``check_env_specs``); reward is the sum of its named terms; done is
    terminated or truncated; a partial reset redraws only the masked worlds. Raises AssertionError."""
    check_env_specs(env)
    td = env.reset()
    n = env.batch_size[0]
    for action in _actions(env, steps, seed=0):
        td["action"] = action
        out, td = env.step_and_maybe_reset(td)
        nxt = out["next"]
        terms = sum(nxt["reward_terms", k] for k in REWARD_TERMS)
        assert torch.allclose(nxt["reward"], terms, atol=1e-4), "reward != sum of reward_terms"
        assert torch.equal(nxt["done"], nxt["terminated"] | nxt["truncated"]), "done != terminated | truncated"
        assert bool((nxt["coverage"] >= 0).all() and (nxt["coverage"] <= 1).all()), "coverage outside [0, 1]"
    if n > 1:
        mask = torch.zeros((n, 1), dtype=torch.bool)
        mask[0] = True
        before = td.clone()
        after = env.reset(td.clone().set("_reset", mask))
        assert int(after["step_count"][0]) == 0, "the masked world was not reset"
        keep = ~mask[:, 0]
        for key in ("uav_position", "target_position", "step_count"):
            assert torch.equal(after[key][keep], before[key][keep]), f"partial reset changed {key} of other worlds"


def _rollout(env: EnvBase, steps: int) -> TensorDictBase:
    td = env.reset()
    out = []
    for action in _actions(env, steps, seed=1):
        td["action"] = action
        step, td = env.step_and_maybe_reset(td)
        out.append(step["next"].select("uav_position", "target_position", "observation", "reward").clone())
    return torch.stack(out)


def seed_test(make_env: Callable[[int], EnvBase], steps: int = 50) -> None:
    """The same seed gives identical rollouts, another seed a different one. Raises AssertionError."""
    a, b, c = _rollout(make_env(0), steps), _rollout(make_env(0), steps), _rollout(make_env(1), steps)
    assert (a == b).all(), "the same seed gave different rollouts"
    assert not torch.equal(a["target_position"], c["target_position"]), "different seeds gave the same rollout"
