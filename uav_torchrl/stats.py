"""Confidence intervals for evaluation metrics (95%, over episodes)."""

from __future__ import annotations

import math

import torch

Z95 = 1.959963984540054


def mean_ci(values: torch.Tensor) -> dict[str, float]:
    """Mean with a normal-approximation 95% interval mean +- 1.96 s / sqrt(n); NaNs are dropped."""
    v = values[~values.isnan()].double()
    n = v.numel()
    if n == 0:
        return {"mean": float("nan"), "ci_low": float("nan"), "ci_high": float("nan"), "n": 0}
    mean = float(v.mean())
    half = Z95 * float(v.std(unbiased=True)) / math.sqrt(n) if n > 1 else float("nan")
    return {"mean": mean, "ci_low": mean - half, "ci_high": mean + half, "n": n}


def proportion_ci(successes: float, trials: float) -> dict[str, float]:
    """Proportion with the Wilson 95% interval (well behaved at 0, 1 and small n)."""
    if trials <= 0:
        return {"mean": float("nan"), "ci_low": float("nan"), "ci_high": float("nan"), "n": 0}
    p, z2 = successes / trials, Z95**2
    centre = (p + z2 / (2 * trials)) / (1 + z2 / trials)
    half = Z95 * math.sqrt(p * (1 - p) / trials + z2 / (4 * trials**2)) / (1 + z2 / trials)
    return {"mean": p, "ci_low": centre - half, "ci_high": centre + half, "n": int(trials)}


# two-sided 95% Student-t quantiles t_{0.975, df} for df = 1..30 (beyond: the normal value)
_T975 = (
    12.706,
    4.303,
    3.182,
    2.776,
    2.571,
    2.447,
    2.365,
    2.306,
    2.262,
    2.228,
    2.201,
    2.179,
    2.160,
    2.145,
    2.131,
    2.120,
    2.110,
    2.101,
    2.093,
    2.086,
    2.080,
    2.074,
    2.069,
    2.064,
    2.060,
    2.056,
    2.052,
    2.048,
    2.045,
    2.042,
)


def t_ci(values: torch.Tensor) -> dict[str, float]:
    """Mean with the Student-t 95% interval (few samples, e.g. one value per seed); NaNs are dropped."""
    v = values[~values.isnan()].double()
    n = v.numel()
    if n == 0:
        return {"mean": float("nan"), "ci_low": float("nan"), "ci_high": float("nan"), "n": 0}
    mean = float(v.mean())
    if n == 1:
        return {"mean": mean, "ci_low": float("nan"), "ci_high": float("nan"), "n": 1}
    q = _T975[n - 2] if n - 1 <= len(_T975) else Z95
    half = q * float(v.std(unbiased=True)) / math.sqrt(n)
    return {"mean": mean, "ci_low": mean - half, "ci_high": mean + half, "n": n}
