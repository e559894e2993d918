"""DDPG family: factories, one update, the KbDDPG actor at init, end-to-end runs, bad input."""

from __future__ import annotations

import copy
import dataclasses
import json
import os
from pathlib import Path

import pytest
import torch
from conftest import run_module
from omegaconf import OmegaConf

from uav_torchrl.algos import make_actor, make_critic, make_env, make_loss
from uav_torchrl.baselines import PriorPolicy
from uav_torchrl.envs import EnvConfig
from uav_torchrl.train import validate
from uav_torchrl.training.update import update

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
    """The composed training config (Hydra's compose API) with ``over`` applied."""

    from hydra import compose, initialize_config_dir

    conf = Path(__file__).resolve().parent.parent / "conf"
    with initialize_config_dir(config_dir=str(conf), version_base=None):
        cfg = compose(config_name="train")
    cfg = OmegaConf.create(OmegaConf.to_container(cfg))  # untyped (interpolations kept): a bad value reaches the check
    for k, v in over.items():
        OmegaConf.update(cfg, k, v)
    return cfg


@pytest.mark.parametrize(
    "key,value,msg",
    [
        ("algo.name", "sac", "algo.name='sac'"),
        ("algo.lr_actor", 0.0, "algo.lr_actor=0.0"),
        ("batch_size", 10**6, "batch_size=1000000"),
        ("episodes", 0, "episodes=0"),
        ("logger", "mlflow", "logger='mlflow'"),
        ("eval_every", -1, "eval_every=-1"),
        ("predict.w", 0, "predict.w=0"),
        ("algo.gamma", 1.5, "algo.gamma=1.5"),
        ("algo.extra_nodes", -1, "algo.extra_nodes=-1"),
        ("use_predictor", "maybe", "use_predictor='maybe'"),
        ("progress", "yes", "progress='yes'"),
        ("seed", "abc", "seed='abc'"),
        ("device", "tpu", "device='tpu'"),
        ("adam", "sgd", "adam='sgd'"),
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
        "eval_every=1",
        "eval_episodes=2",
        "++algo.actor_delay_frames=0",  # the actor trains in this short run (during a delay its loss is NaN)
        "device=auto",  # CUDA when present, else the CPU: nothing may hard-code the CPU
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    lines = (tmp_path / "episodes.csv").read_text().splitlines()
    assert lines[0].startswith("episode,reward") and len(lines) >= 3
    last = dict(zip(lines[0].split(","), lines[-1].split(","), strict=True))
    assert last["loss_value"] != "nan" and last["loss_actor"] != "nan"  # updates really ran
    for name in ("actor.pt", "critic.pt", "training.png", "checkpoint.pt", "timing.json"):
        assert (tmp_path / name).stat().st_size > 0
    assert not list(tmp_path.glob("*.tmp"))
    evals = (tmp_path / "eval.csv").read_text().splitlines()
    assert evals[0].startswith("episode,coverage") and [r.split(",")[0] for r in evals[1:]] == ["1", "2"]
    assert "env + transforms + GP" in out.stdout
    timing = json.loads((tmp_path / "timing.json").read_text())
    assert timing["torch_threads"] == 1 and timing["mkl_cbwr"] is None  # conftest: one thread; the default float mode


TINY = ["env.max_steps=30", "warmup_frames=32", "batch_size=16", "frames_per_batch=10", "checkpoint_every=1"]


def test_resumed_timing_continues_the_checkpoints(tmp_path):
    """timing.json of a resumed run adds the checkpoint's wall and section seconds (the whole run), and says
    from which episode it counts when the checkpoint predates timing (``timed_from_episode``)."""
    import json
    import time

    from uav_torchrl.algos import load_checkpoint, save_checkpoint
    from uav_torchrl.train import train

    over = {"env.max_steps": 20, "warmup_frames": 16, "batch_size": 8, "frames_per_batch": 10}
    over.update({"eval_every": 0, "progress": False, "logger": "none", "final_eval_episodes": 0, "episodes": 2})
    train(cfg_for(**over), tmp_path / "a")
    ckpt, a = tmp_path / "a" / "checkpoint.pt", json.loads((tmp_path / "a" / "timing.json").read_text())
    state = load_checkpoint(ckpt, "kbddpg")
    assert state["clock"]["wall_s"] == pytest.approx(a["wall_s"], rel=0.05) and a["timed_from_episode"] == 1
    train(cfg_for(**{**over, "episodes": 3, "resume": str(ckpt)}), tmp_path / "b")
    b = json.loads((tmp_path / "b" / "timing.json").read_text())
    assert b["timed_from_episode"] == 1 and b["frames"] > a["frames"]
    for timing_key, clock_key in (("wall_s", "wall_s"), ("update_s", "update_s"), ("policy_inference_s", "policy_s")):
        assert b[timing_key] > state["clock"][clock_key]
    del state["clock"]  # a checkpoint from before timing was checkpointed
    save_checkpoint(tmp_path / "old.pt", state)
    started = time.perf_counter()
    train(cfg_for(**{**over, "episodes": 3, "resume": str(tmp_path / "old.pt")}), tmp_path / "c")
    elapsed = time.perf_counter() - started
    c = json.loads((tmp_path / "c" / "timing.json").read_text())
    # only this process's seconds: no longer than the call itself, whatever the machine's load (a comparison with
    # b's wall seconds failed on a loaded machine)
    assert c["timed_from_episode"] == 3 and c["wall_s"] <= elapsed


def test_checkpoint_holds_the_gp_data_and_resume_restores_them(tmp_path):
    from uav_torchrl.algos import load_checkpoint
    from uav_torchrl.train import train

    # no updates (warm-up never reached): the prior-initialised KbDDPG actor tracks, the GP collects data
    over = {"env.max_steps": 300, "env.size": 50, "env.num_obstacles": 0, "env.num_occlusions": 0}
    over.update({"predict.refit_every": 1, "warmup_frames": 10**5})
    over.update({"eval_every": 0, "progress": False, "logger": "none", "episodes": 3, "checkpoint_every": 3})
    train(cfg_for(**over), tmp_path / "a")
    first = load_checkpoint(tmp_path / "a" / "checkpoint.pt", "kbddpg")
    assert len(first["gp_data"]["episodes"]) >= 1 and first["predictor"]["x"] is not None
    over.update({"episodes": 4, "resume": str(tmp_path / "a" / "checkpoint.pt")})
    train(cfg_for(**over), tmp_path / "b")
    second = load_checkpoint(tmp_path / "b" / "checkpoint.pt", "kbddpg")
    assert len(second["rows"]) == 4
    kept = len(first["gp_data"]["episodes"])
    for a, b in zip(first["gp_data"]["episodes"], second["gp_data"]["episodes"][:kept], strict=True):
        assert torch.equal(a.nan_to_num(7.0), b.nan_to_num(7.0))


@pytest.mark.slow
def test_resume_with_another_config_names_the_key_and_keeps_the_checkpoint(tmp_path):
    first, second = tmp_path / "first", tmp_path / "second"
    first.mkdir()
    second.mkdir()
    assert run_module("uav_torchrl.train", "algo=ddpg", "episodes=1", *TINY, cwd=first).returncode == 0
    ckpt = first / "checkpoint.pt"
    before = ckpt.read_bytes()
    out = run_module(
        "uav_torchrl.train", "algo=ddpg", "episodes=2", *TINY, "env.alpha=0.03", f"resume={ckpt}", cwd=second
    )
    assert out.returncode != 0
    assert "env.alpha=0.015" in out.stderr and "0.03" in out.stderr
    assert ckpt.read_bytes() == before and not (second / "checkpoint.pt").exists()


def test_check_same_config_names_the_first_differing_key():
    from uav_torchrl.algos import check_same_config

    saved = {
        "config": {"algo": {"name": "kbddpg", "lr_actor": 5e-4}, "env": {"size": 125}, "state": {}, "predict": None}
    }
    check_same_config(saved, saved["config"], "c.pt")
    now = {"algo": {"name": "kbddpg", "lr_actor": 1e-3}, "env": {"size": 125}, "state": {}, "predict": None}
    with pytest.raises(ValueError, match=r"resume='c.pt'.*algo.lr_actor=0.0005, this run has 0.001"):
        check_same_config(saved, now, "c.pt")
    with pytest.raises(ValueError, match=r"predict=None"):
        check_same_config(saved, {**saved["config"], "predict": {"w": 20}}, "c.pt")


def test_actor_delay_updates_the_critic_only():
    env = make_env(EnvConfig(max_steps=20), None, num_envs=4, seed=0)
    actor, critic = make_actor(ALGO, env), make_critic(ALGO, env)
    loss, updater = make_loss(actor, critic, 0.99, 0.005)
    batch = env.rollout(20, PriorPolicy(), break_when_any_done=False).reshape(-1)
    opt_a = torch.optim.Adam(loss.actor_network_params.flatten_keys().values(), lr=1e-2)
    opt_c = torch.optim.Adam(loss.value_network_params.flatten_keys().values(), lr=1e-2)
    actor_before = copy.deepcopy(list(loss.actor_network_params.flatten_keys().values()))
    critic_before = copy.deepcopy(list(loss.value_network_params.flatten_keys().values()))
    update(loss, updater, opt_a, opt_c, batch.clone(), None, 0.0, train_actor=False)
    actor_after = list(loss.actor_network_params.flatten_keys().values())
    critic_after = list(loss.value_network_params.flatten_keys().values())
    assert all(torch.equal(a, b) for a, b in zip(actor_before, actor_after, strict=True))
    assert any(not torch.equal(a, b) for a, b in zip(critic_before, critic_after, strict=True))


@pytest.mark.slow
@pytest.mark.parametrize("logger,pattern", [("tensorboard", "**/events.out.tfevents.*"), ("wandb", "**/offline-run-*")])
def test_torchrl_loggers_write_their_files(tmp_path, logger, pattern):
    out = run_module("uav_torchrl.train", "algo=ddpg", "episodes=1", *TINY, f"logger={logger}", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert list((tmp_path / "logs").glob(pattern)), sorted(str(p) for p in (tmp_path / "logs").rglob("*"))[:20]


@pytest.mark.slow
def test_multirun_sweep_with_the_joblib_launcher(tmp_path):
    import subprocess
    import sys

    cmd = [
        sys.executable,
        "-m",
        "uav_torchrl.train",
        "--multirun",
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
        f"hydra.sweep.dir={tmp_path}",
        "algo=ddpg",
        "episodes=1",
        "env.alpha=0.01,0.02",
        "progress=false",
        *TINY,
    ]
    out = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    for job, alpha in ((0, 0.01), (1, 0.02)):
        assert (tmp_path / str(job) / "episodes.csv").read_text().count("\n") == 2
        assert f"alpha: {alpha}" in (tmp_path / str(job) / ".hydra" / "config.yaml").read_text()


@pytest.mark.slow
@pytest.mark.parametrize(
    "launcher", [["hydra/launcher=submitit_local", "hydra.launcher.timeout_min=10"], ["hydra/launcher=ray"]]
)
def test_multirun_sweep_on_the_cluster_launchers_run_locally(tmp_path, launcher):
    """README's cluster commands, each launcher on this machine: submitit's local executor, a local Ray."""
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "uav_torchrl.train", "--multirun", *launcher, f"hydra.sweep.dir={tmp_path}"]
    cmd += ["algo=ddpg", "episodes=1", "env.alpha=0.01,0.02", "progress=false", *TINY]
    env = dict(os.environ, RAY_ADDRESS="", OMP_NUM_THREADS="1")  # a fresh local Ray instance, not a cluster
    out = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=600, env=env)
    assert out.returncode == 0, out.stderr[-3000:]
    for job, alpha in ((0, 0.01), (1, 0.02)):
        assert (tmp_path / str(job) / "episodes.csv").read_text().count("\n") == 2
        assert f"alpha: {alpha}" in (tmp_path / str(job) / ".hydra" / "config.yaml").read_text()


def test_bad_checkpoints_are_refused(tmp_path):
    from uav_torchrl.algos import load_checkpoint, save_checkpoint
    from uav_torchrl.algos.checkpoint import CHECKPOINT_FORMAT, CONFIG_SECTIONS, POLICY_KEYS, RESUME_KEYS

    good = tmp_path / "c.pt"
    config = {"algo": {"name": "ddpg"}, "env": {}, "state": {}, "predict": None}  # the schemas' defaults
    assert set(config) == set(CONFIG_SECTIONS)
    fields = {**dict.fromkeys(POLICY_KEYS + RESUME_KEYS), "config": config}
    save_checkpoint(good, {**fields, "format": CHECKPOINT_FORMAT, "algo": "ddpg", "rows": []})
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
    out = run_module("uav_torchrl.train", "algo=kbddpg", "episodes=2", *TINY, "env.alpha=0.02", cwd=train_dir)
    assert out.returncode == 0, out.stderr
    ckpt = train_dir / "checkpoint.pt"
    out = run_module(
        "uav_torchrl.evaluate",
        f"checkpoint={ckpt}",
        "episodes=4",
        "env.max_steps=40",
        "progress=false",
        "device=auto",
        cwd=eval_dir,
    )
    assert out.returncode == 0, out.stderr
    assert "policy=checkpoint" in out.stdout and (eval_dir / "metrics.json").exists()
    flown = json.loads((eval_dir / "metrics.json").read_text())["config"]["env"]
    assert flown["alpha"] == 0.02 and flown["max_steps"] == 40  # as trained, but for what the command sets


def test_an_evaluation_flies_the_checkpoints_env_unless_told_otherwise():
    from uav_torchrl.evaluate import env_as_trained

    trained = {"size": 60, "alpha": 0.02, "shield_horizon": 2}
    paper = dataclasses.asdict(EnvConfig())  # env=paper
    assert (env_as_trained(trained, paper, []).size, env_as_trained(trained, paper, []).alpha) == (60, 0.02)
    told = env_as_trained(trained, {**paper, "size": 80}, ["env.size=80", "episodes=4"])
    assert (told.size, told.alpha, told.shield_horizon) == (80, 0.02, 2)
    assert env_as_trained(trained, paper, ["env=paper"]).size == 125  # another env option named: fly that one


def test_evaluate_names_a_bad_checkpoint(tmp_path):
    from uav_torchrl.evaluate import evaluate_policy

    (tmp_path / "x.pt").write_text("not a checkpoint")
    with pytest.raises(ValueError, match="checkpoint=.*corrupt"):
        evaluate_policy("prior", EnvConfig(), episodes=2, checkpoint=str(tmp_path / "x.pt"))


@pytest.mark.slow
@pytest.mark.parametrize("overrides,episodes", [(["env.max_steps=20", "frames_per_batch=50"], 1), (["num_envs=4"], 2)])
def test_episodes_n_logs_exactly_n(tmp_path, overrides, episodes):
    args = ["algo=ddpg", f"episodes={episodes}", *TINY, *overrides, "final_eval_episodes=0", "eval_every=0"]
    out = run_module("uav_torchrl.train", *args, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    rows = (tmp_path / "episodes.csv").read_text().splitlines()[1:]
    assert [r.split(",")[0] for r in rows] == [str(i + 1) for i in range(episodes)]


@pytest.mark.parametrize("filled", [0, 7, 13])
def test_checkpointed_buffer_holds_only_its_filled_part_and_resumes_exactly(filled):
    from tensordict import TensorDict
    from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

    from uav_torchrl.algos.checkpoint import buffer_state, load_buffer_state

    def fresh():
        return TensorDictReplayBuffer(storage=LazyTensorStorage(10), batch_size=4)

    first = fresh()
    if filled:
        first.extend(TensorDict({"a": torch.arange(float(filled))}, [filled]))
    state = buffer_state(first)
    assert (state["data"] is None) if filled == 0 else len(state["data"]) == min(filled, 10)
    second = fresh()
    load_buffer_state(second, state)
    more = TensorDict({"a": torch.tensor([100.0, 101.0])}, [2])
    first.extend(more.clone())
    second.extend(more.clone())  # the cursor was restored: the new frames land in the same slots
    assert torch.equal(first[: len(first)]["a"], second[: len(second)]["a"])


def test_stale_temp_files_are_removed_and_results_are_strict_json(tmp_path):
    import json

    import numpy as np

    from uav_torchrl.files import remove_stale_temps, write_json

    (tmp_path / "checkpoint.pt.tmp").write_bytes(b"")
    (tmp_path / "keep.pt").write_bytes(b"x")
    assert [p.name for p in remove_stale_temps(tmp_path)] == ["checkpoint.pt.tmp"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.pt"]
    write_json(tmp_path / "m.json", {"a": float("nan"), "b": [np.float32("nan"), torch.tensor(2.0)], "c": 1})
    text = (tmp_path / "m.json").read_text()
    assert "NaN" not in text and json.loads(text) == {"a": None, "b": [None, 2.0], "c": 1}


@pytest.mark.parametrize("enabled", [True, False])
def test_flush_denormal_holds_while_training_and_is_restored(tmp_path, monkeypatch, enabled):
    """flush_denormal=true: float32 denormals read 0 inside train() (FTZ/DAZ; decaying Adam moments were ~5x
    slower as denormals); the thread's previous setting is back afterwards, whatever it was."""
    import uav_torchrl.train as train_mod

    seen = []
    monkeypatch.setattr(train_mod, "_train", lambda cfg, out: seen.append(train_mod.flush_denormals_on()) or [])
    tiny = torch.tensor(1e-40, dtype=torch.float32)
    assert float(tiny) != 0.0 and not train_mod.flush_denormals_on()  # a denormal survives outside
    train_mod.train(OmegaConf.create({"flush_denormal": enabled}), tmp_path)
    assert seen == [enabled]
    assert not train_mod.flush_denormals_on() and float(tiny * 1.0) != 0.0
    with train_mod.flush_denormals(True):  # nested: the outer setting comes back
        with train_mod.flush_denormals(False):
            assert not train_mod.flush_denormals_on()
        assert train_mod.flush_denormals_on() and float(tiny * 1.0) == 0.0
    assert not train_mod.flush_denormals_on()
