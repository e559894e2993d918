"""The learning study's table: ``python -m uav_torchrl.experiments.learning_study study_dir=DIR``.

``DIR`` holds one ``train --multirun`` folder per candidate (``DIR/<candidate>/<job>/``), each job
ending with ``before_after.json`` (the starting and the trained actor on the same fixed suite). Per
candidate: the seeds, episodes, and per metric the mean over seeds of the trained actor, of the
start, and of the per-seed paired difference (trained - start) with a Student-t 95% interval over
seeds. Writes ``study.md`` and ``study.json`` into ``DIR`` and prints the table.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import torch
import yaml

from uav_torchrl.cli import key_value_args
from uav_torchrl.files import atomic_write, strict_json
from uav_torchrl.stats import t_ci

METRICS = ("tracking_steps", "search_success", "coverage", "collision")


def read_candidate(folder: Path) -> dict[str, Any] | None:
    """The jobs of one candidate sweep folder (None if none has finished)."""
    jobs = []
    for job in sorted(p for p in folder.iterdir() if p.is_dir() and (p / "before_after.json").exists()):
        result = json.loads((job / "before_after.json").read_text())
        cfg = yaml.safe_load((job / ".hydra" / "config.yaml").read_text())
        overrides = yaml.safe_load((job / ".hydra" / "overrides.yaml").read_text())
        evals = {}
        if (job / "eval.csv").exists():  # periodic evaluations during training (16 suite worlds each)
            with open(job / "eval.csv") as f:
                evals = {int(r["episode"]): float(r["tracking_steps"]) for r in csv.DictReader(f)}
        jobs.append(
            {"seed": cfg["seed"], "episodes": cfg["episodes"], "result": result, "overrides": overrides, "evals": evals}
        )
    if not jobs:
        return None
    common = [o for o in jobs[0]["overrides"] if all(o in j["overrides"] for j in jobs) and not o.startswith("seed=")]
    row: dict[str, Any] = {
        "candidate": folder.name,
        "overrides": common,
        "seeds": [j["seed"] for j in jobs],
        "episodes": sorted({j["episodes"] for j in jobs}),
        "suite_episodes": jobs[0]["result"]["tracking_steps"]["trained"]["n"],
    }
    for k in METRICS:
        row[k] = {
            part: t_ci(torch.tensor([float(j["result"][k][part]["mean"]) for j in jobs]))
            for part in ("start", "trained", "difference")
        }
    row["helped"] = sum(bool(j["result"]["verdict"]["helped"]) for j in jobs)
    points = sorted(set.intersection(*(set(j["evals"]) for j in jobs)))
    row["eval_tracking"] = {e: t_ci(torch.tensor([j["evals"][e] for j in jobs])) for e in points}
    return row


def _fmt(s: dict[str, float], digits: int = 1) -> str:
    if math.isnan(s["ci_low"]):
        return f"{s['mean']:.{digits}f}"
    return f"{s['mean']:.{digits}f} [{s['ci_low']:.{digits}f}, {s['ci_high']:.{digits}f}]"


def table(rows: list[dict[str, Any]]) -> str:
    """Markdown table of the candidates (means over seeds, 95% t-intervals over seeds)."""
    head = (
        "| candidate | overrides | seeds | episodes | tracking trained | tracking start | tracking diff |"
        " success trained | collision trained | coverage trained | seeds helped |"
    )
    lines = [head, "|" + "---|" * 11]
    for r in rows:
        lines.append(
            f"| {r['candidate']} | `{' '.join(r['overrides'])}` | {len(r['seeds'])}"
            f" | {','.join(map(str, r['episodes']))}"
            f" | {_fmt(r['tracking_steps']['trained'])} | {_fmt(r['tracking_steps']['start'])}"
            f" | {_fmt(r['tracking_steps']['difference'])} | {_fmt(r['search_success']['trained'], 2)}"
            f" | {_fmt(r['collision']['trained'], 2)} | {_fmt(r['coverage']['trained'], 2)}"
            f" | {r['helped']}/{len(r['seeds'])} |"
        )
    return "\n".join(lines)


def eval_table(rows: list[dict[str, Any]]) -> str:
    """Markdown table of the periodic evaluations' tracking steps (mean over seeds, 95% t-interval)."""
    points = sorted({e for r in rows for e in r["eval_tracking"]})
    lines = ["| candidate | " + " | ".join(f"episode {e}" for e in points) + " |", "|---|" + "---|" * len(points)]
    for r in rows:
        cells = [_fmt(r["eval_tracking"][e]) if e in r["eval_tracking"] else "-" for e in points]
        lines.append(f"| {r['candidate']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def study(study_dir: Path) -> list[dict[str, Any]]:
    """Read every candidate folder of ``study_dir``, write ``study.md`` / ``study.json``; the rows."""
    if not study_dir.is_dir():
        raise ValueError(f"study_dir={str(study_dir)!r}: not a folder")
    rows = [r for r in (read_candidate(p) for p in sorted(study_dir.iterdir()) if p.is_dir()) if r is not None]
    if not rows:
        raise ValueError(f"study_dir={str(study_dir)!r}: no finished candidate (no */*/before_after.json)")
    shared = set.intersection(*(set(r["overrides"]) for r in rows)) if len(rows) > 1 else set()
    for r in rows:  # the study's common settings are stated once, above the table
        r["overrides"] = [o for o in r["overrides"] if o not in shared] or ["(none)"]
        r["shared_overrides"] = sorted(shared)
    head = f"Shared overrides: `{' '.join(rows[0]['shared_overrides'])}`\n\n" if rows[0]["shared_overrides"] else ""
    evals = "\n\nTracking steps at the periodic evaluations (16 suite worlds each):\n\n" + eval_table(rows)
    atomic_write(study_dir / "study.md", head + table(rows) + evals + "\n")
    atomic_write(study_dir / "study.json", json.dumps(strict_json(rows), indent=2, allow_nan=False))
    return rows


def main(argv: list[str] | None = None) -> None:
    """Print the study table of ``study_dir=DIR``; a usage line on any other argument."""
    args = key_value_args(argv, ["study_dir"], usage="python -m uav_torchrl.experiments.learning_study study_dir=DIR")
    rows = study(Path(args["study_dir"]))
    print("shared overrides: " + " ".join(rows[0]["shared_overrides"]))
    print(table(rows))


if __name__ == "__main__":
    main()
