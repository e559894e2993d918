"""UAVSearchTrackEnv: specs, seeding, partial resets, and hand-computed dynamics, sensing and rewards."""

from __future__ import annotations

import math

import pytest
import torch
from conftest import empty_env
from hypothesis import given, settings
from hypothesis import strategies as st
from tensordict import TensorDict
from torchrl.envs.utils import check_env_specs

from uav_torchrl.envs import UAVSearchTrackEnv


def act(td, *omega):
    td["action"] = torch.tensor(omega, dtype=torch.float32).reshape(-1, 1)
    return td


@pytest.mark.parametrize("num_envs", [1, 16])
def test_check_env_specs(num_envs):
    check_env_specs(UAVSearchTrackEnv(num_envs=num_envs, seed=0))


def test_check_env_specs_with_acceleration_action():
    env = UAVSearchTrackEnv(num_envs=4, seed=0, action_accel=True)
    assert env.action_spec.shape == (4, 2)
    check_env_specs(env)


def test_same_seed_same_rollout_different_seed_differs():
    def roll(seed):
        env = UAVSearchTrackEnv(num_envs=8, seed=seed)
        torch.manual_seed(123)  # rand actions use the global RNG; the env uses its own generator
        return env.rollout(120, break_when_any_done=False)

    a, b, c = roll(7), roll(7), roll(8)
    for key in ("uav_position", "target_position", "observation", "reward", "entropy"):
        assert torch.equal(a["next", key], b["next", key]), key
    assert not torch.equal(a["next", "target_position"], c["next", "target_position"])


def test_set_seed_reproduces_maps():
    env = UAVSearchTrackEnv(num_envs=2, seed=0)
    env.set_seed(11)
    env.reset()
    m1 = env.world_maps(1)["obstacle"].copy()
    env.set_seed(11)
    env.reset()
    assert (env.world_maps(1)["obstacle"] == m1).all()
    env.reset()
    assert not (env.world_maps(1)["obstacle"] == m1).all()


def test_map_bank_reuses_its_maps_and_follows_the_seed():
    env = UAVSearchTrackEnv(num_envs=16, seed=3, map_bank=3)
    bank = [m.numpy() for m in env._bank[0]]
    seen = set()
    for _ in range(4):
        env.reset()
        for w in range(16):
            match = [i for i, b in enumerate(bank) if (env.world_maps(w)["obstacle"] == b).all()]
            assert len(match) == 1  # every world flies one of the three bank maps
            seen.add(match[0])
    assert seen == {0, 1, 2}
    again = UAVSearchTrackEnv(num_envs=16, seed=3, map_bank=3)
    assert all(torch.equal(a, b) for a, b in zip(env._bank[0], again._bank[0], strict=True))
    env.set_seed(4)
    assert not torch.equal(env._bank[0], again._bank[0])
    with pytest.raises(ValueError, match="env.map_bank=3: not with world_seeds"):
        UAVSearchTrackEnv(num_envs=2, map_bank=3, world_seeds=[0, 1])


def test_partial_reset_changes_only_masked_worlds():
    env = UAVSearchTrackEnv(num_envs=4, seed=2)
    td = env.reset()
    for _ in range(5):
        td = env.step(act(td, 0.1, 0.1, 0.1, 0.1))["next"]
    before = td.clone()
    maps_before = [env.world_maps(w)["obstacle"].copy() for w in range(4)]
    mask = torch.tensor([[False], [True], [False], [True]])
    td.set("_reset", mask)
    out = env.reset(td)
    for w in (0, 2):
        assert torch.equal(out["uav_position"][w], before["uav_position"][w])
        assert int(out["step_count"][w]) == 5
        assert (env.world_maps(w)["obstacle"] == maps_before[w]).all()
    for w in (1, 3):
        assert int(out["step_count"][w]) == 0
        assert not torch.equal(out["uav_position"][w], before["uav_position"][w])
        assert (out["uav_history"][w] == out["uav_position"][w]).all()
        assert not out["done"][w].any()
    assert torch.equal(out["done"][[0, 2]], before["done"][[0, 2]])


def test_rollout_with_auto_reset_runs_past_episode_ends():
    env = UAVSearchTrackEnv(num_envs=4, seed=0, max_steps=30)
    r = env.rollout(95, break_when_any_done=False)
    assert bool((r["next", "done"].sum(dim=1) >= 3).all())  # episodes end by step 30 at the latest
    assert int(r["next", "step_count"].max()) == 30
    assert int(r["step_count"].max()) <= 29


