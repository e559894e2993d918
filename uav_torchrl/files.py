"""Atomic result files (temp file + rename: a crash never leaves a half-written result) and
matplotlib on the Agg backend; shared by training, evaluation, pictures and the experiments."""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import torch


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temp file in the same folder and a rename; the file gets the
    usual mode (0666 less the umask), not the 0600 of ``mkstemp``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    with os.fdopen(fd, "w", newline="") as f:
        f.write(text)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    os.replace(tmp, path)


def atomic_torch_save(obj: Any, path: Path) -> None:
    """``torch.save`` via ``<path>.tmp`` and a rename (checkpoints, networks); a failed write removes its
    temp file (a killed process leaves it: :func:`remove_stale_temps` clears it on the next run)."""
    tmp = path.with_name(path.name + ".tmp")
    try:
        torch.save(obj, tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def remove_stale_temps(folder: Path) -> list[Path]:
    """Delete the temp files (``*.tmp``, ``*.tmp.png``) a killed writer left in ``folder``; returns them."""
    stale = [p for p in folder.glob("*.tmp*") if p.is_file()] if folder.is_dir() else []
    for p in stale:
        p.unlink(missing_ok=True)
    return stale


def write_json(path: Path, obj: Any) -> None:
    """Strict JSON (NaN -> null, numpy/torch scalars -> numbers), written atomically."""
    atomic_write(path, json.dumps(strict_json(obj), indent=2, allow_nan=False))


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig: Any, path: Path, dpi: float | str = 110) -> Path:
    """Save a matplotlib figure atomically (``dpi="figure"``: the figure's own) and close it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.png")
    fig.savefig(tmp, dpi=dpi)
    pyplot().close(fig)
    os.replace(tmp, path)
    return path


def strict_json(value: Any) -> Any:
    """``value`` with every NaN float replaced by None, recursively (strict JSON has no NaN); numpy and
    0-d torch scalars become Python numbers first."""
    if hasattr(value, "item") and getattr(value, "ndim", 0) == 0 and not isinstance(value, str | bytes):
        value = value.item()
    if isinstance(value, dict):
        return {k: strict_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict_json(v) for v in value]
    if isinstance(value, float) and math.isnan(value):
        return None
    return value
