"""Hand-written policies: the paper's prior policy (and, later, the search baselines)."""

from .prior import OBSERVATION_SYMBOLS, PriorPolicy, prior_expression

__all__ = ["OBSERVATION_SYMBOLS", "PriorPolicy", "prior_expression"]
