"""EnvConfig: YAML and dataclass agree; every bad value gives one ValueError naming key and value."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv

ROOT = Path(__file__).resolve().parent.parent


def test_yaml_matches_dataclass_defaults():
    from_yaml = OmegaConf.to_container(OmegaConf.load(ROOT / "conf" / "env" / "default.yaml"))
    assert from_yaml == dataclasses.asdict(EnvConfig())


def test_table1_defaults():
    c = EnvConfig()
    assert (c.size, c.uav_speed, c.omega_max, c.fov_radius, c.alpha, c.max_steps) == (125, 3.0, 1.0, 12.0, 0.015, 500)
    assert (c.k1, c.k2, c.k3, c.k4) == (200.0, 5.0, 25.0, 200.0)


def test_accepts_mapping_and_omegaconf():
    assert EnvConfig.from_any({"size": 200}).size == 200
    assert EnvConfig.from_any(OmegaConf.create({"alpha": 0.02}), size=150).alpha == 0.02


@pytest.mark.parametrize(
    "key,value",
    [
        ("size", 0),
        ("size", -5),
        ("size", 23),  # < 2 R = 24
        ("size", 12.5),
        ("alpha", -0.1),
        ("alpha", 1.5),
        ("max_steps", 0),
        ("sigma_g", -1.0),
        ("sigma_o", -0.01),
        ("fov_radius", 0.0),
        ("uav_speed", 0.0),
        ("history_length", 0),
        ("target_p_l", 2.0),
        ("target_controls", []),
        ("target_controls", [[0.0]]),
        ("obstacle_radius", [5.0, 2.0]),
        ("obstacle_radius", [5.0, 80.0]),
        ("num_obstacles", -1),
        ("dt", 0.0),
        ("k3", -25.0),
        ("placement_tries", 0),
    ],
)
def test_bad_values_name_key_and_value(key, value):
    with pytest.raises(ValueError) as err:
        UAVSearchTrackEnv(**{key: value})
    assert f"env.{key}={value!r}" in str(err.value)


def test_unknown_key():
    with pytest.raises(ValueError, match=r"env.colour='red': unknown"):
        UAVSearchTrackEnv(colour="red")


def test_obstacles_that_cannot_fit():
    with pytest.raises(ValueError, match=r"env.num_obstacles=40: could not place"):
        UAVSearchTrackEnv(num_obstacles=40, placement_tries=20)


def test_bad_num_envs():
    with pytest.raises(ValueError, match="num_envs=0"):
        UAVSearchTrackEnv(num_envs=0)


def test_device_key_resolves_and_names_bad_values():
    import torch

    from uav_torchrl.validation import resolve_device

    assert resolve_device("device", "cpu") == torch.device("cpu")
    assert resolve_device("device", "auto").type == ("cuda" if torch.cuda.is_available() else "cpu")
    for bad in ("gpu0", "meta", 3.5):
        with pytest.raises(ValueError, match=r"^device="):
            resolve_device("device", bad)
    if not torch.cuda.is_available():
        with pytest.raises(ValueError, match="CUDA is not available"):
            resolve_device("device", "cuda")
