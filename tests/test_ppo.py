"""PPO over many worlds (``algo=ppo``): the policy's two means, the staggered episode clocks, the loop's episode
accounting, its checkpoint as an agent, and its bad inputs."""

from __future__ import annotations

import csv

import pytest
import torch
from omegaconf import OmegaConf
from test_train import cfg_for
from torchrl.envs.utils import ExplorationType, set_exploration_type

from uav_torchrl.algos import agent_from_checkpoint, make_env
from uav_torchrl.algos.diagnostics import prior_action
from uav_torchrl.algos.ppo import deterministic_actor, make_ppo_policy, stochastic_actor
from uav_torchrl.baselines import PriorPolicy
from uav_torchrl.config import algo_config
from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv
from uav_torchrl.evaluate import evaluate_policy

PPO = {"name": "ppo", "seed": 0}


def _states(steps: int = 40) -> tuple[torch.Tensor, object]:
    env = make_env(EnvConfig(max_steps=steps), None, num_envs=8, seed=1)
    td = env.rollout(steps, PriorPolicy(), break_when_any_done=False)
    return td["policy_observation"].reshape(-1, td["policy_observation"].shape[-1]), env


def test_the_kan_prior_mean_starts_as_the_paper_prior_and_the_mlp_mean_near_zero():
    obs, env = _states()
    kan = make_ppo_policy(algo_config({**PPO, "actor": "kan_prior"}), env)
    with torch.no_grad():
        torch.testing.assert_close(kan.act(obs), prior_action(obs, 12, 10.0, 1.0).reshape(-1, 1), atol=1e-5, rtol=0)
        mlp = make_ppo_policy(algo_config(PPO), env)
        assert mlp.act(obs).abs().max() < 0.05  # the last layer starts at 1% of its scale
        loc, scale = mlp(obs)
    assert torch.allclose(scale, torch.full_like(scale, 0.5))  # algo.init_std, the same in every state
    assert loc.shape == scale.shape == (len(obs), 1)


def test_the_stochastic_actor_samples_around_its_mean_and_writes_the_log_probability():
    obs, env = _states()
    policy = make_ppo_policy(algo_config(PPO), env)
    start = env.reset()
    with set_exploration_type(ExplorationType.RANDOM):  # as the Collector samples
        td = stochastic_actor(policy)(start.clone())
    assert "action_log_prob" in td.keys() and td["action"].shape == (8, 1)
    loc, scale = policy(td["policy_observation"])
    assert (td["action"] - loc).abs().max() > 0.05  # a sample, not the mean
    expected = torch.distributions.Normal(loc, scale).log_prob(td["action"]).sum(-1)
    torch.testing.assert_close(td["action_log_prob"], expected)
    det = deterministic_actor(policy)(start.clone())["action"]
    torch.testing.assert_close(det, policy.act(start["policy_observation"]))


def test_stagger_moves_each_world_clock_and_the_worlds_then_end_apart():
    env = UAVSearchTrackEnv(num_envs=6, seed=2, max_steps=50, num_obstacles=0)
    env.reset()
    offsets = env.stagger(torch.Generator().manual_seed(0))
    assert ((offsets >= 0) & (offsets < 50)).all() and len(set(offsets.tolist())) > 1
    ends = torch.full((6,), -1)
    td = env.reset()
    env.stagger(torch.Generator().manual_seed(0))
    for t in range(50):
        td["action"] = torch.zeros(6, 1)
        nxt = env.step(td)["next"]
        first = nxt["truncated"][:, 0] & (ends < 0)
        ends[first] = t + 1
        td = nxt
    assert torch.equal(ends, 50 - offsets)  # a world truncates after max_steps - offset steps


@pytest.mark.slow
def test_a_ppo_run_logs_exactly_n_whole_episodes_and_hands_on_an_agent(tmp_path):
    from uav_torchrl.train import train

    over = {"num_envs": 8, "episodes": 12, "env.max_steps": 30, "algo.rollout_steps": 10, "algo.minibatch_size": 40}
    over |= {"eval_every": 6, "eval_episodes": 2, "final_eval_episodes": 2, "progress": False, "logger": "none"}
    cfg = _ppo_cfg(**over)
    rows = train(cfg, tmp_path)
    assert [r["episode"] for r in rows] == list(range(1, 13))
    with open(tmp_path / "episodes.csv") as f:
        logged = list(csv.DictReader(f))
    assert len(logged) == 12 and all(float(r["tracking_steps"]) <= 30 for r in logged)
    assert all(float(r["frames"]) >= 8 * 10 for r in logged)  # no first (staggered) episode: each ends a batch later
    with open(tmp_path / "eval.csv") as f:
        assert len(list(csv.DictReader(f))) >= 1
    agent = agent_from_checkpoint(str(tmp_path / "checkpoint.pt"), EnvConfig.from_any(cfg.env))
    summary, _ = evaluate_policy("ppo", EnvConfig.from_any(cfg.env), 2, agent=agent)
    assert 0 <= summary["tracking_steps"]["mean"] <= 30
    assert (tmp_path / "before_after.json").is_file() and (tmp_path / "timing.json").is_file()


def _ppo_cfg(**over):
    """The training config with ``algo=ppo`` (its seed the run's), then the dotted values ``over``."""
    from uav_torchrl.experiments.common import group_config

    cfg = cfg_for()
    cfg.algo = OmegaConf.to_container(OmegaConf.merge(group_config("algo", "ppo"), {"seed": 0}))
    for k, v in over.items():
        OmegaConf.update(cfg, k, v)
    return cfg


@pytest.mark.parametrize(
    "key,value",
    [
        ("actor", "cnn"),
        ("clip_epsilon", 0.0),
        ("epochs", 0),
        ("gae_lambda", 1.5),
        ("init_std", -0.1),
        ("minibatch_size", 0),
        ("rollout_steps", 0),
        ("lr", 2.0),
        ("reward_scale", 0.0),
    ],  # fmt: skip
)
def test_bad_ppo_values_are_named(key, value):
    with pytest.raises(ValueError, match=rf"^algo\.{key}="):
        algo_config({**PPO, key: value})


def test_a_ppo_run_refuses_resume_before_any_work(tmp_path):
    from uav_torchrl.train import train

    cfg = _ppo_cfg(resume="some/checkpoint.pt")
    with pytest.raises(ValueError, match=r"^resume='some/checkpoint.pt': a PPO run does not resume"):
        train(cfg, tmp_path)
    assert not list(tmp_path.iterdir())
