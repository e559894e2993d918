"""No silent loss: a run folder that holds files is never overwritten, a refused command writes nothing (not even
Hydra's record), and unknown keys are refused by every entry point (uav_torchrl.run_folder, conf/run_folder.yaml)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from conftest import run_module
from omegaconf import OmegaConf, open_dict

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_bad_inputs import RUN_BAD, _good, _validator  # noqa: E402

TINY = ["algo=ddpg", "episodes=1", "env.max_steps=20", "warmup_frames=16", "batch_size=8", "frames_per_batch=10"]
TINY += ["eval_every=0", "final_eval_episodes=0", "progress=false"]


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.slow
def test_a_second_run_into_a_used_folder_is_refused_and_the_first_is_untouched(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    first = run_module("uav_torchrl.train", *TINY, cwd=run)
    assert first.returncode == 0
    assert "checkpoint.pt" in first.stdout and "before_after.json" not in first.stdout  # final_eval_episodes=0
    before = snapshot(run)
    assert {"checkpoint.pt", "episodes.csv", ".hydra/config.yaml", ".hydra/overrides.yaml"} <= set(before)
    for module, args in (("uav_torchrl.train", [*TINY, "seed=1"]), ("uav_torchrl.evaluate", ["episodes=1"])):
        out = run_module(module, *args, cwd=run)
        assert out.returncode != 0
        assert f"hydra.run.dir='{run}': holds a run already" in out.stderr, out.stderr[-2000:]
        assert snapshot(run) == before, module
    out = run_module("uav_torchrl.train", *TINY, "seed=1", cwd=run)
    assert f"resume={run}/checkpoint.pt" in out.stderr and "overwrite=true" in out.stderr
    # a refused bad value leaves the folder's .hydra/ as it was too
    assert run_module("uav_torchrl.train", *TINY, "episodes=0", f"resume={run / 'checkpoint.pt'}", cwd=run).returncode
    assert snapshot(run) == before
    # continuing the folder's own checkpoint is allowed, and so is an explicit overwrite
    out = run_module("uav_torchrl.train", *TINY, "episodes=2", f"resume={run / 'checkpoint.pt'}", cwd=run)
    assert out.returncode == 0, out.stderr[-2000:]
    assert len((run / "episodes.csv").read_text().splitlines()) == 3
    assert run_module("uav_torchrl.train", *TINY, "seed=1", "overwrite=true", cwd=run).returncode == 0
    assert len((run / "episodes.csv").read_text().splitlines()) == 2


@pytest.mark.slow
def test_an_experiment_into_a_used_folder_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("keep me")
    out = run_module("uav_torchrl.experiments.fig9_targets", cwd=tmp_path)
    assert out.returncode != 0 and "holds a run already" in out.stderr
    assert snapshot(tmp_path) == {"notes.txt": b"keep me"}


@pytest.mark.slow
def test_a_reused_sweep_folder_is_refused(tmp_path):
    import os
    import subprocess

    sweep = tmp_path / "sweep"
    sweep.mkdir()
    (sweep / "0").mkdir()
    cmd = [sys.executable, "-m", "uav_torchrl.evaluate", "--multirun", "episodes=1,2", f"hydra.sweep.dir={sweep}"]
    out = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=300, env=dict(os.environ))
    assert out.returncode != 0 and f"hydra.sweep.dir='{sweep}': holds a run already" in out.stderr
    assert [p.name for p in sweep.iterdir()] == ["0"]


@pytest.mark.slow
def test_an_unwritable_run_folder_is_named(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    out = run_module("uav_torchrl.evaluate", "episodes=1", cwd=tmp_path, run_dir=blocker / "run")
    assert out.returncode != 0
    assert f"hydra.run.dir='{blocker / 'run'}': cannot create the run folder" in out.stderr, out.stderr[-2000:]
    assert "Unable to configure handler" not in out.stderr


@pytest.mark.slow
@pytest.mark.parametrize(
    "module,override",
    [
        ("uav_torchrl.train", "+checkpoint_evry=1"),
        ("uav_torchrl.train", "+foo=1"),
        ("uav_torchrl.evaluate", "+foo=1"),
        ("uav_torchrl.experiments.fig7_alpha", "++foo=1"),
    ],
)
def test_an_unknown_top_level_key_is_refused_on_the_command_line(tmp_path, module, override):
    out = run_module(module, override, cwd=tmp_path)
    key = override.lstrip("+").split("=")[0]
    assert out.returncode != 0 and f"{key}=1: unknown key" in out.stderr, out.stderr[-2000:]
    assert not list(tmp_path.iterdir())  # refused before Hydra writes anything


@pytest.mark.parametrize("entry", sorted(RUN_BAD))
def test_every_entry_point_refuses_an_unknown_top_level_key(entry):
    cfg = _good(entry)
    with open_dict(cfg):
        OmegaConf.update(cfg, "foo", 1, force_add=True)
    with pytest.raises(ValueError, match=r"^foo=1: unknown key"):
        _validator(entry)(cfg)
