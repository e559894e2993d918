"""State-extraction transforms (Sec 3.1) against hand-computed arrays."""

from __future__ import annotations

import pytest
import torch
from conftest import empty_env
from tensordict import TensorDict
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import check_env_specs

from uav_torchrl.envs import UAVSearchTrackEnv
from uav_torchrl.transforms import (
    DynamicWindowAverage,
    PolicyObservation,
    TrajectoryCentering,
    make_state_transforms,
    window_sizes,
)


def test_window_sizes_follow_the_window_function():
    # W(i) = w0 + d * floor(i / u): w0 = 1, d = 4, u = 3
    assert window_sizes(1, 4, 3, 12) == [1, 1, 1, 5, 5, 5, 9, 9, 9, 13, 13, 13]
    assert sum(window_sizes(1, 4, 3, 12)) == 84  # fits the 100-point history; 13 windows need 101


def test_centring_by_hand():
    hist = torch.tensor([[[1.0, 2.0], [4.0, 6.0], [5.0, 5.0]]])
    td = TensorDict({"uav_history": hist}, batch_size=[1])
    out = TrajectoryCentering()._call(td)["uav_history_centred"]
    assert torch.equal(out, torch.tensor([[[-4.0, -3.0], [-1.0, 1.0], [0.0, 0.0]]]))


def test_window_average_by_hand_short_history():
    # history of 7 points (oldest first) p_j = (j, 10 j); w0 = 1, d = 2, u = 2: W = 1, 1, 3
    hist = torch.stack([torch.arange(7.0), 10 * torch.arange(7.0)], dim=-1)[None]
    t = DynamicWindowAverage(w0=1, d=2, u=2, num_windows=3, in_key="h", out_key="out")
    out = t._call(TensorDict({"h": hist}, batch_size=[1]))["out"][0]
    # window 0: p6; window 1: p5; window 2: mean(p2, p3, p4) = (3, 30); p0, p1 unused
    assert torch.allclose(out, torch.tensor([6.0, 60.0, 5.0, 50.0, 3.0, 30.0]))


def test_window_average_at_episode_start_is_zero_after_centring():
    env = empty_env(num_envs=2)
    tenv = TransformedEnv(env, make_state_transforms(env.config))
    td = tenv.reset()
    assert torch.equal(td["h_s"], torch.zeros(2, 24))  # history = start position repeated


def test_window_average_after_k_steps_counts_start_padding():
    env = empty_env(num_envs=1)
    tenv = TransformedEnv(env, make_state_transforms(env.config, {"normalise": False}))
    tenv.reset()
    td = env.place(uav_position=torch.tensor([[60.0, 60.0]]), uav_heading=torch.tensor([0.0]))
    td = tenv.transform(td)
    for _ in range(4):  # fly straight along +x: positions 63, 66, 69, 72
        td["action"] = torch.zeros(1, 1)
        td = tenv.step(td)["next"]
    h = td["h_s"][0].view(12, 2)
    # windows (newest first) of sizes 1, 1, 1, 5: p_t = 72; 69 -> -3; 66 -> -6;
    # window 3 = mean(63, 60, 60, 60, 60) - 72 = -11.4 (before the start: the start position)
    assert torch.allclose(h[:4, 0], torch.tensor([0.0, -3.0, -6.0, -11.4]), atol=1e-5)
    assert torch.allclose(h[:, 1], torch.zeros(12))
    assert torch.allclose(h[4:, 0], torch.full((8,), -12.0))  # all before the start: 60 - 72


def test_policy_observation_layout_and_names():
    t = PolicyObservation(num_windows=2, history_scale=0.5, rho_scale=0.1)
    td = TensorDict(
        {
            "h_s": torch.tensor([[2.0, 4.0, 6.0, 8.0]]),
            "obstacle_obs": torch.tensor([[5.0, 0.2]]),
            "target_obs": torch.tensor([[10.0, -0.3]]),
            "obstacle_visible": torch.tensor([[True]]),
            "target_visible": torch.tensor([[False]]),
        },
        batch_size=[1],
    )
    out = t._call(td)["policy_observation"][0]
    assert torch.allclose(out, torch.tensor([1.0, 2.0, 3.0, 4.0, 0.5, 0.2, 1.0, -0.3, 1.0, 0.0]))
    assert t.feature_names == [
        "h_0_x",
        "h_0_y",
        "h_1_x",
        "h_1_y",
        "rho_o",
        "phi_o",
        "rho_g",
        "phi_g",
        "obstacle_visible",
        "target_visible",
    ]


@pytest.mark.parametrize("num_envs", [1, 16])
def test_transformed_env_specs(num_envs):
    env = UAVSearchTrackEnv(num_envs=num_envs, seed=0)
    check_env_specs(TransformedEnv(env, make_state_transforms(env.config)))


def test_partial_reset_through_transforms():
    env = UAVSearchTrackEnv(num_envs=3, seed=1)
    tenv = TransformedEnv(env, make_state_transforms(env.config))
    td = tenv.reset()
    for _ in range(6):
        td["action"] = torch.full((3, 1), 0.2)
        td = tenv.step(td)["next"]
    before = td["h_s"].clone()
    td.set("_reset", torch.tensor([[False], [True], [False]]))
    out = tenv.reset(td)
    assert torch.equal(out["h_s"][1], torch.zeros(24))  # reset world: history collapsed to its start
    assert torch.equal(out["h_s"][[0, 2]], before[[0, 2]])
    assert out["policy_observation"].shape == (3, 30)


@pytest.mark.parametrize(
    "kw,key",
    [({"w0": 0}, "w0"), ({"w0": -2}, "w0"), ({"u": 0}, "u"), ({"d": -1}, "d"), ({"num_windows": 0}, "num_windows")],
)
def test_bad_window_parameters_are_named(kw, key):
    with pytest.raises(ValueError, match=f"state.{key}="):
        DynamicWindowAverage(**kw)


def test_windows_longer_than_history_are_refused():
    env = UAVSearchTrackEnv(num_envs=1, seed=0)
    with pytest.raises(ValueError, match="state.num_windows=13"):
        _ = TransformedEnv(env, make_state_transforms(env.config, {"num_windows": 13})).observation_spec


def test_unknown_state_key():
    with pytest.raises(ValueError, match="state.width=3"):
        make_state_transforms(UAVSearchTrackEnv(num_envs=1, seed=0).config, {"width": 3})


def test_state_groups_are_the_schema_and_its_two_keys():
    import dataclasses

    from omegaconf import OmegaConf

    from uav_torchrl.config import StateConfig
    from uav_torchrl.experiments.common import group_config

    paper = dataclasses.asdict(StateConfig())
    assert OmegaConf.to_container(group_config("state", "paper")) == paper
    assert OmegaConf.to_container(group_config("state", "default")) == {**paper, "frame": "body", "search_flag": True}
