"""The sweep cue (``env.sweep_cue``, beyond the paper): phi_s = the bearing to the coverage planner's
current waypoint, so the prior ``phi_g - 10*phi_o + 2*phi_s`` searches as the planner does."""

from __future__ import annotations

import dataclasses
import math

import pytest
import torch
from conftest import empty_env, flag_inputs

from uav_torchrl.baselines import CoveragePathPlanner, coverage_waypoints
from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv
from uav_torchrl.policies import make_policy
from uav_torchrl.transforms import PolicyObservation, make_state_transforms


def planner_goal(planner: CoveragePathPlanner, td) -> torch.Tensor:
    """The bearing the planner steers to after acting on ``td`` (its cursor, not its action)."""
    return planner.sweep.bearing(planner._wp, td["uav_position"], td["uav_heading"][:, 0])


def test_sweep_cue_is_the_bearing_of_the_planners_waypoint_while_the_planner_flies():
    env = UAVSearchTrackEnv(num_envs=6, seed=3, sweep_cue=True)
    planner = CoveragePathPlanner(env.config)
    td = env.reset()
    # the first waypoint is the nearest one (a straightforward loop over the list)
    wps = coverage_waypoints(env.config.size, env.config.fov_radius).tolist()
    for w in range(6):
        x, y = td["uav_position"][w].tolist()
        nearest = min(range(len(wps)), key=lambda k: math.hypot(wps[k][0] - x, wps[k][1] - y))
        assert int(env._state["sweep_wp"][w]) in (nearest, (nearest + 1) % len(wps))  # + 1 if reached at once
    seen = set()
    for t in range(300):
        cue = td["search_obs"][:, 0].clone()
        td = planner(td)
        torch.testing.assert_close(cue, planner_goal(planner, td), msg=f"step {t}")
        seen |= set(planner._wp.tolist())
        td = env.step(td)["next"]
        if td["done"].any():
            break
    assert t > 100 and len(seen) > 12  # the cursor went round many waypoints


def sweep_prior(state_of, td):
    """(clip(phi_g - 10 phi_o + 2 phi_s), target_visible) on ``td``'s policy state, its columns read by name."""
    state = state_of(td.clone())["policy_observation"]
    col = dict(zip(state_of[-1].feature_names, state.unbind(-1), strict=True))
    return (col["phi_g"] - 10 * col["phi_o"] + 2 * col["phi_s"]).clamp(-1, 1), col["target_visible"]


def test_prior_with_the_sweep_cue_steers_as_the_planner_while_no_target_is_seen():
    env = UAVSearchTrackEnv(num_envs=8, seed=5, sweep_cue=True, sigma_g=0.0, sigma_o=0.0)
    state_of = make_state_transforms(env.config, {"normalise": False})
    planner = CoveragePathPlanner(env.config)
    td = env.reset()
    compared = 0
    for _ in range(200):
        prior, tv = sweep_prior(state_of, td)
        td = planner(td)
        free = tv == 0
        torch.testing.assert_close(prior[free], td["action"][free, 0])
        compared += int(free.sum())
        td = env.step(td)["next"]
        if td["done"].any():
            break
    assert compared > 500


def test_the_sweep_cue_is_zeroed_only_while_the_target_is_known():
    td = flag_inputs(s=torch.full((3, 1), 0.7))  # free flight, obstacle in view, target in view
    keys = ("h", "o", "g", "ov", "tv", "s")
    sweep = PolicyObservation(1, in_keys=keys)(td.clone())["policy_observation"][:, -1]
    assert sweep.tolist() == pytest.approx([0.7, 0.7, 0.0])


def test_sweep_cue_is_off_by_default_and_validated():
    assert "search_obs" not in empty_env().reset().keys()
    assert "search_obs" in empty_env(sweep_cue=True).reset().keys()
    with pytest.raises(ValueError, match=r"^env.sweep_cue='yes'"):
        EnvConfig(sweep_cue="yes").validate()


