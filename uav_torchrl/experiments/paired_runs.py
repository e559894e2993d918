"""Two arms of trained agents compared world by world: ``python -m uav_torchrl.experiments.paired_runs a=DIR,..
b=DIR,.. [out=FILE]``.

Each DIR is an ``uav_torchrl.evaluate`` output folder (``metrics.json``, ``episodes.csv``); ``a`` and ``b`` list
one folder per training seed, in the same order (seed i of arm a beside seed i of arm b). A pair must share the
suite (``suite_seed``, ``episodes``), so world j is the same map, start and target path on both sides. Per pair:
each side's mean and the per-world difference b - a with its 95% interval over worlds; over the pairs: each
arm's mean over seeds and the mean per-seed difference with a Student-t 95% interval over seeds (the issue's
"5 training seeds, t-interval over seeds"). Prints a markdown table, writes ``out`` as JSON if given.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import torch

from uav_torchrl.cli import key_value_args
from uav_torchrl.files import atomic_write, strict_json
from uav_torchrl.stats import mean_ci, t_ci

METRICS = ("tracking_steps", "search_success", "coverage", "collision")
SUITE_KEYS = ("suite_seed", "episodes")


def read_eval(folder: Path) -> tuple[dict[str, Any], dict[str, torch.Tensor]]:
    """The suite keys and the per-episode metrics of one evaluation folder."""
    meta, rows = folder / "metrics.json", folder / "episodes.csv"
    if not meta.is_file() or not rows.is_file():
        raise ValueError(f"{str(folder)!r}: not an evaluate output folder (needs metrics.json and episodes.csv)")
    config = json.loads(meta.read_text())["config"]
    with open(rows) as f:
        table = list(csv.DictReader(f))
    missing = [k for k in METRICS if not table or k not in table[0]]
    if missing:
        raise ValueError(f"{str(rows)!r}: no column {missing[0]!r}")
    data = {k: torch.tensor([float(r[k]) for r in table], dtype=torch.float64) for k in METRICS}
    return {k: config.get(k) for k in SUITE_KEYS}, data


def compare(a: list[Path], b: list[Path]) -> dict[str, Any]:
    """Per pair and over pairs (see the module docstring)."""
    if not a or len(a) != len(b):
        raise ValueError(f"a, b: need the same number of folders, one per seed (got {len(a)} and {len(b)})")
    pairs = []
    for fa, fb in zip(a, b, strict=True):
        (sa, da), (sb, db) = read_eval(fa), read_eval(fb)
        if sa != sb:
            raise ValueError(f"{str(fa)!r} and {str(fb)!r}: different suites ({sa} against {sb})")
        pairs.append(
            {
                "a": str(fa),
                "b": str(fb),
                "suite": sa,
                **{k: {"a": mean_ci(da[k]), "b": mean_ci(db[k]), "b_minus_a": mean_ci(db[k] - da[k])} for k in METRICS},
            }
        )
    over = {
        k: {side: t_ci(torch.tensor([p[k][side]["mean"] for p in pairs])) for side in ("a", "b", "b_minus_a")}
        for k in METRICS
    }
    return {"pairs": pairs, "over_seeds": over}


def _fmt(s: dict[str, float], digits: int) -> str:
    if math.isnan(s["ci_low"]):
        return f"{s['mean']:+.{digits}f}"
    return f"{s['mean']:+.{digits}f} [{s['ci_low']:+.{digits}f}, {s['ci_high']:+.{digits}f}]"


DIGITS = {"tracking_steps": 1, "search_success": 3, "coverage": 3, "collision": 3}


def _cells(row: dict[str, Any]) -> str:
    """``a / b / b - a [interval]`` per metric, as markdown cells."""
    cells = []
    for k in METRICS:
        d = DIGITS[k]
        cells.append(f"{row[k]['a']['mean']:.{d}f} / {row[k]['b']['mean']:.{d}f} / {_fmt(row[k]['b_minus_a'], d)}")
    return " | ".join(cells)


def table(result: dict[str, Any]) -> str:
    """Markdown: one row per pair (means, paired difference over worlds), then the over-seeds row."""
    lines = ["| pair | " + " | ".join(f"{k} a / b / b - a" for k in METRICS) + " |", "|---|" + "---|" * len(METRICS)]
    lines += [f"| {i} | {_cells(p)} |" for i, p in enumerate(result["pairs"])]
    lines.append(f"| over {len(result['pairs'])} seeds (t) | {_cells(result['over_seeds'])} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Command-line entry point (see the module docstring)."""
    usage = "python -m uav_torchrl.experiments.paired_runs a=DIR,.. b=DIR,.. [out=FILE]"
    args = key_value_args(argv, ("a", "b"), ("out",), usage)
    result = compare([Path(p) for p in args["a"].split(",")], [Path(p) for p in args["b"].split(",")])
    if "out" in args:
        atomic_write(Path(args["out"]), json.dumps(strict_json(result), indent=2, allow_nan=False))
    print(table(result))
    return result


if __name__ == "__main__":
    main()
