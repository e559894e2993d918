"""The action-gradient check (why the paper's set-up cannot learn): common random numbers, finite differences."""

from __future__ import annotations

import math

import pytest
import torch
from tensordict.nn import TensorDictModule
from test_learning_keys import ALGO

from uav_torchrl.algos import make_actor, make_env
from uav_torchrl.algos.checkpoint import TrainedAgent
from uav_torchrl.algos.diagnostics import action_gradient_check
from uav_torchrl.algos.factory import OBS
from uav_torchrl.baselines import PriorPolicy
from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv

CFG = EnvConfig(max_steps=60, size=80, num_obstacles=1)


class _LinearQ(torch.nn.Module):
    """Q(s, a) = slope * a: its finite difference in a is ``slope`` exactly."""

    def __init__(self, slope: float) -> None:
        super().__init__()
        self.slope = torch.nn.Parameter(torch.tensor(slope))

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.slope * action + 0.0 * obs[..., :1]


def test_two_copies_of_a_world_seed_fly_identically():
    env = UAVSearchTrackEnv(CFG, num_envs=4, seed=0, world_seeds=[7, 7, 9, 9])
    data = env.rollout(60, PriorPolicy(), break_when_any_done=False)
    pos = data["next", "uav_position"]
    assert torch.equal(pos[0], pos[1]) and torch.equal(pos[2], pos[3]) and not torch.equal(pos[0], pos[2])


def test_finite_differences_by_hand():
    shell = make_env(CFG, None, num_envs=1, seed=0)
    agent = TrainedAgent(make_actor(ALGO, shell), None)
    critic = TensorDictModule(_LinearQ(3.0), in_keys=[OBS, "action"], out_keys=["state_action_value"])
    out = action_gradient_check(critic, agent, CFG, pairs=6, seed=5, at_step=10, delta=0.2)
    assert out["grad_pairs"] >= 3
    assert math.isclose(out["grad_critic_abs"], 3.0, rel_tol=1e-5)  # (Q(a+) - Q(a-)) / (a+ - a-) = slope
    assert out["grad_mc_abs"] >= 0 and 0.0 <= out["grad_sign_agreement"] <= 1.0
    none = action_gradient_check(critic, agent, CFG, pairs=3, seed=5, at_step=10, delta=0.0)
    assert none["grad_pairs"] == 0  # no perturbation: nothing to compare


def test_diagnose_reports_the_gradient_check(tmp_path, monkeypatch):
    """Also: a checkpoint whose state has the density patch is diagnosed with its own observed env keys (none
    given), and the file is read once."""
    from test_train import cfg_for

    import uav_torchrl.algos as algos
    from uav_torchrl.experiments.diagnose import diagnose
    from uav_torchrl.train import train

    over = {"episodes": 1, "env.max_steps": 40, "warmup_frames": 10, "batch_size": 8, "frames_per_batch": 10}
    over |= {"eval_every": 0, "final_eval_episodes": 0, "progress": False, "use_predictor": False}
    train(cfg_for(**over, **{"env.density_patch": 3}), tmp_path)
    reads = []
    load = algos.load_checkpoint
    monkeypatch.setattr(algos, "load_checkpoint", lambda *a, **k: reads.append(a[0]) or load(*a, **k))
    result = diagnose(str(tmp_path / "checkpoint.pt"), {"max_steps": 40}, 2, 0, 10.0, 4, 5, (0.2,))
    g = result["action_gradient"]["delta=0.2"]
    assert g["grad_pairs"] >= 1 and g["grad_critic_abs"] >= 0
    assert reads == [str(tmp_path / "checkpoint.pt")]


