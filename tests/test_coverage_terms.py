"""The coverage reward (``env.k5``) and the seen-ever patch (``env.coverage_patch``), beyond the paper:
a reward for never-seen ground and the state entries that let the actor see where it has not been."""

from __future__ import annotations

import math

import pytest
import torch

from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv
from uav_torchrl.envs.fov import COVERED
from uav_torchrl.transforms import make_state_transforms


def turns(n: int, t: int) -> torch.Tensor:
    return 0.6 * torch.sin(0.2 * t + torch.arange(n, dtype=torch.float32))[:, None]


def test_the_coverage_reward_is_k5_per_straight_flights_worth_of_new_cells():
    env = UAVSearchTrackEnv(num_envs=4, seed=3, k5=2.5, max_steps=60)
    plain = UAVSearchTrackEnv(num_envs=4, seed=3, max_steps=60)
    td, tp = env.reset(), plain.reset()
    strip = 2 * env.config.fov_radius * env.config.uav_speed * env.config.dt
    paid = 0.0
    for t in range(40):
        td["action"], tp["action"] = turns(4, t), turns(4, t)
        before = td["coverage"][:, 0] * env._explorable  # cells seen so far, from the emitted coverage share
        td, tp = env.step(td)["next"], plain.step(tp)["next"]
        fresh = td["coverage"][:, 0] * env._explorable - before
        torch.testing.assert_close(td["reward_terms", "coverage"][:, 0], 2.5 * fresh / strip, rtol=1e-4, atol=1e-4)
        # the other terms and so the world are the paper's: the reward differs by the coverage term only
        torch.testing.assert_close(td["reward"] - td["reward_terms", "coverage"], tp["reward"])
        assert (tp["reward_terms", "coverage"] == 0).all()
        paid += float(td["reward_terms", "coverage"].sum())
    assert paid > 0


def test_the_coverage_patch_reads_the_seen_ever_flags_on_the_density_patchs_grid():
    kw = {"num_envs": 3, "seed": 5, "density_patch": 3, "density_patch_span": 1.5}
    env, dens = UAVSearchTrackEnv(**kw, coverage_patch=True), UAVSearchTrackEnv(**kw)
    td, tq = env.reset(), dens.reset()
    assert td["density_obs"].shape == (3, 18) and env.config.density_cells == 18
    cfg, m, p = env.config, env._m, env._p
    reach = cfg.density_patch_span * cfg.fov_radius
    for t in range(30):
        torch.testing.assert_close(td["density_obs"][:, :9], tq["density_obs"])  # the density half is unchanged
        for w in range(3):  # a straightforward loop over the 3 x 3 grid (rows ahead -> behind, columns left -> right)
            x0, y0 = td["uav_position"][w].tolist()
            th = float(td["uav_heading"][w, 0])
            for i, ahead in enumerate((reach, 0.0, -reach)):
                for j, left in enumerate((reach, 0.0, -reach)):
                    x = x0 + ahead * math.cos(th) - left * math.sin(th)
                    y = y0 + ahead * math.sin(th) + left * math.cos(th)
                    if 0 <= x <= m - 1 and 0 <= y <= m - 1:
                        want = float(int(env._cells[w, round(x) + p, round(y) + p]) & COVERED != 0)
                    else:
                        want = 1.0
                    assert float(td["density_obs"][w, 9 + 3 * i + j]) == want, (t, w, i, j)
        td["action"], tq["action"] = turns(3, t), turns(3, t)
        td, tq = env.step(td)["next"], dens.step(tq)["next"]
    assert 0 < float(td["density_obs"][:, 9:].mean()) < 1  # both seen and unseen cells were read
    state = make_state_transforms(env.config, {})(td.clone())["policy_observation"]
    torch.testing.assert_close(state[:, -18:], td["density_obs"])  # the state ends with all 18 entries


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"k5": -1.0}, r"^env.k5=-1.0: must be non-negative"),
        ({"coverage_patch": True}, r"^env.coverage_patch=True: needs env.density_patch > 0"),
        ({"coverage_patch": 1, "density_patch": 5}, r"^env.coverage_patch=1: must be true or false"),
    ],
)
def test_coverage_keys_are_validated(kw, message):
    assert EnvConfig().k5 == 0.0 and EnvConfig().coverage_patch is False
    with pytest.raises(ValueError, match=message):
        EnvConfig(**kw).validate()
