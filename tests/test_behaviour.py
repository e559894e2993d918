"""The package's behaviour is held to a recorded fixture (tests/fixtures/behaviour/README.md): the fixed suite's
per-world results of the prior, the coverage planner and the kept default agent, in the default and the paper
set-up, and the per-episode logs of two short training runs with updates. Recorded and re-run with one torch thread
and MKL's reproducible mode (``conftest.REPRODUCIBLE``), without which one run in a few differs in the seventh digit
of a loss; the evaluations must match exactly, the training logs to a relative 1e-4 (far below any printed digit)."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest
from conftest import REPRODUCIBLE, run_module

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


def flat(value: object, prefix: str = "") -> dict[str, float]:
    """A JSON result as {dotted path: number} (null as NaN)."""
    if isinstance(value, dict):
        return {k: v for key, item in value.items() for k, v in flat(item, f"{prefix}{key}.").items()}
    return {prefix.rstrip("."): math.nan if value is None else float(value)}


def close(expected: dict[str, float]) -> object:
    """``expected`` as pytest.approx: relative 1e-4, NaN equal to NaN."""
    return pytest.approx(expected, rel=1e-4, abs=1e-9, nan_ok=True)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(EVALUATIONS))
def test_fixed_suite_results_are_as_recorded(tmp_path, name):
    out = run_module("uav_torchrl.evaluate", *EVALUATIONS[name], "pictures=0", cwd=tmp_path, env=REPRODUCIBLE)
    assert out.returncode == 0, out.stderr[-3000:]
    assert rows(tmp_path / "episodes.csv") == rows(FIXTURE / name / "episodes.csv")
    metrics = json.loads((tmp_path / "metrics.json").read_text())["metrics"]
    assert metrics == json.loads((FIXTURE / name / "metrics.json").read_text())["metrics"]


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(TRAININGS))
def test_short_training_logs_are_as_recorded(tmp_path, name):
    out = run_module("uav_torchrl.train", *TRAININGS[name], "progress=false", cwd=tmp_path, env=REPRODUCIBLE)
    assert out.returncode == 0, out.stderr[-3000:]
    for log in ("episodes.csv", "eval.csv"):
        got, recorded = numbers(tmp_path / log), numbers(FIXTURE / name / log)
        assert len(got) == len(recorded), log
        for a, b in zip(got, recorded, strict=True):
            assert a == close(b), log
    recorded = json.loads((FIXTURE / name / "before_after.json").read_text())
    got = json.loads((tmp_path / "before_after.json").read_text())
    assert got.pop("verdict")["text"] == recorded.pop("verdict")["text"]
    assert flat(got) == close(flat(recorded))
