"""env.privileged_blocks / algo.critic_privileged (beyond the paper): the asymmetric critic's input."""

from __future__ import annotations

import math

import pytest
import torch
from test_learning_keys import ALGO

from uav_torchrl.algos import make_actor, make_critic, make_env
from uav_torchrl.algos.factory import OBS, PRIVILEGED
from uav_torchrl.baselines import PriorPolicy
from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv


def test_privileged_obs_by_hand():
    env = UAVSearchTrackEnv(num_envs=2, seed=3, privileged_blocks=4, max_steps=50)
    data = env.rollout(30, PriorPolicy(), break_when_any_done=False)
    nxt = data["next"][:, -1]
    world = 1
    got = nxt[PRIVILEGED][world]
    m = env.config.size
    p, g, th = nxt["uav_position"][world], nxt["target_position"][world], float(nxt["uav_heading"][world, 0])
    dx, dy = float(g[0] - p[0]), float(g[1] - p[1])
    body = [math.cos(th) * dx + math.sin(th) * dy, -math.sin(th) * dx + math.cos(th) * dy]
    assert got[:2].tolist() == pytest.approx([b / (m / 4) for b in body], abs=1e-5)
    assert got[2:6].tolist() == pytest.approx([float(p[0]) / m, float(p[1]) / m, math.cos(th), math.sin(th)], abs=1e-5)
    assert float(got[6]) == pytest.approx(float(nxt["step_count"][world, 0]) / 50)
    phi = env.world_maps(world)["density"]  # [M, M], indexed [x, y]
    side = math.ceil(m / 4)  # blocks of 32 cells, the last 29
    for bx in range(4):
        for by in range(4):
            block = phi[bx * side : (bx + 1) * side, by * side : (by + 1) * side]
            assert float(got[7 + 4 * bx + by]) == pytest.approx(float(block.mean()) * m * m, rel=1e-4)


def test_privileged_coverage_blocks_by_hand():
    """env.privileged_coverage: after the Phi blocks, each block's share of never-seen cells."""
    env = UAVSearchTrackEnv(num_envs=2, seed=5, privileged_blocks=3, privileged_coverage=True, max_steps=60)
    plain = UAVSearchTrackEnv(num_envs=2, seed=5, privileged_blocks=3, max_steps=60)
    assert env.observation_spec[PRIVILEGED].shape[-1] == 7 + 2 * 9
    data = env.rollout(40, PriorPolicy(), break_when_any_done=False)
    same = plain.rollout(40, PriorPolicy(), break_when_any_done=False)
    got = data["next"][PRIVILEGED][:, -1]
    assert torch.equal(got[:, : 7 + 9], same["next"][PRIVILEGED][:, -1])  # the Phi blocks are unchanged
    m = env.config.size
    side = math.ceil(m / 3)
    for world in range(2):
        maps = env.world_maps(world)
        unseen = ~maps["covered"] & ~maps["obstacle"]
        shares = [
            float(unseen[bx * side : (bx + 1) * side, by * side : (by + 1) * side].mean())
            for bx in range(3)
            for by in range(3)
        ]
        assert got[world, 16:].tolist() == pytest.approx(shares, abs=1e-6)
        assert 0.0 < min(shares) and max(shares) <= 1.0  # 40 steps leave unseen ground in every block
    first = data["next"][PRIVILEGED][:, 0, 16:].sum(dim=1)
    assert bool((got[:, 16:].sum(dim=1) < first).all())  # flying sees new ground: the never-seen shares fall
    with pytest.raises(ValueError, match=r"^env.privileged_coverage=True: needs env.privileged_blocks"):
        UAVSearchTrackEnv(num_envs=1, privileged_coverage=True)


def test_privileged_obs_is_absent_by_default_and_bad_sizes_are_named():
    assert PRIVILEGED not in UAVSearchTrackEnv(num_envs=1, seed=0).reset().keys()
    with pytest.raises(ValueError, match=r"^env.privileged_blocks=17"):
        UAVSearchTrackEnv(num_envs=1, privileged_blocks=17)


def test_privileged_critic_reads_it_and_the_actor_does_not():
    env = make_env(EnvConfig(privileged_blocks=4, max_steps=20), None, num_envs=3, seed=0)
    td = env.rollout(5, PriorPolicy(), break_when_any_done=False)[:, -1]
    algo = {**ALGO, "critic_privileged": True}
    critic, actor = make_critic(algo, env), make_actor(algo, env)
    assert PRIVILEGED in critic.in_keys and PRIVILEGED not in actor.in_keys
    q1 = critic(td.clone())["state_action_value"]
    other = td.clone()
    other[PRIVILEGED] = other[PRIVILEGED] + 1.0
    assert not torch.allclose(critic(other)["state_action_value"], q1)
    assert torch.equal(actor(other.clone())["action"], actor(td.clone())["action"])
    plain = make_critic(ALGO, env)
    assert plain.in_keys == [OBS, "action"]
    with pytest.raises(ValueError, match=r"^algo.critic_privileged=True"):
        make_critic(algo, make_env(EnvConfig(max_steps=20), None, num_envs=1, seed=0))


@pytest.mark.parametrize(
    "over,msg",
    [
        ({"algo.critic_privileged": True}, "needs env.privileged_blocks"),
        ({"algo.critic_privileged": True, "env.privileged_blocks": 2, "algo.loss": "td3"}, "not with algo.loss=td3"),
    ],
)
def test_privileged_critic_cross_checks_are_named(over, msg):
    from test_train import cfg_for

    from uav_torchrl.train import validate

    with pytest.raises(ValueError, match=rf"^algo.critic_privileged=True: .*{msg}"):
        validate(cfg_for(**over))
