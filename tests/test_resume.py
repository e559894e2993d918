"""Exact resume: a run stopped at any checkpoint and resumed gives the uninterrupted run's per-episode log and final
weights, whether episodes end mid-batch, in collisions, or in several worlds at once (checkpoints are written
between collection batches with every world's state, the collector's carried observation and the RNG streams)."""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import pytest
import torch

#: small runs with updates from the second episode on (kbddpg, the GP predictor and its refits included)
BASE = {
    "episodes": 5,
    "seed": 3,
    "warmup_frames": 32,
    "batch_size": 16,
    "checkpoint_every": 1,
    "eval_every": 2,
    "eval_episodes": 2,
    "final_eval_episodes": 0,
    "progress": False,
    "logger": "none",
    "predict.refit_every": 1,
}
CASES = {
    # 40-step episodes and the default 50 frames per batch: every other episode ends mid-batch
    "mid_batch": {"env.max_steps": 40},
    # a cluttered small map, no safety filter and an untrained DDPG actor: episodes end early in collisions
    "collisions": {
        "algo": "ddpg",
        "env.size": 60,
        "env.num_obstacles": 4,
        "env.obstacle_radius": "[4.0,6.0]",
        "env.shield_horizon": 0,
        "env.max_steps": 60,
        "frames_per_batch": 8,
    },
    # four worlds stepped together, their episodes ending at different steps
    "num_envs_4": {"num_envs": 4, "episodes": 10, "env.max_steps": 30, "env.shield_horizon": 0, "frames_per_batch": 20},
}


def case_args(case: str, **over) -> list[str]:
    return [f"{k}={v}" for k, v in {**BASE, **CASES[case], **over}.items()]


def case_cfg(case: str, **over):
    """The training config ``python -m uav_torchrl.train <case's overrides>`` composes."""
    from hydra import compose, initialize_config_dir

    conf = Path(__file__).resolve().parent.parent / "conf"
    with initialize_config_dir(config_dir=str(conf), version_base=None):
        return compose(config_name="train", overrides=case_args(case, **over))


def log_rows(folder: Path) -> list[dict[str, str]]:
    """episodes.csv without the wall-clock speed column (the only one that may differ)."""
    with open(folder / "episodes.csv") as f:
        return [{k: v for k, v in row.items() if k != "env_steps_per_s"} for row in csv.DictReader(f)]


def same_weights(a: Path, b: Path, atol: float = 0.0) -> bool:
    """Whether two saved state dicts hold the same tensors (bit for bit, or within ``atol``)."""
    wa, wb = torch.load(a, weights_only=True), torch.load(b, weights_only=True)
    return wa.keys() == wb.keys() and all(torch.allclose(wa[k], wb[k], rtol=0.0, atol=atol) for k in wa)


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_resume_from_every_checkpoint_equals_the_uninterrupted_run(tmp_path, monkeypatch, case):
    import uav_torchrl.train as train_module
    import uav_torchrl.training.resume as resume_module
    from uav_torchrl.algos import load_checkpoint

    saved: list[Path] = []
    write = resume_module.save_checkpoint

    def keep_every_checkpoint(path, state):
        write(path, state)
        saved.append(path.with_name(f"kept_{len(saved)}.pt"))
        shutil.copy(path, saved[-1])

    monkeypatch.setattr(resume_module, "save_checkpoint", keep_every_checkpoint)
    whole = tmp_path / "whole"
    train_module.train(case_cfg(case), whole)
    monkeypatch.setattr(resume_module, "save_checkpoint", write)
    expected, episodes = log_rows(whole), {**BASE, **CASES[case]}["episodes"]
    assert len(expected) == episodes
    if case == "collisions":
        assert any(float(r["collision"]) == 1.0 for r in expected)
    if case == "mid_batch":
        assert any(float(r["length"]) == 40 for r in expected)
    intermediate = [p for p in saved if len(load_checkpoint(p, None)["rows"]) < episodes]
    assert len(intermediate) >= 2
    for i, ckpt in enumerate(intermediate):
        folder = tmp_path / f"resumed_{i}"
        train_module.train(case_cfg(case, resume=str(ckpt)), folder)
        assert log_rows(folder) == expected, f"resumed from {ckpt.name}"
        assert same_weights(folder / "actor.pt", whole / "actor.pt")
        assert same_weights(folder / "critic.pt", whole / "critic.pt")


@pytest.mark.slow
def test_sigkill_then_resume_equals_the_uninterrupted_run(tmp_path):
    """A four-world run (episodes ending mid-batch and in collisions) is killed (SIGKILL) once its first checkpoint
    is on disk; resumed from that checkpoint, it gives the log of a run never killed, and its weights to 1e-6. The
    part before the kill ran in another process, and two processes can differ in the last bit of a gradient (about
    one run in five: the KAN actor's float reductions depend on where the allocator puts the tensors), which leaves
    a weight one ulp apart; resumed and uninterrupted runs are run here, in one process, so that difference has only
    the few updates before the kill to arise in. Resumed in one process the weights are bit-identical (above)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    from uav_torchrl.algos import load_checkpoint
    from uav_torchrl.train import train

    episodes = 10
    args = case_args("num_envs_4", episodes=episodes, eval_every=4)
    first = tmp_path / "first"
    cmd = [sys.executable, "-m", "uav_torchrl.train", *args, f"hydra.run.dir={first}"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=dict(os.environ))
    ckpt, deadline = first / "checkpoint.pt", time.time() + 300
    try:
        while time.time() < deadline and proc.poll() is None and not ckpt.exists():
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait()
    done = len(load_checkpoint(ckpt, None)["rows"])  # intact after the kill
    assert 1 <= done < episodes
    train(case_cfg("num_envs_4", episodes=episodes, eval_every=4), tmp_path / "whole")
    train(case_cfg("num_envs_4", episodes=episodes, eval_every=4, resume=str(ckpt)), tmp_path / "second")
    assert log_rows(tmp_path / "second") == log_rows(tmp_path / "whole")
    assert same_weights(tmp_path / "second" / "actor.pt", tmp_path / "whole" / "actor.pt", atol=1e-6)
    final = load_checkpoint(tmp_path / "second" / "checkpoint.pt", None)
    assert len(final["rows"]) == episodes and final["gp_data"]["w"] == 20 and "x" in final["predictor"]
