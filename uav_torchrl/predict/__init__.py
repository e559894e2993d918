"""GP prediction of a lost target's motion (Sec 3.3) and the search/track/predict mode switch."""

from .data import AccelerationDataset, second_difference, sliding_pairs
from .factory import make_fill, make_predictor, predict_config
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
    "make_fill",
    "make_predictor",
    "predict_config",
    "second_difference",
    "sliding_pairs",
]