def test_unicycle_step_matches_hand_computation():
    env = empty_env(num_envs=2)
    env.reset()
    td = env.place(
        uav_position=torch.tensor([[60.0, 60.0], [30.0, 40.0]]),
        uav_heading=torch.tensor([0.0, 1.0]),
        target_position=torch.tensor([[5.0, 5.0], [100.0, 100.0]]),
    )
    nxt = env.step(act(td, 0.5, -1.0))["next"]
    # theta_{t+1} = theta + omega dt; x_{t+1} = x + v cos(theta_{t+1}) dt (v = 3, dt = 1)
    exp0 = (60 + 3 * math.cos(0.5), 60 + 3 * math.sin(0.5))
    exp1 = (30 + 3 * math.cos(0.0), 40 + 3 * math.sin(0.0))
    assert torch.allclose(nxt["uav_position"], torch.tensor([exp0, exp1]), atol=1e-5)
    assert torch.allclose(nxt["uav_heading"].squeeze(1), torch.tensor([0.5, 0.0]), atol=1e-6)
    # omega is clipped to [-1, 1]
    nxt2 = env.step(act(nxt, 5.0, 0.0))["next"]
    assert abs(float(nxt2["uav_heading"][0]) - 1.5) < 1e-6
    assert torch.equal(nxt2["uav_history"][:, -1], nxt2["uav_position"])
    assert torch.equal(nxt2["uav_history"][:, -2], nxt["uav_position"])
    assert torch.equal(nxt2["uav_history"][:, 0], td["uav_position"])


def test_acceleration_action_changes_speed():
    env = empty_env(action_accel=True, accel_max=0.5)
    env.reset()
    td = env.place(uav_position=torch.tensor([[60.0, 60.0]]), uav_heading=torch.tensor([0.0]))
    td["action"] = torch.tensor([[0.0, 2.0]])  # a clipped to 0.5: v = 3.5
    nxt = env.step(td)["next"]
    assert torch.allclose(nxt["uav_position"], torch.tensor([[63.5, 60.0]]))
    assert float(nxt["uav_speed"]) == pytest.approx(3.5)


def test_fov_coverage_counts_lattice_points_in_disc():
    env = empty_env()
    env.reset()
    td = env.place(uav_position=torch.tensor([[60.0, 60.0]]))
    # cells with (x - 60)^2 + (y - 60)^2 <= 144, counted by brute force
    n = sum(1 for x in range(125) for y in range(125) if (x - 60) ** 2 + (y - 60) ** 2 <= 144)
    assert n == 441
    assert float(td["coverage"]) == pytest.approx(n / 125**2)
    maps = env.world_maps(0)
    assert maps["covered"].sum() == n


def test_fov_clipped_at_the_border_and_obstacles_excluded_from_coverage():
    obstacle = torch.zeros((1, 125, 125), dtype=torch.bool)
    obstacle[0, 10:14, 0:5] = True
    env = empty_env()
    env.reset()
    td = env.place(uav_position=torch.tensor([[2.0, 3.0]]), obstacle=obstacle)
    inside = [(x, y) for x in range(125) for y in range(125) if (x - 2) ** 2 + (y - 3) ** 2 <= 144]
    free = [c for c in inside if not (10 <= c[0] < 14 and c[1] < 5)]
    assert float(td["coverage"]) == pytest.approx(len(free) / (125 * 125 - 20))


def test_target_observation_and_occlusion():
    env = empty_env(num_envs=3, target_speed=0.0, target_controls=[[0.0, 0.0]])
    env.reset()
    occ = torch.zeros((3, 125, 125), dtype=torch.bool)
    occ[2, 66, 64] = True  # world 2: the target cell is in an occlusion zone
    td = env.place(
        uav_position=torch.tensor([[60.0, 60.0], [60.0, 60.0], [60.0, 60.0]]),
        uav_heading=torch.tensor([0.0, math.pi / 2, 0.0]),
        target_position=torch.tensor([[66.0, 64.0], [90.0, 60.0], [66.0, 64.0]]),
        occlusion=occ,
    )
    vis = td["target_visible"].squeeze(1).tolist()
    assert vis == [True, False, False]  # world 1: 30 cells away > R
    rho, phi = td["target_obs"][0].tolist()
    assert rho == pytest.approx(math.hypot(6, 4), abs=1e-5)
    assert phi == pytest.approx(math.atan2(4, 6), abs=1e-5)
    assert td["target_obs"][1].tolist() == [12.0, 0.0]  # sentinel (R, 0)
    assert td["observation"][0].tolist()[4:] == [1.0, 0.0]


