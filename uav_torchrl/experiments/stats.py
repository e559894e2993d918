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
