"""``env.obstacle_bearing_power`` (beyond the paper): phi_o to the d^-p weighted mean of
the obstacle cells within R instead of the nearest one, so that it does not flip between the two walls of a
corner (docs/study.md). Checked against a plain loop over cells and a corner by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from hypothesis import example, given, settings
from hypothesis import strategies as st

from tests.conftest import empty_env
from uav_torchrl.envs import EnvConfig

M, R = 125, 12.0


def weighted_bearing(obstacle: torch.Tensor, pos: tuple[float, float], heading: float, p: float) -> float:
    """Independent reference: sum over every cell c within R that is an obstacle or off the map of
    |c - pos|^-p (c - pos), its angle minus the heading. "Within R" in float32, as the env's FOV disc (a cell at
    distance R + 1e-6 is inside in float32)."""
    sx = sy = 0.0
    for x in range(math.floor(pos[0] - R) - 1, math.ceil(pos[0] + R) + 2):
        for y in range(math.floor(pos[1] - R) - 1, math.ceil(pos[1] + R) + 2):
            dx, dy = x - pos[0], y - pos[1]
            d2 = dx * dx + dy * dy
            fx, fy = np.float32(x) - np.float32(pos[0]), np.float32(y) - np.float32(pos[1])
            off_map = not (0 <= x < M and 0 <= y < M)
            if fx * fx + fy * fy <= np.float32(R * R) and (off_map or bool(obstacle[x, y])):
                w = max(d2, 1e-6) ** (-p / 2)
                sx, sy = sx + w * dx, sy + w * dy
    return math.remainder(math.atan2(sy, sx) - heading, 2 * math.pi)


@example(x=1.0, y=1.998046875, heading=0.0, p=1.0, blob=0)  # a cell at R + 4e-6: inside the float32 disc
@settings(max_examples=25, deadline=None)
@given(
    x=st.floats(1.0, 11.0),
    y=st.floats(1.0, 123.0),
    heading=st.floats(-math.pi, math.pi),
    p=st.sampled_from([1.0, 2.0, 4.0]),
    blob=st.integers(0, 2**16 - 1),
)
def test_weighted_bearing_equals_a_plain_loop_over_cells(x, y, heading, p, blob):
    """Near the left border (off-map cells count) with a random scatter of obstacle cells in the FOV."""
    g = torch.Generator().manual_seed(blob)
    obstacle = torch.zeros((1, M, M), dtype=torch.bool)
    cells = torch.randint(0, M, (40, 2), generator=g)
    cells[:, 0] = cells[:, 0] % 30  # most of them near the UAV
    obstacle[0, cells[:, 0], cells[:, 1]] = True
    obstacle[0, round(x), round(y)] = False  # the UAV's own cell is free
    env = empty_env(obstacle_bearing_power=p)
    env.reset()
    td = env.place(uav_position=torch.tensor([[x, y]]), uav_heading=torch.tensor([heading]), obstacle=obstacle)
    assert bool(td["obstacle_visible"])  # the off-map column x = -1 is within R of x <= 11; beyond, the scatter
    want = weighted_bearing(obstacle[0], (x, y), heading, p)
    got = float(td["obstacle_obs"][0, 1])
    assert math.remainder(got - want, 2 * math.pi) == pytest.approx(0.0, abs=1e-4)


def test_corner_bearing_points_into_the_corner_where_the_nearest_cell_points_at_one_wall():
    """At (3, 3) heading to the corner (-3 pi / 4): the walls x = -1 and y = -1 are symmetric about the diagonal,
    so the weighted mean lies dead ahead; the nearest cell (the paper) lies on one wall, pi / 4 to one side."""
    pos, heading = torch.tensor([[3.0, 3.0]]), torch.tensor([-3 * math.pi / 4])
    for p, want in ((2.0, 0.0), (0.0, math.pi / 4)):
        env = empty_env(obstacle_bearing_power=p)
        env.reset()
        td = env.place(uav_position=pos, uav_heading=heading)
        rho, phi = td["obstacle_obs"][0].tolist()
        assert rho == pytest.approx(4.0)  # the nearest off-map cell, either key
        assert abs(phi) == pytest.approx(want, abs=1e-5)


def test_the_default_is_the_nearest_cell_and_bad_values_are_named():
    assert EnvConfig().obstacle_bearing_power == 0.0
    for bad in (-1.0, 17.0, float("nan"), "two"):
        with pytest.raises(ValueError, match="obstacle_bearing_power"):
            EnvConfig.from_any(obstacle_bearing_power=bad)
