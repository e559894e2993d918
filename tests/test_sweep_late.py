"""The late and coverage-aware sweep (``env.sweep_from_step``, ``env.sweep_skip_covered``; beyond the paper
22): the sweep cue speaks from step T on, restarting there, and its cursor passes over waypoints already seen."""

from __future__ import annotations

import math

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv
from uav_torchrl.envs.fov import COVERED
from uav_torchrl.envs.sweep import CoverageSweep, coverage_waypoints


def steer(td: dict, env: UAVSearchTrackEnv, k: int) -> torch.Tensor:
    """Deterministic varied turns, the same for every env built with the same seed."""
    return torch.sin(0.3 * k + torch.arange(env.num_envs, dtype=torch.float32))[:, None] * 0.8


def test_the_cue_is_silent_before_step_t_and_restarts_the_sweep_at_the_nearest_waypoint():
    kw = {"num_envs": 5, "seed": 2, "sweep_cue": True, "max_steps": 120}
    late = UAVSearchTrackEnv(**kw, sweep_from_step=40)
    td = late.reset()
    wps = coverage_waypoints(late.config.size, late.config.fov_radius).tolist()
    for k in range(80):
        step = int(td["step_count"][0, 0])
        if step < 40:
            assert (td["search_obs"] == 0).all(), f"step {step}"
        if step == 40:  # the cursor restarted at the nearest waypoint (or the next, if reached at once)
            for w in range(5):
                x, y = td["uav_position"][w].tolist()
                near = min(range(len(wps)), key=lambda i: math.hypot(wps[i][0] - x, wps[i][1] - y))
                assert int(late._state["sweep_wp"][w]) in (near, (near + 1) % len(wps))
            bearing = late._sweep.bearing(late._state["sweep_wp"], td["uav_position"], td["uav_heading"][:, 0])
            torch.testing.assert_close(td["search_obs"][:, 0], bearing)
            assert (td["search_obs"] != 0).all()
        td["action"] = steer(td, late, k)
        td = late.step(td)["next"]
    assert int(td["step_count"][0, 0]) == 80


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 12), st.data())
def test_skip_covered_is_the_first_open_waypoint_on_the_cycle(k, data):
    covered = torch.tensor(data.draw(st.lists(st.lists(st.booleans(), min_size=k, max_size=k), min_size=1, max_size=5)))
    wp = torch.tensor(data.draw(st.lists(st.integers(0, k - 1), min_size=len(covered), max_size=len(covered))))
    got = CoverageSweep.skip_covered(wp, covered)
    for w in range(len(wp)):  # a straightforward walk round the cycle
        want = int(wp[w])
        for i in range(k):
            if not covered[w, (int(wp[w]) + i) % k]:
                want = (int(wp[w]) + i) % k
                break
        assert int(got[w]) == want


def test_start_uncovered_is_the_nearest_open_waypoint_and_lane_points_join_the_neighbours():
    sweep = CoverageSweep(EnvConfig())
    wps = sweep.waypoints
    k = len(wps)
    pos = wps[[3, 10]] + 0.5
    covered = torch.zeros(2, k, dtype=torch.bool)
    covered[0, 3] = True  # world 0: its nearest waypoint is seen, so another one is taken
    got = sweep.start_uncovered(pos, covered)
    assert int(got[1]) == 10
    d = (wps - pos[0]).norm(dim=1)
    d[3] = float("inf")
    assert int(got[0]) == int(d.argmin())
    assert int(sweep.start_uncovered(pos, torch.ones(2, k, dtype=torch.bool))[0]) == 3  # all seen: the nearest
    lanes = sweep.lane_points(samples=5)
    assert lanes.shape == (k, 2, 5, 2)
    torch.testing.assert_close(lanes[:, 0, 0], wps.roll(1, 0))
    torch.testing.assert_close(lanes[:, 0, -1], wps)
    torch.testing.assert_close(lanes[:, 1, 0], wps)
    torch.testing.assert_close(lanes[:, 1, -1], wps.roll(-1, 0))


def test_the_coverage_aware_cursor_goes_to_the_one_lane_not_yet_seen():
    empty = {"num_envs": 1, "seed": 0, "sweep_cue": True, "num_obstacles": 0, "num_occlusions": 0}
    env = UAVSearchTrackEnv(**empty, sweep_skip_covered=1.0)
    td = env.reset()
    k = len(env._sweep.waypoints)
    start = int(env._state["sweep_wp"][0])
    j = (start + k // 2) % k  # a waypoint half the cycle away
    env._cells |= COVERED  # everything seen ...
    p = env._p
    for x, y in env._lane_cells[j, 1, 1:-1].tolist():  # ... but the lane out of waypoint j (its ends are shared)
        env._cells[0, x + p, y + p] &= ~COVERED
    td["action"] = torch.zeros(1, 1)
    td = env.step(td)["next"]
    assert int(env._state["sweep_wp"][0]) == j  # both j and j + 1 join that lane; j comes first on the cycle
    plain = UAVSearchTrackEnv(**empty)
    tp = plain.reset()
    plain._cells |= COVERED
    tp["action"] = torch.zeros(1, 1)
    plain.step(tp)
    assert int(plain._state["sweep_wp"][0]) in (start, (start + 1) % k)  # without the key coverage is not read


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"sweep_cue": True, "sweep_from_step": 500}, r"^env.sweep_from_step=500: must lie in \[0, max_steps = 500\)"),
        ({"sweep_cue": True, "sweep_from_step": -1}, r"^env.sweep_from_step=-1: must lie in"),
        ({"sweep_from_step": 100}, r"^env.sweep_from_step=100: needs env.sweep_cue=true"),
        ({"sweep_cue": True, "sweep_skip_covered": 1.5}, r"^env.sweep_skip_covered=1.5: must lie in \[0, 1\]"),
        ({"sweep_skip_covered": 0.5}, r"^env.sweep_skip_covered=0.5: needs env.sweep_cue=true"),
    ],
)
def test_late_sweep_keys_are_validated(kw, message):
    assert EnvConfig().sweep_from_step == 0 and EnvConfig().sweep_skip_covered == 0.0
    with pytest.raises(ValueError, match=message):
        EnvConfig(**kw).validate()