def test_nearest_obstacle_and_border_are_sensed():
    obstacle = torch.zeros((2, 125, 125), dtype=torch.bool)
    obstacle[0, 65, 60] = True
    obstacle[0, 60, 68] = True
    env = empty_env(num_envs=2)
    env.reset()
    td = env.place(
        uav_position=torch.tensor([[60.0, 60.0], [60.0, 5.0]]),
        uav_heading=torch.tensor([math.pi / 2, 0.0]),
        obstacle=obstacle,
    )
    assert td["obstacle_visible"].squeeze(1).tolist() == [True, True]
    rho, phi = td["obstacle_obs"][0].tolist()
    assert rho == pytest.approx(5.0) and phi == pytest.approx(-math.pi / 2, abs=1e-6)  # right of heading
    rho1, phi1 = td["obstacle_obs"][1].tolist()
    assert rho1 == pytest.approx(6.0) and phi1 == pytest.approx(-math.pi / 2, abs=1e-6)  # y = -1 off-map


def test_collision_with_border_and_obstacle_terminates_with_k4():
    obstacle = torch.zeros((2, 125, 125), dtype=torch.bool)
    obstacle[1, 62, 60] = True  # thin obstacle crossed mid-step
    env = empty_env(num_envs=2)
    env.reset()
    td = env.place(
        uav_position=torch.tensor([[123.0, 60.0], [60.0, 60.0]]),
        uav_heading=torch.tensor([0.0, 0.0]),
        target_position=torch.tensor([[5.0, 5.0], [5.0, 5.0]]),
        obstacle=obstacle,
    )
    nxt = env.step(act(td, 0.0, 0.0))["next"]
    assert nxt["terminated"].squeeze(1).tolist() == [True, True]
    assert nxt["done"].all()
    assert nxt["reward_terms", "collision"].squeeze(1).tolist() == [-200.0, -200.0]


def test_tracking_reward_loss_penalty_and_total():
    env = empty_env(target_speed=0.0, target_controls=[[0.0, 0.0]])
    env.reset()
    td = env.place(
        uav_position=torch.tensor([[60.0, 60.0]]),
        uav_heading=torch.tensor([0.0]),
        target_position=torch.tensor([[58.0, 60.0]]),
    )
    assert bool(td["target_visible"])
    seen = []
    for _ in range(6):  # fly away at 3 cells/step: distance 5, 8, 11, 14, ...
        td = env.step(act(td, 0.0))["next"]
        t = td["reward_terms"]
        seen.append((bool(td["target_visible"]), float(t["tracking"]), float(t["loss"])))
        total = sum(float(t[k]) for k in ("search", "tracking", "loss", "collision"))
        assert float(td["reward"]) == pytest.approx(total, abs=1e-4)
    assert seen[:4] == [(True, 5.0, 0.0), (True, 5.0, 0.0), (True, 5.0, 0.0), (False, 0.0, -25.0)]
    assert seen[4:] == [(False, 0.0, 0.0), (False, 0.0, 0.0)]


def test_truncation_at_max_steps():
    env = empty_env(max_steps=7)
    env.reset()
    td = env.place(uav_position=torch.tensor([[60.0, 60.0]]))
    for t in range(1, 8):
        td = env.step(act(td, 0.5))["next"]
        assert bool(td["truncated"]) == (t == 7)
        assert int(td["step_count"]) == t


def test_target_markov_chain_self_transition_rate():
    env = empty_env(num_envs=256, target_p_l=0.8, seed=4)
    td = env.reset()
    prev = env._state["tgt_ctrl"].clone()
    stays, total = 0, 0
    for _ in range(40):
        td = env.step(act(td, *([0.0] * 256)))["next"]
        cur = env._state["tgt_ctrl"]
        stays += int((cur == prev).sum())
        total += 256
        prev = cur.clone()
    assert abs(stays / total - 0.8) < 0.02  # 10,240 transitions: std of the rate is 0.004


