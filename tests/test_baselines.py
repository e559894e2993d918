"""Search baselines (Sec 4.3): coverage planner and random walk."""

from __future__ import annotations

import math

import torch
from conftest import empty_env

from uav_torchrl.baselines import CoveragePathPlanner, RandomWalk, coverage_waypoints
from uav_torchrl.envs import UAVSearchTrackEnv
from uav_torchrl.episodes import run_batch


def test_waypoints_sweep_every_sub_region_inside_the_map():
    wp = coverage_waypoints(125, 12.0, regions_per_side=2)
    assert bool(((wp >= 0) & (wp <= 124)).all())
    # lanes of each region are at most 2 R (1 - overlap) apart and reach within R of every border
    xs = sorted(set(round(x, 3) for x in wp[:, 0].tolist()))
    assert xs[0] <= 12 and xs[-1] >= 124 - 12
    assert max(b - a for a, b in zip(xs[:-1], xs[1:], strict=True)) <= 2 * 12


def test_coverage_planner_covers_an_empty_map():
    env = UAVSearchTrackEnv(num_envs=16, seed=0, num_obstacles=0, num_occlusions=0)
    m = run_batch(env, CoveragePathPlanner(env.config, track_target=False))
    assert float(m["coverage"].min()) >= 0.95  # within T = 500 steps, every world
    assert float(m["collision"].sum()) == 0


def test_coverage_planner_follows_a_visible_target():
    env = empty_env(target_speed=0.0, target_controls=[[0.0, 0.0]])
    env.reset()
    td = env.place(
        uav_position=torch.tensor([[60.0, 60.0]]),
        uav_heading=torch.tensor([0.0]),
        target_position=torch.tensor([[60.0, 68.0]]),
    )
    pol = CoveragePathPlanner(env.config)
    td = pol(td)
    assert float(td["action"]) > 0.9  # target at +90 deg: full left turn
    tracked = 0
    for _ in range(60):
        td = env.step(pol(td))["next"]
        tracked += int(td["target_visible"])
    assert tracked >= 55


def test_random_walk_flies_straight_and_turns_at_obstacles():
    env = empty_env()
    env.reset()
    td = env.place(uav_position=torch.tensor([[60.0, 60.0]]), uav_heading=torch.tensor([0.0]))
    pol = RandomWalk(env.config, seed=0)
    for _ in range(10):  # 30 cells of straight flight east, no obstacle within 7.5 cells
        td = pol(td)
        assert float(td["action"]) == 0.0
        td = env.step(td)["next"]
    heading_before = float(td["uav_heading"])
    for _ in range(15):  # the east border comes into range: it turns away and survives
        td = env.step(pol(td))["next"]
        assert not bool(td["terminated"])
    assert abs(math.remainder(float(td["uav_heading"]) - heading_before, 2 * math.pi)) > math.pi / 2 - 1e-3


def test_random_walk_is_seeded():
    def run(seed):
        env = UAVSearchTrackEnv(num_envs=8, seed=1, max_steps=120)
        return run_batch(env, RandomWalk(env.config, seed=seed))["coverage"]

    assert torch.equal(run(3), run(3))
    assert not torch.equal(run(3), run(4))


def test_oracle_prior_steers_by_the_true_target_bearing():
    """policy=oracle: omega = clip(wrap(atan2(target - uav) - heading) - k_p phi_o), by hand."""
    from tensordict import TensorDict

    from uav_torchrl.baselines import OraclePrior

    td = TensorDict(
        {
            "uav_position": torch.tensor([[10.0, 10.0], [10.0, 10.0], [10.0, 10.0], [0.0, 0.0]]),
            "uav_heading": torch.tensor([[0.0], [0.0], [0.0], [3.0]]),
            "target_position": torch.tensor([[20.0, 10.5], [20.0, 10.5], [10.0, 20.0], [-1.0, -0.1425465]]),
            "obstacle_obs": torch.tensor([[12.0, 0.0], [5.0, 0.01], [12.0, 0.0], [12.0, 0.0]]),
        },
        batch_size=[4],
    )
    omega = OraclePrior()(td)["action"][:, 0]
    b = math.atan2(0.5, 10.0)
    wrapped = math.atan2(-0.1425465, -1.0) - 3.0 + 2 * math.pi  # the true bearing across the -pi/pi seam
    expected = torch.tensor([b, b - 0.1, 1.0, wrapped])  # the third: pi/2, clipped to omega_max
    assert torch.allclose(omega, expected, atol=1e-6)


