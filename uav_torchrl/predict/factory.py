"""Build the GP predictor and the mode-switch transform from ``conf/predict`` keys (one home for both
the training pipeline and the Table 2 experiment)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from uav_torchrl.config import PredictConfig, check_section

from .data import AccelerationDataset
from .fill import TargetPredictorFill
from .gp import GPAccelerationPredictor


def predict_config(p: Mapping[str, Any]) -> dict[str, Any]:
    """The ``predict`` keys as a plain dict (:class:`uav_torchrl.config.PredictConfig`; keys left out take its
    defaults, the paper's); an unknown key or a bad value is one ValueError naming it."""
    return check_section(PredictConfig, p, "predict.")


def make_predictor(p: Mapping[str, Any], seed: int = 0) -> GPAccelerationPredictor:
    """An unfitted GP acceleration predictor (Sec 3.3)."""
    return GPAccelerationPredictor(
        p["w"], p["m"], p["lengthscale"], p["noise"], p["learn_subset"], p["learn_iters"], p["fit_pairs"], seed
    )


def make_fill(
    predictor: GPAccelerationPredictor, dataset: AccelerationDataset, p: Mapping[str, Any], **kw: Any
) -> TargetPredictorFill:
    """The search/track/predict mode-switch transform (Figure 2) from ``conf/predict`` keys ``p``."""
    kw.setdefault("refit_every", p["refit_every"])
    return TargetPredictorFill(
        predictor,
        dataset,
        m_max=p["m_max"],
        sigma_thresh=p["sigma_thresh"],
        fit_pairs=p["fit_pairs"],
        velocity_window=p["velocity_window"],
        accel_window=p["accel_window"],
        fallback_steps=int(p["fallback_steps"]),
        relocalise_steps=int(p["relocalise_steps"]),
        relocalise_spacing=float(p["relocalise_spacing"]),
        **kw,
    )