def test_target_speed_and_heading_follow_the_unicycle_model():
    env = empty_env(target_speed=0.5, target_controls=[[0.0, 0.2]])
    env.reset()
    td = env.place(
        uav_position=torch.tensor([[20.0, 20.0]]),
        target_position=torch.tensor([[60.0, 60.0]]),
        target_heading=torch.tensor([0.0]),
    )
    nxt = env.step(act(td, 0.0))["next"]
    exp = torch.tensor([[60 + 0.5 * math.cos(0.2), 60 + 0.5 * math.sin(0.2)]])
    assert torch.allclose(nxt["target_position"], exp, atol=1e-5)


@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 10_000), obstacles=st.integers(0, 6), speed=st.sampled_from([0.25, 0.5, 1.0]))
def test_positions_stay_in_map_and_target_never_in_obstacle(seed, obstacles, speed):
    env = UAVSearchTrackEnv(num_envs=16, seed=seed, num_obstacles=obstacles, target_speed=speed, max_steps=150)
    g = torch.Generator().manual_seed(seed)
    td = env.reset()
    m = env.config.size
    for _ in range(150):
        td["action"] = torch.rand((16, 1), generator=g) * 2 - 1
        maps = [env.world_maps(w)["obstacle"] for w in range(16)]  # before done worlds are redrawn
        out, td = env.step_and_maybe_reset(td)
        nxt = out["next"]
        tgt = nxt["target_position"]
        cells = tgt.round().long()  # cell (x, y) spans [x - 0.5, x + 0.5)
        assert bool(((cells >= 0) & (cells <= m - 1)).all())
        for w in range(16):
            assert not maps[w][cells[w, 0], cells[w, 1]]
        alive = ~nxt["terminated"].squeeze(1)
        uav = nxt["uav_position"][alive]
        assert bool(((uav >= -0.5) & (uav < m - 0.5)).all())  # only a collision leaves the map
        assert bool(((nxt["coverage"] >= 0) & (nxt["coverage"] <= 1)).all())


def test_start_positions_are_free():
    env = UAVSearchTrackEnv(num_envs=64, seed=9, num_obstacles=6)
    td = env.reset()
    for w in range(64):
        maps = env.world_maps(w)
        u = td["uav_position"][w]
        cx, cy = torch.meshgrid(torch.arange(125.0), torch.arange(125.0), indexing="ij")
        near = (cx - u[0]) ** 2 + (cy - u[1]) ** 2 <= env.config.start_clearance**2
        assert not maps["obstacle"][near.numpy()].any()
        t = td["target_position"][w].round().long()
        assert not maps["obstacle"][t[0], t[1]]


def test_render_returns_rgb_array():
    env = UAVSearchTrackEnv(num_envs=2, seed=0)
    env.reset()
    img = env.render(1, scale=3)
    assert img.shape == (375, 375, 3) and img.dtype.name == "uint8"
    assert (img == 30).all(axis=-1).any()  # obstacles drawn


def test_save_episode_picture(tmp_path):
    from uav_torchrl.viz import save_episode_picture

    env = UAVSearchTrackEnv(num_envs=1, seed=0)
    td = env.reset()
    for _ in range(20):
        td = env.step(act(td, 0.2))["next"]
    path = save_episode_picture(env, tmp_path / "ep.png")
    assert path.stat().st_size > 10_000
    assert not list(tmp_path.glob("*.tmp.png"))


def test_step_output_is_not_mutated_later():
    env = UAVSearchTrackEnv(num_envs=2, seed=0)
    td = env.reset()
    first = env.step(act(td, 0.1, 0.1))["next"]
    snap = first.clone()
    env.step(act(first.clone(), 0.3, 0.3))
    env.reset(TensorDict({"_reset": torch.tensor([[True], [True]])}, batch_size=[2]))
    assert (first.exclude("action") == snap.exclude("action")).all()