def test_repeat_reliability_by_hand():
    from uav_torchrl.algos.diagnostics import repeat_reliability

    x = torch.tensor([[1.0, 2.0], [3.0, 1.0], [5.0, 6.0], [0.0, 1.0]])
    a, b = x[:, 0] - x[:, 0].mean(), x[:, 1] - x[:, 1].mean()
    cov = float((a * b).sum() / 3)
    var = float(((a * a).sum() / 3 + (b * b).sum() / 3) / 2)
    assert math.isclose(repeat_reliability(x), cov / var, rel_tol=1e-6)
    same = torch.tensor([[1.0, 1.0], [2.0, 2.0], [4.0, 4.0]])
    assert math.isclose(repeat_reliability(same), 1.0, rel_tol=1e-9)  # repetitions agree: all signal
    assert math.isnan(repeat_reliability(x[:, :1]))  # one repetition: nothing to compare


def test_reseed_worlds_gives_common_or_fresh_random_numbers():
    env = UAVSearchTrackEnv(CFG, num_envs=3, seed=0, world_seeds=[7, 7, 7])
    policy = PriorPolicy()
    td = env.rollout(10, policy, break_when_any_done=False, auto_reset=False, tensordict=env.reset())
    env.reseed_worlds([1, 1, 2])  # worlds 0 and 1 keep sharing their future, world 2 gets its own
    later = env.rollout(40, policy, break_when_any_done=False, auto_reset=False, tensordict=td[..., -1]["next"])
    pos = later["next", "target_position"]  # the target's random walk follows the world's generator
    assert torch.equal(pos[0], pos[1]) and not torch.equal(pos[0], pos[2])
    with pytest.raises(ValueError, match="seeds"):
        env.reseed_worlds([1, 2])
    with pytest.raises(ValueError, match="world_seeds"):
        UAVSearchTrackEnv(CFG, num_envs=2, seed=0).reseed_worlds([1, 2])


def test_repeats_report_the_reliability_of_the_slope():
    shell = make_env(CFG, None, num_envs=1, seed=0)
    agent = TrainedAgent(make_actor(ALGO, shell), None)
    critic = TensorDictModule(_LinearQ(3.0), in_keys=[OBS, "action"], out_keys=["state_action_value"])
    one = action_gradient_check(critic, agent, CFG, pairs=6, seed=5, at_step=10, delta=0.2)
    two = action_gradient_check(critic, agent, CFG, pairs=6, seed=5, at_step=10, delta=0.2, repeats=2)
    assert math.isnan(one["grad_mc_reliability"]) and two["grad_pairs"] == one["grad_pairs"]
    assert math.isclose(two["grad_critic_abs"], 3.0, rel_tol=1e-5)  # the critic sees the same states
    assert two["grad_mc_reliability"] <= 1.0 + 1e-9
    assert 0.0 <= two["grad_corr_ceiling"] <= 1.0 or math.isnan(two["grad_corr_ceiling"])


def test_critic_probe_fits_and_checks(tmp_path):
    from test_train import cfg_for

    from uav_torchrl.experiments.critic_probe import critic_probe
    from uav_torchrl.train import train

    over = {"episodes": 1, "env.max_steps": 40, "warmup_frames": 10, "batch_size": 8, "frames_per_batch": 10}
    over |= {"eval_every": 0, "final_eval_episodes": 0, "progress": False, "use_predictor": False}
    train(cfg_for(**over), tmp_path)
    env = {"max_steps": 40, "shield_horizon": 2}  # the default's filter: its prior leaves the avoiding to it
    cfg = {"checkpoint": str(tmp_path / "checkpoint.pt"), "env": env, "actor": "start", "sigma": 0.3}
    cfg |= {"gamma": 0.0, "worlds": 4, "episodes": 2, "updates": 300, "batch_size": 64, "lr": 2e-3, "tau": 0.005}
    cfg |= {"seed": 0, "grad_pairs": 6, "grad_step": 5, "grad_delta": 0.2, "grad_repeats": 2}
    out = critic_probe(cfg)
    assert out["transitions"] == 4 * 2 * 39  # every step but each episode's truncated last one (no collisions here)
    assert out["td_loss_last"] < out["td_loss_first"]  # gamma = 0: a plain regression of r on (s, a) that fits
    assert out["grad_pairs"] >= 3 and out["gamma"] == 0.0
