"""GP prediction of a lost target's motion (Sec 3.3) and the search/track/predict mode switch."""

from .data import AccelerationDataset, second_difference, sliding_pairs
from .fill import PREDICT, SEARCH, TRACK, TargetPredictorFill
from .gp import GPAccelerationPredictor, integrate

__all__ = [
    "PREDICT",
    "SEARCH",
    "TRACK",
    "AccelerationDataset",
    "GPAccelerationPredictor",
    "TargetPredictorFill",
    "integrate",
    "second_difference",
    "sliding_pairs",
]