def test_sweep_restarts_with_each_world_after_a_partial_reset():
    env = UAVSearchTrackEnv(num_envs=2, seed=1, sweep_cue=True, max_steps=30)
    td = env.reset()
    for _ in range(29):
        td["action"] = torch.full((2, 1), 0.2)
        td = env.step(td)["next"]
    before = env._state["sweep_wp"].clone()
    reset = env.reset(td.empty().set("_reset", torch.tensor([[True], [False]])))
    start_wp, _ = env._sweep.start(reset["uav_position"][:1])
    assert int(env._state["sweep_wp"][1]) == int(before[1])  # world 1 keeps its cursor
    assert int(env._state["sweep_wp"][0]) in (int(start_wp[0]), (int(start_wp[0]) + 1) % len(env._sweep.waypoints))


def test_policy_shift_is_measured_from_the_actors_own_start_with_a_cue_prior():
    import copy

    from test_train import ALGO as TRAIN_ALGO

    from uav_torchrl.algos import TrainedAgent, make_actor, make_critic, make_env
    from uav_torchrl.algos.diagnostics import held_out_diagnostics

    cfg = EnvConfig(max_steps=60, sweep_cue=True)
    algo = {**TRAIN_ALGO, "critic_cells": [32, 32], "prior": "phi_g - 10*phi_o + 2*phi_s"}
    env = make_env(cfg, None, num_envs=1, seed=0)
    actor, critic = make_actor(algo, env), make_critic(algo, env)
    agent = TrainedAgent(actor, None)
    own = held_out_diagnostics(actor, critic, agent, cfg, episodes=3, seed=5, start=copy.deepcopy(actor))
    paper = held_out_diagnostics(actor, critic, agent, cfg, episodes=3, seed=5)
    assert own["policy_shift"] == pytest.approx(0.0, abs=1e-6)  # the untrained actor is its start exactly
    assert paper["policy_shift_free"] > 0.1  # against phi_g - 10 phi_o the sweep term itself would count
    # that free-flight correction is clip(2 phi_s): it follows the cue; the actor's own start has none to read
    assert paper["correction_cue_r"] > 0.8 and math.isnan(own["correction_cue_r"])
    # saturation read off the start's own output: where the clamp blocks the untrained actor, exactly
    assert own["prior_saturated_share"] == pytest.approx(own["bound_blocked_share"])
    assert own["prior_saturated_share"] > paper["prior_saturated_share"]  # the sweep term saturates at lane ends


def test_with_sensing_noise_the_sweep_prior_and_the_planner_differ_only_at_the_range_boundary():
    # with the default noise on (rho_o, phi_o) the obstacle flag (true distance <= R) can come with a
    # reading rho_o >= R; the prior avoids whenever the flag is up, the planner only for rho_o < avoid_range = R.
    # Those steps are the only ones where the two searches differ; with avoid_range above every reading, none.
    env = UAVSearchTrackEnv(num_envs=24, seed=7, sweep_cue=True)
    state_of = make_state_transforms(env.config, {"normalise": False})
    planner = CoveragePathPlanner(env.config)
    wide = CoveragePathPlanner(env.config, avoid_range=env.config.fov_radius + 1.0)  # same flight, same cursor
    td = env.reset()
    boundary = free = 0
    for _ in range(300):
        prior, tv = sweep_prior(state_of, td)
        wide_action = wide(td.clone())["action"][:, 0]
        td = planner(td)
        searching = tv == 0
        edge = td["obstacle_visible"][:, 0] & (td["obstacle_obs"][:, 0] >= env.config.fov_radius) & searching
        same = searching & ~edge
        torch.testing.assert_close(prior[same], td["action"][same, 0])
        torch.testing.assert_close(prior[searching], wide_action[searching])
        boundary += int((edge & ((prior - td["action"][:, 0]).abs() > 1e-6)).sum())
        free += int(same.sum())
        td = env.step(td)["next"]
        if td["done"].any():
            break
    assert free > 3000 and boundary >= 5, (free, boundary)  # the boundary steps happen and are where the two differ


