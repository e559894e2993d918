"""The sweep reward (``env.k6``, beyond the paper): r6 = k6 per step of full-speed approach to the
waypoint the sweep cue pointed at, paid where the target is out of view."""

from __future__ import annotations

import math

import pytest
import torch
from conftest import empty_env

from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv

FAR = torch.tensor([[120.0, 2.0]])  # a target corner far outside the FOV of a UAV at (60, 60)


def _placed(k6: float = 2.0, heading: float | None = None, target=FAR, **kw):
    env = empty_env(1, seed=1, sweep_cue=True, k6=k6, **kw)
    env.reset()
    uav = torch.tensor([[60.0, 60.0]])
    env.place(uav_position=uav, uav_heading=torch.tensor([0.0]), target_position=target)
    wp = env._sweep.waypoints[env._state["sweep_wp"]]
    if heading is None:  # straight at the waypoint
        heading = math.atan2(float(wp[0, 1] - uav[0, 1]), float(wp[0, 0] - uav[0, 0]))
    td = env.place(uav_position=uav, uav_heading=torch.tensor([heading]), target_position=target)
    return env, td, wp


def test_flying_straight_at_the_waypoint_earns_k6_and_away_minus_k6():
    env, td, wp = _placed()
    assert float((td["uav_position"] - wp).norm()) > 2 * env.config.uav_speed  # the waypoint is not reached
    nxt = env.step(td.set("action", torch.zeros(1, 1)))["next"]
    assert float(nxt["reward_terms", "sweep"]) == pytest.approx(2.0, abs=1e-4)
    theta = float(td["uav_heading"]) + math.pi  # the opposite heading: one full step away
    env, td, wp = _placed(heading=theta)
    nxt = env.step(td.set("action", torch.zeros(1, 1)))["next"]
    assert float(nxt["reward_terms", "sweep"]) == pytest.approx(-2.0, abs=1e-4)


def test_the_term_is_the_approach_to_the_cue_waypoint_on_a_random_flight_and_only_it():
    kw = {"num_envs": 6, "seed": 2, "sweep_cue": True, "max_steps": 80, "sigma_g": 0.0}
    env, plain = UAVSearchTrackEnv(k6=1.5, **kw), UAVSearchTrackEnv(**kw)
    td, tp = env.reset(), plain.reset()
    gen = torch.Generator().manual_seed(0)
    for _ in range(60):
        a = (torch.rand(6, 1, generator=gen) * 2 - 1) * env.config.omega_max
        wp = env._sweep.waypoints[env._state["sweep_wp"]].clone()
        pos, seen = td["uav_position"].clone(), td["target_visible"][:, 0].clone()
        td, tp = env.step(td.set("action", a))["next"], plain.step(tp.set("action", a.clone()))["next"]
        # an independent computation from the emitted positions: distance before minus after, over v dt
        want = ((pos - wp).norm(dim=1) - (td["uav_position"] - wp).norm(dim=1)) / (env.config.uav_speed * env.config.dt)
        want = torch.where(seen, 0.0, 1.5 * want)
        live = ~td["done"][:, 0]
        torch.testing.assert_close(td["reward_terms", "sweep"][live, 0], want[live], rtol=1e-4, atol=1e-4)
        torch.testing.assert_close(td["reward"] - td["reward_terms", "sweep"], tp["reward"])  # nothing else moved
        assert (tp["reward_terms", "sweep"] == 0).all()
        if td["done"].any():
            break


def test_no_pay_while_the_target_is_in_view_or_the_cue_is_silent():
    env, td, _ = _placed(target=torch.tensor([[66.0, 60.0]]))  # 6 cells ahead of the UAV, inside the FOV
    assert bool(td["target_visible"])
    nxt = env.step(td.set("action", torch.zeros(1, 1)))["next"]
    assert float(nxt["reward_terms", "sweep"]) == 0.0
    env, td, _ = _placed(sweep_from_step=5)  # the cue is silent before step 5
    nxt = env.step(td.set("action", torch.zeros(1, 1)))["next"]
    assert float(nxt["reward_terms", "sweep"]) == 0.0 and float(td["search_obs"]) == 0.0


def test_k6_is_checked():
    with pytest.raises(ValueError, match=r"^env.k6=1.0: needs env.sweep_cue=true"):
        EnvConfig(k6=1.0).validate()
    with pytest.raises(ValueError, match=r"^env.k6=-1.0: must be non-negative"):
        EnvConfig(k6=-1.0, sweep_cue=True).validate()
    assert EnvConfig().k6 == 0.0
