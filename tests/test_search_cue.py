"""The search cue phi_s (``env.search_block``, beyond the paper; a negative result, docs/study.md)."""

from __future__ import annotations

import math

import pytest
import torch
from conftest import empty_env, flag_inputs

from uav_torchrl.algos.checkpoint import TrainedAgent
from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv
from uav_torchrl.envs.fov import COVERED
from uav_torchrl.transforms import PolicyObservation, feature_names_for, state_feature_names


def brute_force_bearing(env: UAVSearchTrackEnv, world: int, pos, theta: float) -> float:
    """Loop over blocks: mean density on obstacle-free cells * A (``search_score=unseen``: the share of them ever
    seen) + w * distance / M, argmin, clamped centre."""
    cfg, maps = env.config, env.world_maps(world)
    dens, free = maps["density"], ~maps["obstacle"]
    if cfg.search_score == "unseen":  # divided by A below: the score is the plain seen share
        dens = maps["covered"].astype(float) / (cfg.size * cfg.size)
    m, b = cfg.size, cfg.search_block
    best, goal = math.inf, None
    for i0 in range(0, m, b):
        for j0 in range(0, m, b):
            xs, ys = range(i0, min(i0 + b, m)), range(j0, min(j0 + b, m))
            cells = [(x, y) for x in xs for y in ys if free[x, y]]
            if not cells:
                continue
            mean = sum(dens[x, y] for x, y in cells) / len(cells) * m * m
            cx, cy = (xs[0] + xs[-1]) / 2, (ys[0] + ys[-1]) / 2
            score = mean + cfg.search_distance_weight * math.hypot(cx - pos[0], cy - pos[1]) / m
            if score < best - 1e-9:
                best, goal = score, (cx, cy)
    r = cfg.fov_radius
    gx, gy = (min(max(g, r), m - 1 - r) for g in goal)
    a = math.atan2(gy - pos[1], gx - pos[0]) - theta
    return math.atan2(math.sin(a), math.cos(a))


@pytest.mark.parametrize(
    "kw",
    [
        dict(),
        dict(num_obstacles=3, search_block=13, size=90),
        dict(search_score="unseen"),
        dict(num_obstacles=3, search_block=13, size=90, search_score="unseen"),
    ],
)
def test_search_bearing_matches_a_brute_force_block_search(kw):
    env = UAVSearchTrackEnv(num_envs=3, seed=4, **{"search_block": 20, "size": 100, **kw})
    td = env.reset()
    for t in range(30):
        for w in range(3):
            pos = td["uav_position"][w].tolist()
            expected = brute_force_bearing(env, w, pos, float(td["uav_heading"][w, 0]))
            assert float(td["search_obs"][w, 0]) == pytest.approx(expected, abs=1e-4), (t, w)
        td["action"] = torch.full((3, 1), 0.3)
        td = env.step(td)["next"]
        if td["done"].any():
            break


def test_search_cue_is_off_by_default_and_validated():
    assert "search_obs" not in empty_env().reset().keys()
    for bad in (-1, 1000, 2.5):
        with pytest.raises(ValueError, match="env.search_block"):
            EnvConfig(search_block=bad, size=125).validate()
    with pytest.raises(ValueError, match="env.search_distance_weight"):
        EnvConfig(search_distance_weight=-1.0).validate()
    with pytest.raises(ValueError, match="env.search_score"):
        EnvConfig(search_block=20, search_score="recent").validate()
    with pytest.raises(ValueError, match="env.search_score.*search_block"):
        EnvConfig(search_score="unseen").validate()


def test_unseen_score_aims_at_never_seen_ground():
    """With every block but one seen, the unseen score points at that block wherever the density says."""
    env = UAVSearchTrackEnv(num_envs=1, seed=1, size=100, num_obstacles=0, search_block=50, search_score="unseen")
    td = env.reset()
    p = env._p
    env._cells[0, p : p + 100, p : p + 100] |= COVERED  # everything seen ...
    env._cells[0, p + 50 : p + 100, p + 50 : p + 100] &= ~COVERED  # ... but the block x, y >= 50
    pos = td["uav_position"][0]
    theta = float(td["uav_heading"][0, 0])
    got = float(env._search_bearing(pos[None], torch.tensor([theta]))[0, 0])
    gx = gy = 74.5  # the block's centre (inside [R, M - 1 - R], so not clamped)
    want = math.atan2(gy - float(pos[1]), gx - float(pos[0])) - theta
    assert got == pytest.approx(math.atan2(math.sin(want), math.cos(want)), abs=1e-4)


def test_policy_observation_gates_phi_s_to_free_flight():
    obs = PolicyObservation(1, in_keys=("h", "o", "g", "ov", "tv", "s"))
    assert obs.feature_names == state_feature_names(1, search=True) and obs.feature_names[-1] == "phi_s"
    assert feature_names_for(len(obs.feature_names)) == obs.feature_names
    assert feature_names_for(8) == state_feature_names(1)
    td = flag_inputs(s=torch.full((3, 1), 0.7))
    assert obs(td)["policy_observation"][:, -1].tolist() == pytest.approx([0.7, 0.0, 0.0])


def test_trained_agent_keeps_its_search_cue_keys():
    agent = TrainedAgent(actor=None, state_config=None, observed_env={"search_block": 20})
    cfg = agent.env_config(EnvConfig(target_speed=0.75))
    assert cfg.search_block == 20 and cfg.target_speed == 0.75


def test_kbddpg_prior_with_the_search_cue_compiles_exactly():
    from test_learning_keys import ALGO

    from uav_torchrl.algos import make_actor, make_env

    cfg = EnvConfig(search_block=20)
    env = make_env(cfg, None, num_envs=4, seed=1)
    actor = make_actor({**ALGO, "prior": "phi_g - 10*phi_o + phi_s"}, env)
    names = feature_names_for(env.observation_spec["policy_observation"].shape[-1])
    td = env.reset()
    for _ in range(20):
        td = actor(td)
        obs = td["policy_observation"]
        col = {n: obs[:, i] for i, n in enumerate(names)}
        expected = (col["phi_g"] - 10 * col["phi_o"] + col["phi_s"]).clamp(-1, 1)
        torch.testing.assert_close(td["action"][:, 0], expected, atol=1e-4, rtol=0)
        td = env.step(td)["next"]
    assert names[-1] == "phi_s" and (obs[:, -1] != 0).any()
