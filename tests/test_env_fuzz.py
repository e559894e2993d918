"""Property-based fuzz test of the env's invariants over random valid configs and random actions.

Each example draws a config, a seed, a batch of worlds and a stream of finite actions (out-of-range ones
included: they clip), steps through TorchRL's ``step_and_maybe_reset`` (partial resets) and checks after
every step: finite outputs, coverage in [0, 1], every live UAV inside the map, no target on an obstacle cell,
reward = the sum of its named terms, done = terminated | truncated. The examples together make >= 100,000
world-steps; the count is asserted, so a smaller run cannot pass silently.
"""

from __future__ import annotations

import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv

STEPS, EXAMPLES = 64, 125


@st.composite
def configs(draw) -> dict:
    size = draw(st.integers(40, 90))
    fov = draw(st.floats(4.0, 10.0))
    accel = draw(st.booleans())
    cue = draw(st.sampled_from(["none", "none", "block", "sweep", "sweep_first"]))  # the search cues (beyond the paper)
    return {
        "size": size,
        "fov_radius": fov,
        "uav_speed": draw(st.floats(1.0, 4.0)),
        "omega_max": draw(st.floats(0.2, 1.5)),
        "alpha": draw(st.floats(0.001, 1.0)),
        "max_steps": draw(st.integers(10, 50)),
        "num_obstacles": draw(st.integers(0, 3)),
        "num_occlusions": draw(st.integers(0, 2)),
        "obstacle_radius": [3.0, draw(st.floats(3.0, 8.0))],
        "occlusion_radius": [3.0, draw(st.floats(3.0, 8.0))],
        "target_speed": draw(st.floats(0.0, 1.5)),
        "action_accel": accel,
        "speed_range": [1.0, 5.0],
        "history_length": draw(st.integers(1, 30)),
        "sigma_g": draw(st.floats(0.0, 0.2)),
        "sigma_o": draw(st.floats(0.0, 0.2)),
        "sweep_cue": cue == "sweep",
    }


def check_invariants(env: UAVSearchTrackEnv, nxt) -> None:
    m = env.config.size
    for key in ("uav_position", "target_position", "target_obs", "obstacle_obs", "reward", "entropy", "coverage"):
        assert torch.isfinite(nxt[key]).all(), key
    cov = nxt["coverage"]
    assert ((cov >= 0) & (cov <= 1)).all()
    live = ~nxt["terminated"][:, 0]
    pos = nxt["uav_position"][live]
    assert ((pos >= -0.5) & (pos <= m - 0.5)).all(), "a live UAV left the map"
    kept = ~nxt["done"][:, 0]  # worlds that ended were reset already: their cells are a new map's
    worlds = torch.arange(env.num_envs)[kept]
    assert not env._blocked(worlds, nxt["target_position"][kept]).any(), "a target stands on an obstacle cell"
    terms = nxt["reward_terms"]
    total = terms["search"] + terms["tracking"] + terms["loss"] + terms["collision"]
    torch.testing.assert_close(nxt["reward"], total)
    assert torch.equal(nxt["done"], nxt["terminated"] | nxt["truncated"])
    if "search_obs" in nxt.keys():  # a bearing relative to the heading
        cue = nxt["search_obs"]
        assert torch.isfinite(cue).all() and ((cue >= -torch.pi) & (cue < torch.pi)).all()


def test_env_invariants_hold_under_random_configs_and_actions():
    count = {"world_steps": 0, "examples": 0, "refused": 0}

    @settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)
    @given(cfg=configs(), seed=st.integers(0, 2**31 - 1), num_envs=st.integers(8, 24), scale=st.floats(0.1, 3.0))
    def run(cfg, seed, num_envs, scale):
        try:
            env = UAVSearchTrackEnv(EnvConfig.from_any(cfg), num_envs=num_envs, seed=seed)
            gen = torch.Generator().manual_seed(seed)
            td = env.reset()
            width = 2 if cfg["action_accel"] else 1
            for _ in range(STEPS):
                td["action"] = (torch.rand((num_envs, width), generator=gen) * 2 - 1) * scale * cfg["omega_max"] * 1.5
                out, td = env.step_and_maybe_reset(td)
                check_invariants(env, out["next"])
                count["world_steps"] += num_envs
        except ValueError as err:  # a crowded map may not fit its obstacles: the promised named refusal
            assert str(err).startswith(f"env.num_obstacles={cfg['num_obstacles']}: could not place"), err
            count["refused"] += 1
            return
        count["examples"] += 1

    run()
    assert count["examples"] + count["refused"] >= EXAMPLES and count["refused"] <= EXAMPLES // 10, count
    assert count["world_steps"] >= 100_000, count
