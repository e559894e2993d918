"""Shared input checks: one ``ValueError`` naming the offending key and value."""

from __future__ import annotations

import math
from typing import Any


def integer_at_least(key: str, value: Any, minimum: int = 1) -> int:
    """``value`` if it is an int >= ``minimum``, else ``ValueError('<key>=<value>: ...')``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ValueError(f"{key}={value!r}: must be an integer >= {minimum}")
    return value


def positive_number(key: str, value: Any) -> float:
    """``value`` as a float if it is a finite number > 0, else ``ValueError('<key>=<value>: ...')``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
        raise ValueError(f"{key}={value!r}: must be a positive number")
    return float(value)
