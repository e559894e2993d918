"""Hand-written policies: the paper's prior policy and the search baselines of Sec 4.3."""

from uav_torchrl.envs.sweep import coverage_waypoints

from .prior import OBSERVATION_SYMBOLS, OracleAfterSighting, OraclePrior, PriorPolicy, prior_expression
from .search import CoveragePathPlanner, RandomWalk

__all__ = [
    "OBSERVATION_SYMBOLS",
    "CoveragePathPlanner",
    "OracleAfterSighting",
    "OraclePrior",
    "PriorPolicy",
    "RandomWalk",
    "coverage_waypoints",
    "prior_expression",
]
