"""DDPG family: factories, one update, the KbDDPG actor at init, end-to-end runs, bad input."""

from __future__ import annotations

import copy

import pytest
import torch
from conftest import run_module
from omegaconf import OmegaConf

from uav_torchrl.algos import make_actor, make_critic, make_env, make_loss
from uav_torchrl.baselines import PriorPolicy
from uav_torchrl.envs import EnvConfig
from uav_torchrl.train import update, validate

ALGO = {
    "name": "kbddpg",
    "prior": "phi_g - 10*phi_o",
    "extra_nodes": 2,
    "lr_actor": 5e-4,
    "lr_critic": 2e-3,
    "betas": [0.9, 0.999],
    "gamma": 0.99,
    "tau": 0.005,
    "critic_cells": [64, 64],
    "sigma_init": 0.3,
    "sigma_end": 0.05,
    "annealing_steps": 100,
    "seed": 0,
}


def test_kbddpg_actor_equals_the_prior_policy_at_init():
    env = make_env(EnvConfig(), None, num_envs=64, seed=3)
    td = env.reset()
    for _ in range(5):
        td = env.step(PriorPolicy()(td))["next"]
    ours = make_actor(ALGO, env)(td.clone())["action"]
    prior = PriorPolicy()(td.clone())["action"]
    assert torch.allclose(ours, prior, atol=1e-5)


def test_updates_lower_the_critic_loss_on_a_fixed_batch():
    env = make_env(EnvConfig(max_steps=40), None, num_envs=8, seed=0)
    actor, critic = make_actor(ALGO, env), make_critic(ALGO, env)
    loss, updater = make_loss(actor, critic, 0.99, 0.005)
    batch = env.rollout(40, PriorPolicy(), break_when_any_done=False).reshape(-1)[:256]
    opt_a = torch.optim.Adam(loss.actor_network_params.flatten_keys().values(), lr=5e-4)
    opt_c = torch.optim.Adam(loss.value_network_params.flatten_keys().values(), lr=2e-3)
    first = float(loss(batch.clone())["loss_value"].detach())
    actor_before = copy.deepcopy(list(loss.actor_network_params.flatten_keys().values()))
    for _ in range(30):
        update(loss, updater, opt_a, opt_c, batch.clone(), None, 0.0)
    assert float(loss(batch.clone())["loss_value"].detach()) < 0.5 * first
    after = list(loss.actor_network_params.flatten_keys().values())
    assert any(not torch.equal(a, b) for a, b in zip(actor_before, after, strict=True))


def cfg_for(**over):
    from pathlib import Path

    conf = Path(__file__).resolve().parent.parent / "conf"
    base = OmegaConf.load(conf / "train.yaml")
    base.algo = OmegaConf.load(conf / "algo" / "kbddpg.yaml")
    for k, v in over.items():
        OmegaConf.update(base, k, v)
    return base