def test_oracle_finds_every_target_quickly_without_occlusions():
    """The oracle flies at the target from step 0: with no occlusions (and no obstacles) every target is in view
    within the time to cross the map, far sooner than any search (a sign error would fly it away)."""
    from uav_torchrl.policies import make_policy

    env = empty_env(num_envs=8, seed=5, num_occlusions=0)
    m = run_batch(env, make_policy("oracle", env.config), 20)
    crossing = math.hypot(env.config.size, env.config.size) / env.config.uav_speed
    assert bool(m["search_success"].all())
    assert float(m["first_detection"].max()) < crossing


def test_oracle_after_sighting_flies_the_policy_then_the_oracle_and_starts_over_each_episode():
    """Step by step against a second planner and oracle fed the same states and a plain loop over sightings:
    the planner's action until the target is first in view, the oracle's from then on, until a reset."""
    from uav_torchrl.baselines import OracleAfterSighting, OraclePrior

    env = UAVSearchTrackEnv(num_envs=6, seed=11, max_steps=400)
    wrapped = OracleAfterSighting(CoveragePathPlanner(env.config), OraclePrior(k_p=0.0))
    ref_planner, ref_oracle = CoveragePathPlanner(env.config), OraclePrior(k_p=0.0)
    td = env.reset()
    seen = [False] * 6
    switched = searched = 0
    for _ in range(400):
        a_planner = ref_planner(td.clone())["action"]
        a_oracle = ref_oracle(td.clone())["action"]
        seen = [s or bool(v) for s, v in zip(seen, td["target_visible"][:, 0].tolist(), strict=True)]
        expected = torch.stack([a_oracle[i] if seen[i] else a_planner[i] for i in range(6)])
        td = wrapped(td)
        assert torch.equal(td["action"], expected)
        switched += sum(seen)
        searched += 6 - sum(seen)
        td = env.step(td)["next"]
    assert switched > 0 and searched > 0
    td = env.reset()  # a new episode: the flag starts over
    fresh = CoveragePathPlanner(env.config)
    unseen = ~td["target_visible"][:, 0] & torch.tensor(seen)  # seen last episode, not in view now
    assert bool(unseen.any())
    wrapped.policy = CoveragePathPlanner(env.config)
    assert torch.equal(wrapped(td.clone())["action"][unseen], fresh(td.clone())["action"][unseen])


def test_evaluate_after_sighting_keeps_the_search_and_holds_like_the_oracle():
    """``after_sighting=oracle``: the planner's first detections, world by world, with the oracle's hold after."""
    from uav_torchrl.envs import EnvConfig
    from uav_torchrl.evaluate import evaluate_policy

    cfg = EnvConfig(max_steps=250, shield_horizon=3)
    _, plain = evaluate_policy("cpp", cfg, episodes=12, suite_seed=7)
    _, ceiling = evaluate_policy("cpp", cfg, episodes=12, suite_seed=7, k_p=0.0, after_sighting="oracle")
    assert torch.equal(plain["first_detection"].nan_to_num(-1), ceiling["first_detection"].nan_to_num(-1))
    found = ~plain["first_detection"].isnan()
    assert int(found.sum()) >= 4
    assert float(ceiling["hold_rate"][found].mean()) > float(plain["hold_rate"][found].mean()) + 0.1
