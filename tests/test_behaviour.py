"""The package's behaviour is held to a recorded fixture (tests/fixtures/behaviour/README.md): the fixed suite's
per-world results of the prior, the coverage planner and the kept default agent, in the default and the paper
set-up, and the per-episode logs of two short training runs with updates.

The evaluations must match exactly. Two processes running one training command on one thread can differ in the last
bit of a gradient (about one run in five here: the KAN actor's backward, whose float reductions depend on where the
allocator puts the tensors); the difference stays in the seventh digit of the losses for the first episodes and can
then flip a chaotic episode's outcome. So the training logs are compared to a relative 1e-4, far below any printed
digit, over the first three episodes (two of them with updates), and the fourth and the end-of-run comparison are
not compared."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from conftest import run_module

FIXTURE = Path(__file__).resolve().parent / "fixtures" / "behaviour"
ROOT = Path(__file__).resolve().parent.parent
EVALUATIONS = {
    "eval_prior_default": ["policy=prior"],
    "eval_cpp_default": ["policy=cpp"],
    "eval_prior_paper": ["policy=prior", "env=paper"],
    "eval_cpp_paper": ["policy=cpp", "env=paper"],
    "eval_agent_default": [f"checkpoint={ROOT / 'docs/data/default/kbddpg_seed0/policy.pt'}"],
}
SHORT_TRAINING = ["seed=5", "episodes=4", "env.max_steps=150", "warmup_frames=150", "algo.actor_delay_frames=0"]
TRAININGS = {
    "train_default": SHORT_TRAINING,
    "train_paper": ["preset=paper", *SHORT_TRAINING],
}
#: wall-clock columns: the only ones allowed to differ
TIMING = {"env_steps_per_s"}


def rows(path: Path) -> list[dict[str, str]]:
    with open(path) as f:
        return [{k: v for k, v in row.items() if k not in TIMING} for row in csv.DictReader(f)]


def numbers(path: Path) -> list[dict[str, float]]:
    return [{k: float(v) for k, v in row.items()} for row in rows(path)]


def close(expected: dict[str, float]) -> object:
    """``expected`` as pytest.approx: relative 1e-4, NaN equal to NaN."""
    return pytest.approx(expected, rel=1e-4, abs=1e-9, nan_ok=True)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(EVALUATIONS))
def test_fixed_suite_results_are_as_recorded(tmp_path, name):
    out = run_module("uav_torchrl.evaluate", *EVALUATIONS[name], "pictures=0", cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    assert rows(tmp_path / "episodes.csv") == rows(FIXTURE / name / "episodes.csv")
    metrics = json.loads((tmp_path / "metrics.json").read_text())["metrics"]
    assert metrics == json.loads((FIXTURE / name / "metrics.json").read_text())["metrics"]


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(TRAININGS))
def test_short_training_logs_are_as_recorded(tmp_path, name):
    out = run_module("uav_torchrl.train", *TRAININGS[name], "progress=false", cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-3000:]
    got, recorded = numbers(tmp_path / "episodes.csv"), numbers(FIXTURE / name / "episodes.csv")
    assert len(got) == len(recorded) == 4
    for a, b in zip(got[:3], recorded[:3], strict=True):
        assert a == close(b)
