"""docs/data/: the training runs kept behind this record's figures are whole and belong together (the logs a
figure reads, the folder's name, and the exported agent's own config and log all agree)."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import pytest
from omegaconf import OmegaConf

DATA = Path(__file__).resolve().parent.parent / "docs" / "data"
RUNS = sorted(p.parent for p in DATA.glob("*/*/resolved_config.yaml"))
NAME = re.compile(r"^(?:(?P<algo>[a-z_]+)|alpha(?P<alpha>[0-9.]+))_seed(?P<seed>\d+)$")


def test_docs_data_holds_runs():
    assert len(RUNS) >= 2 and (DATA / "README.md").is_file()


@pytest.mark.parametrize("run", RUNS, ids=[f"{p.parent.name}/{p.name}" for p in RUNS])
def test_a_kept_run_is_whole_and_named_by_its_config(run):
    from uav_torchrl.experiments.fig11_12_training import read_run

    cfg = OmegaConf.load(run / "resolved_config.yaml")
    algo, seed, metrics = read_run(run)  # what Figure 11/12 reads
    match = NAME.match(run.name)
    assert match, f"{run.name}: expected ALGO_seedS or alphaA_seedS"
    assert int(match["seed"]) == seed
    if match["algo"]:
        assert match["algo"] == algo
    else:
        assert float(match["alpha"]) == pytest.approx(float(cfg.env.alpha)) and algo == "kbddpg"
    assert len(metrics["reward"]) == int(cfg.episodes)  # a finished run, not a piece of one
    with open(run / "eval.csv") as f:
        evals = list(csv.DictReader(f))
    every, worlds = int(cfg.eval_every), int(cfg.num_envs)
    if every:  # one evaluation per eval_every episodes: at it (one world), or after the batch it ended in (PPO)
        at = [int(r["episode"]) for r in evals]
        due = list(range(every, int(cfg.episodes) + 1, every))
        assert len(at) == len(due) and all(d <= a < d + worlds for a, d in zip(at, due, strict=True)), at


@pytest.mark.parametrize(
    "policy", sorted(DATA.glob("*/*/policy.pt")), ids=lambda p: f"{p.parent.parent.name}/{p.parent.name}"
)
def test_a_kept_policy_is_the_runs_own_export(policy):
    from uav_torchrl.algos import load_checkpoint

    state = load_checkpoint(policy, None, key="checkpoint")
    cfg = OmegaConf.to_container(OmegaConf.load(policy.parent / "resolved_config.yaml"), resolve=True)
    assert state["policy_only"] and state.get("buffer") is None
    for section in ("algo", "env", "state", "predict"):
        assert state["config"][section] == cfg[section], section
    with open(policy.parent / "episodes.csv") as f:
        rewards = [float(r["reward"]) for r in csv.DictReader(f)]
    assert [float(r["reward"]) for r in state["rows"]] == pytest.approx(rewards)


def _listed_runs() -> dict[str, list[str]]:
    """The table of runs in docs/data/README.md: run folder -> its cells."""
    rows = {}
    for line in (DATA / "README.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("| `") and len(cells) == 4:
            rows[cells[0].strip("`")] = cells
    return rows


def test_the_readme_lists_every_kept_run_with_its_own_numbers():
    import json

    listed = _listed_runs()
    assert sorted(listed) == sorted(f"{p.parent.name}/{p.name}" for p in RUNS)
    for name, (_, _, wall, tracking) in listed.items():
        timing = json.loads((DATA / name / "timing.json").read_text())
        track = json.loads((DATA / name / "before_after.json").read_text())["tracking_steps"]
        assert wall == f"{timing['wall_s']:,.0f}", name
        assert tracking == f"{track['start']['mean']:.1f} -> {track['trained']['mean']:.1f}", name
