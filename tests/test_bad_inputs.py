"""Every key of every entry point rejects a bad value with one ValueError naming the key and value.

One table per group and per entry point's run keys; a completeness test fails when a config gains a key
that has no bad value here. Each row goes through the entry point's own ``validate``, which runs before
any work (so nothing is written).
"""

from __future__ import annotations

import copy
import re
from pathlib import Path

import pytest
from omegaconf import OmegaConf

CONF = Path(__file__).resolve().parent.parent / "conf"

ENV_BAD = {
    "size": 23,  # < 2 R
    "uav_speed": 0.0,
    "omega_max": -1.0,
    "fov_radius": 0.0,
    "alpha": 1.5,
    "max_steps": 0,
    "k1": -1.0,
    "k2": float("nan"),
    "k3": -25.0,
    "k4": "big",
    "history_length": 0,
    "dt": 0.0,
    "action_accel": "yes",
    "accel_max": -0.5,
    "speed_range": [5.0, 1.0],
    "num_obstacles": -1,
    "obstacle_radius": [5.0, 2.0],
    "num_occlusions": -2,
    "occlusion_radius": [0.0],
    "polygon_vertices": 2,
    "obstacle_gap": -1.0,
    "placement_tries": 0,
    "start_clearance": -3.0,
    "sigma_g": -1.0,
    "sigma_o": -0.01,
    "target_speed": -0.5,
    "target_controls": [[0.0]],
    "target_p_l": 2.0,
    "target_lookahead": -4.0,
    "compile_fov": "fast",
    "sweep_cue": "yes",
    "sweep_regions": 0,
    "planner_regions": -1,
    "k5": -1.0,
    "coverage_patch": "yes",
    "density_patch": 16,
    "map_bank": -1,
    "density_patch_span": 0.0,
    "obstacle_bearing_power": -1.0,
    "shield_horizon": 5,
    "shield_rates": 1,
}
STATE_BAD = {
    "w0": 0,
    "d": -1,
    "u": 0,
    "num_windows": 99,
    "normalise": "yes",
    "frame": "polar",
    "search_flag": "yes",
}
PREDICT_BAD = {
    "w": 0,
    "m": 0,
    "m_max": -1,
    "max_episodes": 0,
    "sigma_thresh": -36.0,
    "lengthscale": -1.0,
    "noise": -0.1,
    "learn_subset": 0,
    "learn_iters": -1,
    "fit_pairs": 0,
    "refit_every": 0,
    "accel_window": 2,
    "velocity_window": 1,
    "fallback_steps": -1,
    "relocalise_steps": -1,
    "relocalise_spacing": 0.0,
}
ALGO_BAD = {
    "name": "sac",
    "prior": "",
    "extra_nodes": -1,
    "kan_impl": "fast",
    "actor_cells": [64, 0],
    "critic_cells": [512, 0],
    "lr_actor": float("nan"),
    "lr_critic": 0.0,
    "betas": [0.9, 1.0],
    "gamma": 1.5,
    "tau": -0.1,
    "sigma_init": -1.0,
    "sigma_end": -0.05,
    "annealing_steps": 0,
    "actor_delay_frames": -1,
    "seed": -1,
    "reward_scale": 0.0,
    "critic_activation": "gelu",
    "correction_gate": "always",
    "loss": "sac",
    "policy_delay": 0,
    "policy_noise": -0.2,
    "noise_clip": -0.5,
    "prior_weight": -1.0,
    "demo_episodes": 0,
    "demo_ratio": 2.0,
    "bc_weight": -1.0,
    "actor": "cnn",
    "init_std": -0.1,
    "lr": 2.0,
    "gae_lambda": 1.5,
    "clip_epsilon": 0.0,
    "entropy_coeff": -1.0,
    "critic_coeff": 0.0,
    "max_grad_norm": 0.0,
    "rollout_steps": 0,
    "epochs": 0,
    "minibatch_size": 0,
}
RUN_BAD = {
    "train": {
        "episodes": 0,
        "num_envs": 0,
        "seed": "abc",
        "frames_per_batch": 0,
        "updates_per_frame": -1,
        "batch_size": 10**6,  # larger than buffer_size
        "device": "tpu",
        "adam": "sgd",
        "buffer_size": 0,
        "warmup_frames": -1,
        "checkpoint_every": 0,
        "resume": 3,
        "use_predictor": "maybe",
        "eval_every": -1,
        "eval_episodes": 0,
        "eval_suite_seed": -1,
        "final_eval_episodes": -1,
        "logger": "mlflow",
        "wandb_online": "no",
        "progress": "yes",
        "flush_denormal": "on",
    },
    "evaluate": {
        "policy": "dance",
        "checkpoint": 3,
        "episodes": 0,
        "batch_size": -1,
        "suite_seed": "x",
        "relocalise_window": 0,
        "k_p": float("nan"),
        "planner_k_p": -1.0,
        "pictures": -1,
        "video": -1,
        "video_format": "avi",
        "progress": "maybe",
        "device": "tpu",
        "compare_start": "yes",
        "after_sighting": "always",
        "relocalise_steps": -1,
        "relocalise_spacing": 0.0,
    },
    "rollout": {"num_envs": 0, "seed": -1, "policy": "fly", "k_p": -1.0, "picture": "no"},
    "explain": {"checkpoint": 3, "episodes": 0, "suite_seed": -1, "fit_worlds": 0, "weight_simple": 1.5},
    "prediction": {"profile": "huge", "seed": -1, "event_horizon": 0, "occlusion_radius": [7.0, 4.0]},
    "experiments/fig6_density": {"profile": "huge", "seed": "x"},
    "experiments/fig7_alpha": {"profile": "huge", "sweep_dir": 5, "policy": "sac", "suite_seed": -1},
    "experiments/fig8_10_search": {"profile": "huge", "checkpoint": 3, "curve_speeds": [0.5, "fast"], "suite_seed": -1},
    "experiments/fig9_targets": {"profile": "huge", "seed": "x"},
    "experiments/fig11_12_training": {"profile": "huge", "sweep_dir": 5, "algos": ["ddpg", "sac"], "smooth": 0},
    "experiments/fig13_14_scenarios": {
        "profile": "huge",
        "checkpoint": 3,
        "obstacles": [2, -1],
        "fig13_steps": 0,
        "sizes": [],
        "size_steps": [300, 0],
        "suite_seed": -1,
    },
    "experiments/diagnose": {
        "checkpoint": 3,
        "episodes": 0,
        "seed": -1,
        "k_p": float("nan"),
        "grad_pairs": -1,
        "grad_step": 1.5,
        "grad_deltas": [],
        "grad_repeats": 0,
    },
    "experiments/critic_probe": {
        "checkpoint": 3,
        "actor": "best",
        "sigma": -0.1,
        "gamma": 1.5,
        "worlds": 0,
        "episodes": 0,
        "updates": 0,
        "batch_size": 0,
        "lr": 0.0,
        "tau": 0.0,
        "seed": -1,
        "grad_pairs": -1,
        "grad_step": 1.5,
        "grad_delta": 0.0,
        "grad_repeats": 0,
    },
    "experiments/report": {"root": "", "out": "", "prefer": [], "strict": "yes"},
}
for _entry, _table in RUN_BAD.items():  # conf/run_folder.yaml's key, composed by every entry point but the report
    if _entry != "experiments/report":
        _table["overwrite"] = "yes"
