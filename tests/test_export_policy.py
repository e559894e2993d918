"""``uav_torchrl.export_policy``: a training checkpoint reduced to its agent flies exactly like the full file."""

from __future__ import annotations

import pytest
import torch

from tests.test_train import cfg_for
from uav_torchrl.envs import EnvConfig


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """A 3-episode KbDDPG run with a fitted GP and a few updates: its full checkpoint and its export."""
    from uav_torchrl.export_policy import export_policy
    from uav_torchrl.train import train

    root = tmp_path_factory.mktemp("export")
    over = {"env.max_steps": 120, "env.size": 50, "env.num_obstacles": 2, "env.num_occlusions": 1}
    over.update({"predict.refit_every": 1, "warmup_frames": 100, "batch_size": 32, "algo.actor_delay_frames": 0})
    over.update({"eval_every": 0, "final_eval_episodes": 0, "progress": False, "logger": "none", "episodes": 3})
    train(cfg_for(**over), root / "run")
    full = root / "run" / "checkpoint.pt"
    export_policy(full, root / "policy.pt")
    return full, root / "policy.pt", over


def test_the_export_is_small_and_evaluates_like_the_checkpoint(trained):
    from uav_torchrl.algos import load_checkpoint
    from uav_torchrl.algos.checkpoint import policy_only
    from uav_torchrl.evaluate import evaluate_policy

    full, slim, _ = trained
    state = load_checkpoint(slim, None, key="checkpoint")
    assert state["predictor"]["x"] is not None  # the GP came along (its data, not its N x N factor)
    assert {"buffer", "opt_actor", "opt_critic", "loss"}.isdisjoint(k for k, v in state.items() if v is not None)
    assert slim.stat().st_size < full.stat().st_size / 3
    older = {**state, "predictor": {**state["predictor"], "chol": torch.eye(3)}}  # written in an older format
    assert "chol" not in policy_only(older)["predictor"]
    env = EnvConfig(size=50, max_steps=120, num_obstacles=2, num_occlusions=1)
    _, a = evaluate_policy("checkpoint", env, episodes=3, checkpoint=str(full))
    _, b = evaluate_policy("checkpoint", env, episodes=3, checkpoint=str(slim))
    for key in ("tracking_steps", "coverage", "collision"):
        assert torch.equal(a[key], b[key]), key


def test_the_export_refuses_resume_diagnose_and_overwriting_its_source(trained, tmp_path):
    from uav_torchrl.experiments.diagnose import diagnose
    from uav_torchrl.export_policy import export_policy, main
    from uav_torchrl.train import train

    full, slim, over = trained
    with pytest.raises(ValueError, match=r"resume=.*policy-only checkpoint"):
        train(cfg_for(**{**over, "episodes": 4, "resume": str(slim)}), tmp_path / "again")
    with pytest.raises(ValueError, match=r"checkpoint=.*policy-only checkpoint .* no critic"):
        diagnose(str(slim), {"size": 50, "max_steps": 120}, episodes=1)
    before = full.read_bytes()
    with pytest.raises(ValueError, match="out=.*the checkpoint itself"):
        export_policy(full, full)
    assert full.read_bytes() == before
    with pytest.raises(ValueError, match="out=.*no folder"):
        export_policy(full, tmp_path / "missing" / "p.pt")
    with pytest.raises(SystemExit, match="usage"):
        main([f"checkpoint={full}"])


def test_the_export_refuses_a_folder_as_out_and_leaves_no_temp_file(trained, tmp_path):
    from uav_torchrl.export_policy import export_policy

    full, _, _ = trained
    folder = tmp_path / "exports"
    folder.mkdir()
    with pytest.raises(ValueError, match=r"out=.*is a folder"):
        export_policy(full, folder)
    assert list(tmp_path.iterdir()) == [folder] and not list(folder.iterdir())


def test_damaged_and_non_finite_checkpoints_are_refused_at_load(trained, tmp_path):
    """A checkpoint with NaN weights, one missing a field, or a hand-made dict of the right format is refused by
    name when it is read: evaluate and resume never start on it."""
    from uav_torchrl.algos import load_checkpoint
    from uav_torchrl.evaluate import evaluate_policy
    from uav_torchrl.train import train

    full, slim, over = trained
    state = torch.load(full, weights_only=False)
    weight = next(k for k, v in state["actor"].items() if v.is_floating_point())
    nan = {**state, "actor": {**state["actor"], weight: torch.full_like(state["actor"][weight], float("nan"))}}
    torch.save(nan, tmp_path / "nan.pt")
    with pytest.raises(ValueError, match=rf"checkpoint=.*nan.pt.*non-finite values in actor.{weight}"):
        evaluate_policy("checkpoint", EnvConfig(size=50), episodes=1, checkpoint=str(tmp_path / "nan.pt"))
    critic_nan = {**state, "opt_critic": {**state["opt_critic"]}}
    critic_nan["opt_critic"]["state"] = {0: {**state["opt_critic"]["state"][0]}}
    critic_nan["opt_critic"]["state"][0]["exp_avg"] = torch.full((3,), float("inf"))
    torch.save(critic_nan, tmp_path / "inf.pt")
    run = tmp_path / "resumed"
    with pytest.raises(ValueError, match=r"resume=.*inf.pt.*non-finite values in opt_critic"):
        train(cfg_for(**{**over, "episodes": 4, "resume": str(tmp_path / "inf.pt")}), run)
    assert not run.exists()  # refused before any file was written
    torch.save({"format": state["format"]}, tmp_path / "bare.pt")
    with pytest.raises(ValueError, match=r"checkpoint=.*bare.pt.*missing \['algo', 'config'"):
        load_checkpoint(tmp_path / "bare.pt", None, key="checkpoint")
    no_buffer = {k: v for k, v in state.items() if k != "buffer"}
    torch.save(no_buffer, tmp_path / "no_buffer.pt")
    with pytest.raises(ValueError, match=r"missing \['buffer'\]"):
        load_checkpoint(tmp_path / "no_buffer.pt", None)
    load_checkpoint(slim, None)  # an export lacks the resume fields by design
