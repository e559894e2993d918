"""The local density patch (``env.density_patch``, beyond the paper): the env's
``density_obs`` by hand, its place in the policy state, and a KbDDPG start that is still the prior."""

from __future__ import annotations

import math

import pytest
import torch
from conftest import empty_env
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_torchrl.algos.checkpoint import OBSERVED_ENV_KEYS
from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv
from uav_torchrl.transforms import PolicyObservation, feature_names_for, state_feature_names


def brute_force_patch(env: UAVSearchTrackEnv, world: int, pos, theta: float) -> list[float]:
    """Loop over the K x K body-frame points (rows ahead -> behind, columns left -> right): the nearest
    cell's Phi * A mapped to v / (1 + v), 1 outside the map."""
    cfg = env.config
    dens, m, k = env.world_maps(world)["density"], cfg.size, cfg.density_patch
    reach = cfg.density_patch_span * cfg.fov_radius
    steps = [reach - 2 * reach * i / (k - 1) for i in range(k)] if k > 1 else [0.0]
    out = []
    for ahead in steps:
        for left in steps:
            x = pos[0] + ahead * math.cos(theta) - left * math.sin(theta)
            y = pos[1] + ahead * math.sin(theta) + left * math.cos(theta)
            if not (0 <= x <= m - 1 and 0 <= y <= m - 1):
                out.append(1.0)
                continue
            v = dens[min(max(round(x), 0), m - 1), min(max(round(y), 0), m - 1)] * m * m
            out.append(v / (1 + v))
    return out


@pytest.mark.parametrize("kw", [dict(density_patch=5), dict(density_patch=3, density_patch_span=1.0, size=60)])
def test_density_patch_matches_a_brute_force_loop(kw):
    env = UAVSearchTrackEnv(num_envs=2, seed=2, **{"size": 100, "num_obstacles": 2, **kw})
    td = env.reset()
    for t in range(40):
        for w in range(2):
            pos, theta = td["uav_position"][w].tolist(), float(td["uav_heading"][w, 0])
            expected = brute_force_patch(env, w, pos, theta)
            assert td["density_obs"][w].tolist() == pytest.approx(expected, abs=1e-5), (t, w)
        td["action"] = torch.full((2, 1), 0.4)
        td = env.step(td)["next"]
        if td["done"].any():
            break


def test_uniform_density_reads_one_half_and_the_outside_reads_one():
    env = UAVSearchTrackEnv(num_envs=1, seed=0, size=80, num_obstacles=0, density_patch=3, density_patch_span=1.0)
    env.reset()
    r = env.config.fov_radius
    td = env.place(uav_position=torch.tensor([[r / 2, 40.0]]), uav_heading=torch.tensor([math.pi]))
    patch = td["density_obs"][0].reshape(3, 3)  # heading -x from x = R/2: the row ahead (x = -R/2) is off the map
    assert patch[0].tolist() == [1.0, 1.0, 1.0]
    assert patch[1:].flatten().tolist() == pytest.approx([0.5] * 6, abs=1e-6)  # Phi = 1 / A: v = 1


@settings(max_examples=15, deadline=None)
@given(k=st.integers(1, 6), span=st.floats(0.25, 3.0), steps=st.integers(0, 25), rate=st.floats(-1.0, 1.0))
def test_density_patch_is_bounded(k, span, steps, rate):
    env = UAVSearchTrackEnv(num_envs=2, seed=k, size=70, num_obstacles=1, density_patch=k, density_patch_span=span)
    td = env.reset()
    for _ in range(steps):
        td["action"] = torch.full((2, 1), rate)
        td = env.step(td)["next"]
    d = td["density_obs"]
    assert d.shape == (2, k * k) and bool(((d > 0) & (d <= 1)).all())


def test_density_patch_is_off_by_default_and_validated():
    assert "density_obs" not in empty_env().reset().keys()
    for bad in (-1, 16, 2.5):
        with pytest.raises(ValueError, match=r"^env.density_patch="):
            EnvConfig(density_patch=bad).validate()
    with pytest.raises(ValueError, match=r"^env.density_patch_span="):
        EnvConfig(density_patch_span=0.0).validate()
    assert {"density_patch", "density_patch_span"} <= set(OBSERVED_ENV_KEYS)  # evaluated with its own patch


def test_policy_observation_appends_the_patch_after_the_cue():
    obs = PolicyObservation(1, in_keys=("h", "o", "g", "ov", "tv", "s", "d"), density_cells=4)
    assert obs.feature_names == state_feature_names(1, search=True) + ["d_0", "d_1", "d_2", "d_3"]
    assert feature_names_for(len(obs.feature_names), 4) == obs.feature_names
    plain = PolicyObservation(2, in_keys=("h", "o", "g", "ov", "tv", "d"), density_cells=9)
    assert plain.feature_names == state_feature_names(2) + [f"d_{i}" for i in range(9)]
    with pytest.raises(ValueError, match="in_keys"):
        PolicyObservation(1, in_keys=("h", "o", "g", "ov", "tv"), density_cells=4)


def test_kbddpg_start_with_the_patch_is_the_prior():
    from test_learning_keys import ALGO

    from uav_torchrl.algos import make_actor, make_env

    env = make_env(EnvConfig(density_patch=5), None, num_envs=4, seed=1)
    actor = make_actor(ALGO, env)
    names = feature_names_for(env.observation_spec["policy_observation"].shape[-1], 25)
    assert names[-25:] == [f"d_{i}" for i in range(25)]
    td = env.reset()
    for _ in range(30):
        td = actor(td)
        obs = td["policy_observation"]
        col = {n: obs[:, i] for i, n in enumerate(names)}
        torch.testing.assert_close(
            td["action"][:, 0], (col["phi_g"] - 10 * col["phi_o"]).clamp(-1, 1), atol=1e-4, rtol=0
        )
        td = env.step(td)["next"]
    assert (obs[:, -25:] != 0.5).any()  # the patch is in the state, and it moved