GROUPS = {"env": ENV_BAD, "state": STATE_BAD, "predict": PREDICT_BAD, "algo": ALGO_BAD}
NOT_KEYS = ("defaults", "hydra", "profiles")  # Hydra's own nodes; profiles are checked through `profile`


def _validator(entry: str):
    if entry == "train":
        from uav_torchrl.train import validate
    elif entry == "evaluate":
        from uav_torchrl.evaluate import validate
    elif entry == "rollout":
        from uav_torchrl.rollout import validate
    elif entry == "explain":
        from uav_torchrl.explain import validate
    elif entry == "prediction":
        from uav_torchrl.experiments.prediction import validate
    else:
        from uav_torchrl.experiments.common import validate_experiment as validate
    return validate


_COMPOSED: dict[str, object] = {}


def _compose(entry: str):
    if entry not in _COMPOSED:
        from hydra import compose, initialize_config_dir

        with initialize_config_dir(config_dir=str(CONF), version_base=None):
            _COMPOSED[entry] = compose(config_name=entry)
    return copy.deepcopy(_COMPOSED[entry])


def _good(entry: str):
    cfg = _compose(entry)
    if entry == "explain":  # the one required key
        OmegaConf.update(cfg, "checkpoint", "some/checkpoint.pt")
    return cfg


