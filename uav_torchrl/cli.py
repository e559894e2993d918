"""``key=value`` arguments of the entry points outside Hydra (export_policy, paired_runs, learning_study)."""

from __future__ import annotations

import sys
from collections.abc import Sequence


def key_value_args(
    argv: Sequence[str] | None, required: Sequence[str], optional: Sequence[str] = (), usage: str = ""
) -> dict[str, str]:
    """``argv`` (default ``sys.argv[1:]``) as a dict; ``SystemExit`` with ``usage`` on an unknown key, a token
    without ``=`` or a missing required key."""
    tokens = sys.argv[1:] if argv is None else list(argv)
    args = dict(x.split("=", 1) for x in tokens if "=" in x)
    unknown = (set(args) - set(required) - set(optional)) | {x for x in tokens if "=" not in x}
    if unknown or not set(required) <= set(args):
        raise SystemExit(f"usage: {usage} (got {tokens})")
    return args
