"""The safety filter on the heading rate (``env.shield_horizon``; beyond the paper): the commanded rate
is flown when its constant-rate arc stays clear for H steps, else the nearest rate among those clear the longest."""

from __future__ import annotations

import math

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv


def open_map(env: UAVSearchTrackEnv) -> torch.Tensor:
    m = env.config.size
    return torch.zeros((env.num_envs, m, m), dtype=torch.bool)


def walled(env: UAVSearchTrackEnv, x0: int) -> torch.Tensor:
    """A map whose cells x >= x0 are all obstacle: a wall across the whole map."""
    grid = open_map(env)
    grid[:, x0:, :] = True
    return grid


def arc_steps_clear(grid: torch.Tensor, pos: tuple[float, float], theta: float, rate: float, v: float, h: int) -> int:
    """Steps of a constant-rate arc before it first touches an obstacle cell or leaves the map, sampled every
    1/20 of a step: a straightforward loop, independent of the env's vectorised check."""
    m = grid.shape[0]
    x, y = pos
    for k in range(1, h + 1):
        th = theta + rate * k
        for j in range(1, 21):
            px, py = x + v * math.cos(th) * j / 20, y + v * math.sin(th) * j / 20
            cx, cy = round(px), round(py)
            if not (0 <= cx < m and 0 <= cy < m) or grid[cx, cy]:
                return k - 1
        x, y = x + v * math.cos(th), y + v * math.sin(th)
    return h


def test_off_by_default_and_checked():
    assert EnvConfig().shield_horizon == 0
    with pytest.raises(ValueError, match=r"env\.shield_horizon=-1"):
        EnvConfig(shield_horizon=-1).validate()
    with pytest.raises(ValueError, match=r"env\.shield_horizon=5: .*beyond the sensing range fov_radius = 12"):
        EnvConfig(shield_horizon=5).validate()  # 5 steps x 3 cells > R = 12
    EnvConfig(shield_horizon=4).validate()
    off = UAVSearchTrackEnv(num_envs=2, seed=0)
    omega = torch.tensor([0.3, -0.7])
    assert torch.equal(off.shielded_rate(torch.zeros(2, 2), torch.zeros(2), torch.full((2,), 3.0), omega), omega)
    with pytest.raises(ValueError, match=r"env\.shield_rates=1"):
        EnvConfig(shield_horizon=4, shield_rates=1).validate()


def test_a_wall_ahead_is_turned_away_from_where_the_unfiltered_uav_hits_it():
    hits = {}
    for h in (0, 4):
        env = UAVSearchTrackEnv(num_envs=2, seed=1, shield_horizon=h, num_obstacles=0, num_occlusions=0)
        env.reset()
        td = env.place(
            uav_position=torch.tensor([[50.0, 60.0], [50.0, 60.0]]),
            uav_heading=torch.zeros(2),
            obstacle=walled(env, 62),
        )
        hit = torch.zeros(2, dtype=torch.bool)
        for _ in range(6):  # straight ahead at 3 cells/step: the wall is 12 cells away
            td["action"] = torch.zeros(2, 1)
            td = env.step(td)["next"]
            hit |= td["terminated"][:, 0]
            if td["done"].all():
                break
        hits[h] = hit
    assert hits[0].all()
    assert not hits[4].any()


@settings(max_examples=40, deadline=None)
@given(
    st.floats(20.0, 100.0),
    st.floats(-math.pi, math.pi),
    st.floats(-1.0, 1.0),
    st.integers(1, 4),
    st.integers(45, 110),
)
def test_the_flown_rate_is_the_commanded_one_if_clear_else_the_nearest_clear_the_longest(y, theta, omega, h, x0):
    env = UAVSearchTrackEnv(num_envs=1, seed=0, shield_horizon=h, num_obstacles=0, num_occlusions=0)
    env.reset()
    grid = walled(env, x0)
    pos = (40.0, y)
    env.place(uav_position=torch.tensor([pos]), uav_heading=torch.tensor([theta]), obstacle=grid)
    flown = float(
        env.shielded_rate(torch.tensor([pos]), torch.tensor([theta]), torch.tensor([3.0]), torch.tensor([omega]))[0]
    )
    cands = [omega] + torch.linspace(-1, 1, 11).tolist()
    clear = [arc_steps_clear(grid[0], pos, theta, c, 3.0, h) for c in cands]
    if clear[0] == h:
        assert flown == pytest.approx(omega)
    else:
        best = max(clear)
        longest = [c for c, k in zip(cands, clear, strict=True) if k == best]
        gap = min(abs(c - omega) for c in longest)
        # rates equally near in float32 (omega ~ 0 between -0.6 and +0.6) are a tie the env may break either way
        nearest = [c for c in longest if abs(c - omega) - gap < 1e-6]
        assert any(flown == pytest.approx(c, abs=1e-6) for c in nearest), (flown, nearest)


@settings(max_examples=25, deadline=None)
@given(st.floats(-1.0, 1.0), st.integers(1, 4))
def test_in_open_space_the_filter_changes_nothing(omega, h):
    outs = []
    for shield in (0, h):
        env = UAVSearchTrackEnv(num_envs=1, seed=5, shield_horizon=shield, num_obstacles=0, num_occlusions=0)
        env.reset()
        td = env.place(uav_position=torch.tensor([[62.0, 62.0]]), uav_heading=torch.tensor([0.3]))
        td["action"] = torch.tensor([[omega]])
        outs.append(env.step(td)["next"])
    torch.testing.assert_close(outs[0]["uav_position"], outs[1]["uav_position"])
    torch.testing.assert_close(outs[0]["uav_heading"], outs[1]["uav_heading"])


def test_the_straight_line_policy_crashes_without_the_filter_and_never_with_it():
    from uav_torchrl.evaluate import evaluate_policy

    crashes = {}
    for h in (0, 2):
        _, data = evaluate_policy("straight", EnvConfig(max_steps=120, shield_horizon=h), episodes=6, suite_seed=4)
        crashes[h] = int(data["collision"].sum())
    assert crashes[0] == 6  # 360 cells of straight flight leave a 125-cell map
    assert crashes[2] == 0