def test_sweep_regions_sets_the_waypoints_of_the_cue_and_of_the_planner():
    env = UAVSearchTrackEnv(num_envs=6, seed=3, sweep_cue=True, sweep_regions=1)
    one = coverage_waypoints(env.config.size, env.config.fov_radius, regions_per_side=1)
    assert len(one) == 12 and len(coverage_waypoints(env.config.size, env.config.fov_radius)) == 24  # 6 lanes, 4 x 3
    assert torch.equal(env._sweep.waypoints, one)
    planner = make_policy("cpp", env.config)
    assert torch.equal(planner.waypoints, one)
    td = env.reset()
    for t in range(200):
        cue = td["search_obs"][:, 0].clone()
        td = planner(td)
        torch.testing.assert_close(cue, planner_goal(planner, td), msg=f"step {t}")
        td = env.step(td)["next"]
    with pytest.raises(ValueError, match=r"^env.sweep_regions=0: must be at least 1"):
        EnvConfig(sweep_regions=0).validate()


def test_planner_regions_sets_the_planners_waypoints_and_leaves_the_cues():
    # the default's cue sweeps one region while the paper's planner keeps its 2 x 2 sub-regions
    env = UAVSearchTrackEnv(num_envs=2, seed=3, sweep_cue=True, sweep_regions=1, planner_regions=2)
    size, r = env.config.size, env.config.fov_radius
    assert torch.equal(env._sweep.waypoints, coverage_waypoints(size, r, regions_per_side=1))
    assert torch.equal(make_policy("cpp", env.config).waypoints, coverage_waypoints(size, r, regions_per_side=2))
    follow = EnvConfig(sweep_regions=1, planner_regions=0)  # 0: the planner follows sweep_regions (as before)
    assert torch.equal(make_policy("cpp", follow).waypoints, coverage_waypoints(size, r, regions_per_side=1))
    with pytest.raises(ValueError, match=r"^env.planner_regions=-1: must be at least 0"):
        EnvConfig(planner_regions=-1).validate()


def test_every_sweep_key_is_evaluated_as_trained():
    from uav_torchrl.algos.checkpoint import OBSERVED_ENV_KEYS

    sweep_keys = {f.name for f in dataclasses.fields(EnvConfig) if f.name.startswith("sweep_")}
    assert {"sweep_cue", "sweep_regions"} <= sweep_keys <= set(OBSERVED_ENV_KEYS)


def test_the_planner_without_its_avoidance_searches_as_the_sweep_prior_without_an_obstacle_term():
    # policy=cpp planner_k_p=0 (the safety filter alone avoids) and the prior phi_g + 2 phi_s fly the same
    # heading rate whenever no target is known, beside obstacles too (the cue speaks there, the prior has no phi_o)
    env = UAVSearchTrackEnv(num_envs=24, seed=7, sweep_cue=True, sweep_regions=1, shield_horizon=3)
    state_of = make_state_transforms(env.config, {"normalise": False})
    planner = make_policy("cpp", env.config, planner_k_p=0.0)
    td = env.reset()
    near = compared = 0
    for _ in range(300):
        state = state_of(td.clone())["policy_observation"]
        col = dict(zip(state_of[-1].feature_names, state.unbind(-1), strict=True))
        prior = (col["phi_g"] + 2 * col["phi_s"]).clamp(-1, 1)
        td = planner(td)
        searching = col["target_visible"] == 0
        torch.testing.assert_close(prior[searching], td["action"][searching, 0])
        near += int((searching & td["obstacle_visible"][:, 0]).sum())
        compared += int(searching.sum())
        td = env.step(td)["next"]
        if td["done"].any():
            break
    assert near > 100 and compared > 3000, (near, compared)
    avoiding = make_policy("cpp", env.config)  # k_p = 10, the paper's planner: it turns away beside an obstacle
    assert avoiding.k_p == 10.0 and planner.k_p == 0.0
