"""The ``algo.*`` keys and what each accepts: one table, one ValueError naming the key and its value."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

from uav_torchrl.algos.factory import BOUNDS, CRITIC_ACTIVATIONS, KAN_IMPLS, LOSSES

Check = Callable[[str, Any], None]


def _fail(key: str, value: Any, why: str) -> None:
    raise ValueError(f"{key}={value!r}: {why}")


def number(lo: float = -math.inf, hi: float = math.inf, lo_open: bool = False, hi_open: bool = False) -> Check:
    """A finite real in the interval (``lo_open``/``hi_open`` exclude the ends)."""
    left, right = "(" if lo_open else "[", ")" if hi_open else "]"

    def check(key: str, v: Any) -> None:
        ok = not isinstance(v, bool) and isinstance(v, int | float) and math.isfinite(v)
        ok = ok and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
        if not ok:
            _fail(key, v, f"must be a number in {left}{lo:g}, {hi:g}{right}")

    return check


def integer(minimum: int = 0) -> Check:
    def check(key: str, v: Any) -> None:
        if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
            _fail(key, v, f"must be an integer >= {minimum}")

    return check


def boolean(key: str, v: Any) -> None:
    if not isinstance(v, bool):
        _fail(key, v, "must be true or false")


def choice(*options: str) -> Check:
    def check(key: str, v: Any) -> None:
        if v not in options:
            _fail(key, v, f"expected one of {list(options)}")

    return check


def cells(key: str, v: Any) -> None:
    if (
        not isinstance(v, list | tuple)
        or not v
        or not all(isinstance(c, int) and not isinstance(c, bool) and c > 0 for c in v)
    ):
        _fail(key, v, "must be a non-empty list of positive layer widths")


def betas(key: str, v: Any) -> None:
    if not isinstance(v, list | tuple) or len(v) != 2:
        _fail(key, v, "must be a pair [beta1, beta2]")
    for b in v:
        if isinstance(b, bool) or not isinstance(b, int | float) or not 0 <= b < 1:
            _fail(key, v, "Adam betas must lie in [0, 1)")


def text(key: str, v: Any) -> None:
    if not isinstance(v, str) or not v.strip():
        _fail(key, v, "must be a non-empty string")


#: every algo key of conf/algo/*.yaml (a test keeps the two in step) and its check
ALGO_KEYS: dict[str, Check] = {
    "name": text,  # checked against the known algorithms by check_algo
    "prior": text,  # parsed against the state's entries by build_prior_kan
    "extra_nodes": integer(0),
    "kan_impl": choice(*KAN_IMPLS),
    "actor_cells": cells,
    "critic_cells": cells,
    "lr_actor": number(0, 1, lo_open=True),
    "lr_critic": number(0, 1, lo_open=True),
    "betas": betas,
    "gamma": number(0, 1, lo_open=True),
    "tau": number(0, 1, lo_open=True),
    "sigma_init": number(0),
    "sigma_end": number(0),
    "annealing_steps": integer(1),
    "actor_delay_frames": integer(0),
    "seed": integer(0),
    "reward_scale": number(0, lo_open=True),
    "critic_activation": choice(*CRITIC_ACTIVATIONS),
    "critic_layer_norm": boolean,
    "action_bound": choice(*BOUNDS),
    "loss": choice(*LOSSES),
    "policy_delay": integer(1),
    "policy_noise": number(0),
    "noise_clip": number(0),
    "prior_weight": number(0, 1e6),
    "demo_episodes": integer(1),
    "demo_ratio": number(0, 1, lo_open=True, hi_open=True),
    "bc_weight": number(0),
}


def validate_algo(algo: Mapping[str, Any]) -> None:
    """Check every ``algo.*`` key present against :data:`ALGO_KEYS`; unknown keys are refused too."""
    for key, value in algo.items():
        check = ALGO_KEYS.get(str(key))
        if check is None:
            _fail(f"algo.{key}", value, f"unknown algo key (known: {sorted(ALGO_KEYS)})")
        check(f"algo.{key}", value)
