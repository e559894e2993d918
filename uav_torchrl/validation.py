"""Shared input checks: one ``ValueError`` naming the offending key and value."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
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


# ---------------------------------------------------------------- table-driven checks (one per key)
Check = Callable[[str, Any], None]


def _fail(key: str, value: Any, why: str) -> None:
    raise ValueError(f"{key}={value!r}: {why}")


def number(lo: float = -math.inf, hi: float = math.inf, lo_open: bool = False, hi_open: bool = False) -> Check:
    """A finite real in the interval (``lo_open``/``hi_open`` exclude the ends)."""
    left, right = "(" if lo_open else "[", ")" if hi_open else "]"
    if math.isinf(lo) and math.isinf(hi):
        what = "a finite number"
    elif math.isinf(hi):
        what = f"a finite number {'>' if lo_open else '>='} {lo:g}"
    elif math.isinf(lo):
        what = f"a finite number {'<' if hi_open else '<='} {hi:g}"
    else:
        what = f"a number in {left}{lo:g}, {hi:g}{right}"

    def check(key: str, v: Any) -> None:
        ok = not isinstance(v, bool) and isinstance(v, int | float) and math.isfinite(v)
        ok = ok and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
        if not ok:
            _fail(key, v, f"must be {what}")

    return check


def integer(minimum: int = 0) -> Check:
    def check(key: str, v: Any) -> None:
        if isinstance(v, bool) or not isinstance(v, int) or v < minimum:
            _fail(key, v, f"must be an integer >= {minimum}")

    return check


def boolean(key: str, v: Any) -> None:
    if not isinstance(v, bool):
        _fail(key, v, "must be true or false")


def choice(*options: str) -> Check:
    def check(key: str, v: Any) -> None:
        if v not in options:
            _fail(key, v, f"expected one of {list(options)}")

    return check


def cells(key: str, v: Any) -> None:
    if (
        not isinstance(v, list | tuple)
        or not v
        or not all(isinstance(c, int) and not isinstance(c, bool) and c > 0 for c in v)
    ):
        _fail(key, v, "must be a non-empty list of positive layer widths")


def betas(key: str, v: Any) -> None:
    if not isinstance(v, list | tuple) or len(v) != 2:
        _fail(key, v, "must be a pair [beta1, beta2]")
    for b in v:
        if isinstance(b, bool) or not isinstance(b, int | float) or not 0 <= b < 1:
            _fail(key, v, "Adam betas must lie in [0, 1)")


def text(key: str, v: Any) -> None:
    if not isinstance(v, str) or not v.strip():
        _fail(key, v, "must be a non-empty string")


def check_keys(cfg: Mapping[str, Any], table: Mapping[str, Check], prefix: str = "") -> None:
    """Run ``table[key]`` on every ``key`` of the table that ``cfg`` holds (entry points' run keys)."""
    for key, check in table.items():
        if key in cfg:
            check(f"{prefix}{key}", cfg[key])


def device(key: str, value: Any) -> None:
    """A device key (:func:`resolve_device`)."""
    resolve_device(key, value)


def or_null(check: Check) -> Check:
    """``check``, or null (the key left unset)."""

    def either(key: str, v: Any) -> None:
        if v is not None:
            check(key, v)

    return either


def path_or_null(key: str, value: Any) -> None:
    if value is not None and (not isinstance(value, str) or not value):
        _fail(key, value, "must be a path or null")


def int_list(minimum: int) -> Check:
    def check(key: str, v: Any) -> None:
        items = v if isinstance(v, list | tuple) else None
        if not items or not all(isinstance(x, int) and not isinstance(x, bool) and x >= minimum for x in items):
            _fail(key, v, f"must be a non-empty list of integers >= {minimum}")

    return check


def number_list(minimum: float) -> Check:
    def check(key: str, v: Any) -> None:
        items = v if isinstance(v, list | tuple) else None
        ok = bool(items) and all(
            isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x) and x >= minimum for x in items
        )
        if not ok:
            _fail(key, v, f"must be a non-empty list of numbers >= {minimum:g}")

    return check


def number_range(minimum: float) -> Check:
    """A pair [lo, hi] of finite numbers with minimum <= lo <= hi."""

    def check(key: str, v: Any) -> None:
        ok = isinstance(v, list | tuple) and len(v) == 2
        ok = ok and all(isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x) for x in v)
        if not ok or not minimum <= v[0] <= v[1]:
            _fail(key, v, f"must be a pair [lo, hi] with {minimum:g} <= lo <= hi")

    return check