@pytest.mark.parametrize(
    "key,value,msg",
    [
        ("algo.name", "ppo", "algo.name='ppo'"),
        ("algo.lr_actor", 0.0, "algo.lr_actor=0.0"),
        ("batch_size", 10**6, "batch_size=1000000"),
        ("episodes", 0, "episodes=0"),
    ],
)
def test_bad_training_config_is_named(key, value, msg):
    with pytest.raises(ValueError, match=msg.replace("(", r"\(")):
        validate(cfg_for(**{key: value}))


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["ddpg", "kan_ddpg", "kbddpg", "ddpgfd"])
def test_two_episode_training_run(tmp_path, algo):
    out = run_module(
        "uav_torchrl.train",
        f"algo={algo}",
        "episodes=2",
        "env.max_steps=40",
        "warmup_frames=16",
        "batch_size=16",
        "frames_per_batch=10",
        "env.num_obstacles=0",
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    lines = (tmp_path / "episodes.csv").read_text().splitlines()
    assert lines[0].startswith("episode,reward") and len(lines) >= 3
    last = dict(zip(lines[0].split(","), lines[-1].split(","), strict=True))
    assert last["loss_value"] != "nan" and last["loss_actor"] != "nan"  # updates really ran
    for name in ("actor.pt", "critic.pt", "training.png", "checkpoint.pt"):
        assert (tmp_path / name).stat().st_size > 0
    assert not list(tmp_path.glob("*.tmp"))


TINY = ["env.max_steps=30", "warmup_frames=32", "batch_size=16", "frames_per_batch=10", "checkpoint_every=1"]


@pytest.mark.slow
def test_sigkill_then_resume_finishes_the_episodes(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    from uav_torchrl.train import load_checkpoint

    first, second = tmp_path / "first", tmp_path / "second"
    first.mkdir()
    second.mkdir()
    cmd = [sys.executable, "-m", "uav_torchrl.train", "algo=ddpg", "episodes=6", *TINY, f"hydra.run.dir={first}"]
    proc = subprocess.Popen(
        cmd, cwd=first, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=dict(os.environ, MPLBACKEND="Agg")
    )
    ckpt, deadline = first / "checkpoint.pt", time.time() + 240
    try:
        while time.time() < deadline:
            if ckpt.exists():
                try:
                    if len(load_checkpoint(ckpt, "ddpg")["rows"]) >= 2:
                        break
                except ValueError:
                    pass  # caught between the write of the temp file and the rename: not yet readable
            time.sleep(0.1)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait()
    done = len(load_checkpoint(ckpt, "ddpg")["rows"])  # intact after the kill
    assert 2 <= done < 6
    out = run_module("uav_torchrl.train", "algo=ddpg", "episodes=6", *TINY, f"resume={ckpt}", cwd=second)
    assert out.returncode == 0, out.stderr
    rows = (second / "episodes.csv").read_text().splitlines()[1:]
    assert len(rows) == 6
    assert [int(r.split(",")[0]) for r in rows] == [1, 2, 3, 4, 5, 6]
    assert len(load_checkpoint(second / "checkpoint.pt", "ddpg")["rows"]) == 6


def test_bad_checkpoints_are_refused(tmp_path):
    from uav_torchrl.train import load_checkpoint, save_checkpoint

    good = tmp_path / "c.pt"
    save_checkpoint(good, {"format": 1, "algo": "ddpg", "rows": []})
    assert load_checkpoint(good, "ddpg")["algo"] == "ddpg"
    with pytest.raises(ValueError, match="not 'kbddpg'"):
        load_checkpoint(good, "kbddpg")
    bad = tmp_path / "bad.pt"
    bad.write_bytes(good.read_bytes()[:40])
    with pytest.raises(ValueError, match="resume=.*corrupt"):
        load_checkpoint(bad, "ddpg")
    with pytest.raises(ValueError, match="resume=.*corrupt"):
        load_checkpoint(tmp_path / "missing.pt", "ddpg")


@pytest.mark.slow
def test_evaluate_a_trained_checkpoint(tmp_path):
    train_dir, eval_dir = tmp_path / "train", tmp_path / "eval"
    train_dir.mkdir()
    eval_dir.mkdir()
    out = run_module("uav_torchrl.train", "algo=kbddpg", "episodes=2", *TINY, cwd=train_dir)
    assert out.returncode == 0, out.stderr
    ckpt = train_dir / "checkpoint.pt"
    out = run_module(
        "uav_torchrl.evaluate", f"checkpoint={ckpt}", "episodes=4", "env.max_steps=40", "progress=false", cwd=eval_dir
    )
    assert out.returncode == 0, out.stderr
    assert "policy=checkpoint" in out.stdout and (eval_dir / "metrics.json").exists()


def test_evaluate_names_a_bad_checkpoint(tmp_path):
    from uav_torchrl.evaluate import evaluate_policy

    (tmp_path / "x.pt").write_text("not a checkpoint")
    with pytest.raises(ValueError, match="checkpoint=.*corrupt"):
        evaluate_policy("prior", EnvConfig(), episodes=2, checkpoint=str(tmp_path / "x.pt"))
