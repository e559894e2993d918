"""A training checkpoint reduced to its trained agent: ``python -m uav_torchrl.export_policy checkpoint=SRC out=DST``.

The export keeps the actor (and its weight average), the GP predictor, the run's config and logs, and drops what
only resuming needs (replay buffers, optimisers, critic and target networks, noise and RNG states): ~0.8 MB instead
of ~40 MB after 100 episodes, small enough to keep beside a figure's data (``docs/data/``). ``evaluate``,
``explain`` and the figure scripts read it like the full file; ``resume=`` and ``diagnose`` refuse it by name.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from uav_torchrl.algos import load_checkpoint
from uav_torchrl.algos.checkpoint import policy_only
from uav_torchrl.cli import key_value_args
from uav_torchrl.files import atomic_torch_save

USAGE = "python -m uav_torchrl.export_policy checkpoint=SRC out=DST"


def export_policy(checkpoint: str | Path, out: str | Path) -> dict[str, Any]:
    """Write ``out`` (atomically) as the policy-only form of ``checkpoint``; the source is never overwritten."""
    src, dst = Path(checkpoint), Path(out)
    state = load_checkpoint(src, None, key="checkpoint")
    if dst.exists() and dst.resolve() == src.resolve():
        raise ValueError(f"out={str(dst)!r}: is the checkpoint itself (the full file would be lost)")
    if dst.is_dir():
        raise ValueError(f"out={str(dst)!r}: is a folder; name the file to write (e.g. out={dst / 'policy.pt'})")
    if not dst.parent.is_dir():
        raise ValueError(f"out={str(dst)!r}: no folder {str(dst.parent)!r}")
    slim = policy_only(state)
    try:
        atomic_torch_save(slim, dst)
    except OSError as err:
        raise ValueError(f"out={str(dst)!r}: cannot write it ({err.strerror or err})") from err
    return slim


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point (see the module docstring)."""
    args = key_value_args(argv, ("checkpoint", "out"), usage=USAGE)
    try:
        slim = export_policy(args["checkpoint"], args["out"])
    except ValueError as err:
        raise SystemExit(f"error: {err}") from None
    size = Path(args["out"]).stat().st_size / 1e6
    print(f"wrote {args['out']} ({size:.1f} MB): {slim['algo']} after {len(slim['rows'] or [])} episodes")


if __name__ == "__main__":
    main()