@settings(max_examples=40, deadline=None)
@given(
    worlds=st.integers(1, 6),
    k1=st.integers(1, 9),
    seed=st.integers(0, 2**31 - 1),
    dtype=st.sampled_from([torch.float64, torch.uint8]),
)
def test_window_row_write_back_equals_a_per_cell_scatter(worlds, k1, seed, dtype):
    """The FOV kernel writes each window back row by row through an overlapping unfold view
    (envs/fov.py ``_write_rows``): the same grid, cell for cell, as scattering every window cell, and
    cells outside the windows are untouched."""
    from uav_torchrl.envs.fov import _rows, _write_rows

    g = torch.Generator().manual_seed(seed)
    side = k1 + 4  # each world: a side x side block of the flat grid, one window in it
    grid = torch.randint(0, 200, (worlds * side * side,), generator=g).to(dtype)
    r0 = torch.randint(0, side - k1 + 1, (worlds,), generator=g)
    c0 = torch.randint(0, side - k1 + 1, (worlds,), generator=g)
    origin = torch.arange(worlds) * side * side + r0 * side + c0
    flat = (origin[:, None, None] + torch.arange(k1)[None, :, None] * side + torch.arange(k1)[None, None, :]).reshape(
        worlds, -1
    )
    starts = flat[:, ::k1].reshape(-1)
    values = torch.randint(0, 200, (worlds * k1, k1), generator=g).to(dtype)
    expected = grid.clone()
    for i, cell in enumerate(flat.reshape(-1).tolist()):  # the plain per-cell write
        expected[cell] = values.reshape(-1)[i]
    assert torch.equal(_rows(grid, starts, k1), grid[flat.reshape(-1)].reshape(-1, k1))  # what the kernel reads
    _write_rows(grid, starts, flat, values)
    assert torch.equal(grid, expected)


@pytest.mark.slow
def test_compiled_fov_kernel_matches_eager():
    def roll(compile_fov):
        env = UAVSearchTrackEnv(num_envs=256, seed=3, compile_fov=compile_fov, max_steps=40)
        torch.manual_seed(0)
        return env.rollout(40, break_when_any_done=False)

    a, b = roll(False), roll(True)
    assert torch.equal(a["next", "coverage"], b["next", "coverage"])
    assert torch.equal(a["next", "observation"], b["next", "observation"])
    assert torch.allclose(a["next", "entropy"], b["next", "entropy"], atol=1e-9)


def test_literal_numpy_reference_env_follows_the_same_formulas():
    """benchmarks/reference_env.py (full-map density update and entropy every step, Sec 3.2) reproduces the
    batched env's UAV path, entropy H_t and coverage: it is a fair yardstick for env_throughput.py."""
    import sys
    from pathlib import Path

    import numpy as np

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    from reference_env import LiteralEnv

    env = UAVSearchTrackEnv(num_envs=1, seed=3, num_obstacles=0)
    env.reset()
    td = env.place(uav_position=torch.tensor([[62.0, 62.0]]), uav_heading=torch.tensor([0.0]))
    maps = env.world_maps(0)
    ref = LiteralEnv(env.config, maps["obstacle"], maps["occlusion"])
    ref.reset(td["uav_position"][0].numpy(), 0.0, td["target_position"][0].numpy(), 0.0)
    for _ in range(120):
        td["action"] = torch.tensor([[0.1]])
        td = env.step(td)["next"]
        ref.step(0.1)
        assert np.allclose(td["uav_position"][0].numpy(), ref.pos, atol=1e-3)
        assert abs(float(td["entropy"][0, 0]) - ref.entropy) < 1e-4
    # within 5 cells: float32 (env) and float64 (reference) positions differ at the FOV edge
    assert float(td["coverage"][0, 0]) == pytest.approx(ref.covered.mean(), abs=5 / 125**2)


@pytest.mark.parametrize(
    "action,match",
    [
        (torch.tensor([[float("nan")], [0.0]]), "non-finite"),
        (torch.tensor([[0.0], [float("inf")]]), "non-finite"),
        (torch.zeros(2, 2), r"shape \(2, 2\)"),
        (torch.zeros(2), r"shape \(2,\)"),
        (torch.zeros(2, 1, dtype=torch.bool), "dtype"),
        (torch.zeros(2, 1, dtype=torch.float64), "dtype torch.float64"),
        (torch.zeros(2, 1, dtype=torch.int64), "dtype torch.int64"),
    ],
)
def test_bad_actions_get_one_error_naming_action(action, match):
    env = UAVSearchTrackEnv(num_envs=2, seed=0)
    td = env.reset()
    td["action"] = action
    with pytest.raises(ValueError, match=rf"^action.*{match}"):
        env.step(td)


def test_out_of_range_actions_are_clipped():
    a, b = UAVSearchTrackEnv(num_envs=2, seed=0), UAVSearchTrackEnv(num_envs=2, seed=0)
    ta, tb = a.reset(), b.reset()
    ta["action"] = torch.tensor([[5.0], [-0.3]])  # 5 rad/step clips to omega_max = 1
    tb["action"] = torch.tensor([[1.0], [-0.3]])
    assert torch.equal(a.step(ta)["next", "uav_position"], b.step(tb)["next", "uav_position"])
