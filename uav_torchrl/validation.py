"""Shared input checks: one ``ValueError`` naming the offending key and value."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import torch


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


def resolve_device(key: str, value: Any) -> torch.device:
    """``cpu``, ``cuda``, ``cuda:N`` or ``auto`` (CUDA when present, else the CPU) as a torch.device; one
    ValueError naming ``key`` for anything else or for CUDA on a machine without it."""
    import torch

    name = str(value)
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        device = torch.device(name)
    except (RuntimeError, ValueError) as err:
        raise ValueError(f"{key}={value!r}: not a device (cpu, cuda, cuda:N or auto)") from err
    if device.type not in ("cpu", "cuda"):
        raise ValueError(f"{key}={value!r}: only cpu and cuda devices are supported")
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"{key}={value!r}: CUDA is not available on this machine (device=auto falls back to cpu)")
    return device
