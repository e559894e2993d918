"""The ``algo.*`` keys and what each accepts: one table, one ValueError naming the key and its value."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from uav_torchrl.algos.factory import BOUNDS, CRITIC_ACTIVATIONS, GATES, KAN_IMPLS, LOSSES
from uav_torchrl.models import SPLINE_GRIDS
from uav_torchrl.validation import Check, _fail, betas, boolean, cells, choice, integer, number, text

#: every algo key of conf/algo/*.yaml (a test keeps the two in step) and its check
ALGO_KEYS: dict[str, Check] = {
    "name": text,  # checked against the known algorithms by check_algo
    "prior": text,  # parsed against the state's entries by build_prior_kan
    "extra_nodes": integer(0),
    "kan_impl": choice(*KAN_IMPLS),
    "spline_grid": choice(*SPLINE_GRIDS),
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
    "critic_privileged": boolean,
    "action_bound": choice(*BOUNDS),
    "correction_gate": choice(*GATES),
    "loss": choice(*LOSSES),
    "policy_delay": integer(1),
    "n_step": integer(1),
    "policy_noise": number(0),
    "noise_clip": number(0),
    "prior_weight": number(0, 1e6),
    "actor_average": number(0, 1, hi_open=True),
    "avoid_first_range": number(0),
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
