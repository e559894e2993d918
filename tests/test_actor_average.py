"""algo.actor_average: the EMA of the actor's weights a run hands on (uav_torchrl.algos.averaging)."""

from __future__ import annotations

import pytest
import torch
from test_train import cfg_for

from uav_torchrl.algos import load_checkpoint
from uav_torchrl.algos.averaging import make_average, update_average
from uav_torchrl.algos.checkpoint import actor_state, agent_from_checkpoint
from uav_torchrl.envs import EnvConfig
from uav_torchrl.train import train


def test_the_average_follows_the_recursion_by_hand():
    actor = torch.nn.Linear(2, 1)
    actor.register_buffer("steps", torch.tensor([3]))  # not floating: never averaged
    with torch.no_grad():
        actor.weight.copy_(torch.tensor([[1.0, -2.0]]))
        actor.bias.fill_(0.5)
    assert make_average(actor, 0.0) is None
    average = make_average(actor, 0.9)
    assert not any(p.requires_grad for p in average.parameters())
    with torch.no_grad():
        actor.weight.copy_(torch.tensor([[3.0, 2.0]]))
        actor.bias.fill_(-0.5)
        actor.steps.fill_(7)
    update_average(average, actor, 0.9)  # 0.9 * old + 0.1 * new
    torch.testing.assert_close(average.weight, torch.tensor([[1.2, -1.6]]))
    torch.testing.assert_close(average.bias, torch.tensor([0.4]))
    update_average(average, actor, 0.9)  # again: 0.9 * (0.9 old + 0.1 new) + 0.1 new
    torch.testing.assert_close(average.weight, torch.tensor([[0.81 * 1 + 0.19 * 3, 0.81 * -2 + 0.19 * 2]]))
    assert int(average.steps) == 3
    assert actor.weight.requires_grad  # the actor itself is untouched
    torch.testing.assert_close(actor.weight.detach(), torch.tensor([[3.0, 2.0]]))


#: a tiny KbDDPG run whose actor trains from the start; no GP and no evaluation unless a test adds them
TINY = {
    "env.max_steps": 20,
    "env.size": 200,
    "env.num_obstacles": 0,
    "env.start_clearance": 70,
    "warmup_frames": 20,
    "batch_size": 16,
    "frames_per_batch": 10,
    "algo.actor_delay_frames": 0,
    "use_predictor": False,
    "eval_every": 0,
    "final_eval_episodes": 0,
    "progress": False,
    "logger": "none",
    "checkpoint_every": 1,
}


def _run(path, decay: float, episodes: int = 3, **over):
    train(cfg_for(**{**TINY, "algo.actor_average": decay, "episodes": episodes, **over}), path)
    return load_checkpoint(path / "checkpoint.pt", "kbddpg")


def _close(a, b) -> bool:
    return all(torch.allclose(a[k].float(), b[k].float(), equal_nan=True) for k in a)


def _same(a, b) -> bool:
    """Equal up to float rounding (two identical runs in one process differ by ~3e-8 here: the CPU kernels'
    summation order is not fixed; some KAN buffers hold NaN, which torch.equal never calls equal)."""
    return all(torch.allclose(a[k].float(), b[k].float(), rtol=0, atol=1e-5, equal_nan=True) for k in a)


def test_averaging_leaves_training_alone_and_the_checkpoint_flies_the_average(tmp_path):
    evals = {"eval_every": 1, "eval_episodes": 2}  # the periodic evaluation flies the average: no effect either
    plain = _run(tmp_path / "plain", 0.0, **evals)
    averaged = _run(tmp_path / "avg", 0.9, **evals)
    assert plain["actor_average"] is None
    # the last actor is the same with or without the average: training never reads it
    assert _same(plain["actor"], averaged["actor"])
    assert not _close(averaged["actor"], averaged["actor_average"])  # it lags the last actor
    env = EnvConfig(max_steps=20)
    auto = agent_from_checkpoint(str(tmp_path / "avg" / "checkpoint.pt"), env)
    last = agent_from_checkpoint(str(tmp_path / "avg" / "checkpoint.pt"), env, actor_weights="last")
    assert _close(auto.actor.state_dict(), averaged["actor_average"])
    assert _close(last.actor.state_dict(), averaged["actor"])
    saved = torch.load(tmp_path / "avg" / "actor.pt", weights_only=False)
    assert _close(saved, averaged["actor_average"])  # actor.pt is the run's product too
    with pytest.raises(ValueError, match=r"^actor_weights='average': checkpoint=.*kept no weight average"):
        actor_state(plain, "plain.pt", "average")
    assert actor_state(plain, "plain.pt", "auto") is plain["actor"]


def test_resume_continues_the_average(tmp_path):
    whole = _run(tmp_path / "whole", 0.9, episodes=3)
    _run(tmp_path / "part", 0.9, episodes=2)
    resumed = _run(tmp_path / "part", 0.9, episodes=3, resume=str(tmp_path / "part" / "checkpoint.pt"))
    assert _same(whole["actor_average"], resumed["actor_average"])
    with pytest.raises(ValueError, match=r"^resume=.*algo.actor_average=0.9, this run has 0.0"):
        _run(tmp_path / "part", 0.0, episodes=4, resume=str(tmp_path / "part" / "checkpoint.pt"))


def test_evaluate_actor_weights_needs_a_checkpoint():
    from test_config import _compose

    from uav_torchrl.evaluate import validate

    validate(_compose("evaluate"))  # auto, the default, is fine without one
    with pytest.raises(ValueError, match=r"^actor_weights=last: needs checkpoint"):
        validate(_compose("evaluate", actor_weights="last"))