def _keys(entry: str) -> set[str]:
    cfg = OmegaConf.to_container(_compose(entry), resolve=False)
    keys = set()
    for key, value in cfg.items():
        if key in GROUPS and isinstance(value, dict):
            keys |= {f"{key}.{k}" for k in value}
        elif key not in NOT_KEYS and key not in GROUPS:  # (a group set to null is not composed)
            keys.add(key)
    return keys


def _rows() -> list[tuple[str, str, object]]:
    rows = []
    for entry, table in RUN_BAD.items():
        rows += [(entry, key, value) for key, value in table.items()]
        for group in GROUPS:
            if any(k.startswith(group + ".") for k in _keys(entry)):
                rows += [(entry, f"{group}.{k}", v) for k, v in GROUPS[group].items()]
    return rows


@pytest.mark.parametrize("entry", sorted(RUN_BAD))
def test_every_key_has_a_bad_value_row(entry):
    have = {key for e, key, _ in _rows() if e == entry}
    missing = _keys(entry) - have
    assert not missing, f"{entry}: keys without a bad value in tests/test_bad_inputs.py: {sorted(missing)}"
    assert _validator(entry)(_good(entry)) is None  # the shipped config passes


def test_algo_table_covers_every_algo_key():
    import dataclasses

    from uav_torchrl.config import ALGO_SCHEMAS

    assert set(ALGO_BAD) == {f.name for schema in ALGO_SCHEMAS.values() for f in dataclasses.fields(schema)}


@pytest.mark.parametrize("entry,key,value", _rows(), ids=lambda x: str(x) if not isinstance(x, list) else "list")
def test_bad_value_names_key_and_value(entry, key, value):
    from uav_torchrl.experiments.common import group_config

    cfg = OmegaConf.create(OmegaConf.to_container(_good(entry), resolve=True))  # untyped: the value reaches the check
    if entry == "train" and key.startswith("algo.demo_"):  # ddpgfd's keys
        cfg.algo = OmegaConf.to_container(group_config("algo", "ddpgfd"))
    OmegaConf.update(cfg, key, value, force_add=True)
    with pytest.raises(ValueError) as err:
        _validator(entry)(OmegaConf.to_container(cfg))
    message = str(err.value)
    assert re.match(rf"^{re.escape(key)}=", message), message
    assert "\n" not in message.strip()


@pytest.mark.slow
@pytest.mark.parametrize(
    "module,override", [("uav_torchrl.train", "algo.policy_delay=0"), ("uav_torchrl.evaluate", "env.k4=big")]
)
def test_command_line_bad_value_exits_non_zero_and_writes_nothing(tmp_path, module, override):
    from conftest import run_module

    out = run_module(module, override, cwd=tmp_path)
    assert out.returncode != 0
    key, value = override.split("=")
    assert f"{key}={value!r}" in out.stderr or f"{key}={value}" in out.stderr, out.stderr[-2000:]
    assert not list(tmp_path.iterdir())  # refused before Hydra writes its record or log: nothing at all


def test_a_range_message_never_offers_infinity():
    """``k_p=inf`` is refused as not finite, without a message that claims [0, inf] is allowed."""
    from uav_torchrl.evaluate import EVALUATE_KEYS

    with pytest.raises(ValueError, match=r"^k_p=inf: must be a finite number >= 0$"):
        EVALUATE_KEYS["k_p"]("k_p", float("inf"))
