"""Gymnasium registration: gymnasium.make, the env checker, and TorchRL's GymEnv."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import uav_torchrl  # noqa: F401  (registers UAVSearchTrack-v0)


def test_make_and_check_env():
    env = gym.make("UAVSearchTrack-v0", render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the checker reports problems as warnings: make them fail
        check_env(env.unwrapped, skip_render_check=False)
    obs, info = env.reset(seed=3)
    assert obs["observation"].shape == (6,) and obs["uav_history"].shape == (100, 2)
    assert env.observation_space.contains(obs)
    obs, r, term, trunc, info = env.step(np.array([0.2], np.float32))
    assert isinstance(r, float) and set(info["reward_terms"]) == {
        "search",
        "tracking",
        "loss",
        "collision",
        "coverage",
    }
    assert env.render().shape == (500, 500, 3)


def test_actor_inputs_beyond_the_paper_are_observed():
    """The default training env's density patch (and a search cue) reach a Gymnasium agent too."""
    env = gym.make("UAVSearchTrack-v0", density_patch=5, obstacle_bearing_power=2.0, sweep_cue=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    obs, _ = env.reset(seed=1)
    assert set(obs) == {"observation", "uav_history", "search_obs", "density_obs"}
    assert obs["density_obs"].shape == (25,) and env.observation_space.contains(obs)
    td = env.unwrapped._td
    assert np.array_equal(obs["density_obs"], td["density_obs"][0].numpy())
    assert set(gym.make("UAVSearchTrack-v0").reset(seed=1)[0]) == {"observation", "uav_history"}


def test_config_keys_pass_through_and_are_validated():
    env = gym.make("UAVSearchTrack-v0", size=60, num_obstacles=1, max_steps=5)
    env.reset(seed=0)
    steps = 0
    while True:
        steps += 1
        *_, term, trunc, _ = env.step(np.zeros(1, np.float32))
        if term or trunc:
            break
    assert steps <= 5
    with pytest.raises(ValueError, match="env.alpha=2"):
        gym.make("UAVSearchTrack-v0", alpha=2)


def test_same_seed_same_episode():
    def run(seed):
        env = gym.make("UAVSearchTrack-v0")
        obs, _ = env.reset(seed=seed)
        out = [obs["observation"]]
        for _ in range(20):
            obs, *_ = env.step(np.array([0.3], np.float32))
            out.append(obs["observation"])
        return np.stack(out)

    assert np.array_equal(run(5), run(5))
    assert not np.array_equal(run(5), run(6))


def test_torchrl_gymenv_wraps_it():
    from torchrl.envs import GymEnv
    from torchrl.envs.utils import check_env_specs

    env = GymEnv("UAVSearchTrack-v0")
    check_env_specs(env)
    td = env.rollout(40, break_when_any_done=False)  # random actions: collisions auto-reset
    assert td["next", "observation"].shape == (40, 6)
    assert td["next", "uav_history"].shape == (40, 100, 2)


def test_unseeded_copies_fly_different_worlds_and_seeded_resets_repeat():
    """Gymnasium's seeding: a fresh env reset without a seed draws its worlds from OS entropy (np_random), so
    unseeded copies differ; reset(seed=s) gives the same world every time."""
    vec = gym.vector.SyncVectorEnv([lambda: gym.make("UAVSearchTrack-v0") for _ in range(3)])
    _, info = vec.reset()
    targets = {tuple(t) for t in np.asarray(info["target_position"]).reshape(3, 2).round(4).tolist()}
    assert len(targets) == 3
    assert all(e.unwrapped.np_random is not None for e in vec.envs)
    env = gym.make("UAVSearchTrack-v0")
    first = env.reset(seed=11)[1]["target_position"]
    env.reset()
    again = env.reset(seed=11)[1]["target_position"]
    np.testing.assert_array_equal(first, again)
    other = gym.make("UAVSearchTrack-v0").reset(seed=11)[1]["target_position"]
    np.testing.assert_array_equal(first, other)


def test_step_after_the_episode_ended_needs_a_reset():
    env = gym.make("UAVSearchTrack-v0", max_steps=3)
    with pytest.raises(gym.error.ResetNeeded):
        env.unwrapped.step(np.zeros(1, np.float32))
    env.reset(seed=0)
    truncated = False
    for _ in range(3):
        *_, terminated, truncated, _ = env.step(np.zeros(1, np.float32))
        if terminated:
            break
    assert terminated or truncated
    with pytest.raises(gym.error.ResetNeeded, match="call reset"):
        env.unwrapped.step(np.zeros(1, np.float32))
    env.reset()
    env.step(np.zeros(1, np.float32))  # a reset clears it
