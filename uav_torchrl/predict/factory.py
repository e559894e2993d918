"""Build the GP predictor and the mode-switch transform from ``conf/predict`` keys (one home for both
the training pipeline and the Table 2 experiment)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .data import AccelerationDataset
from .fill import TargetPredictorFill
from .gp import GPAccelerationPredictor

#: the keys of ``conf/predict/paper.yaml`` (``default.yaml`` composes to the same keys)
PREDICT_KEYS = (
    "w",
    "m",
    "m_max",
    "max_episodes",
    "sigma_thresh",
    "lengthscale",
    "noise",
    "learn_subset",
    "learn_iters",
    "fit_pairs",
    "refit_every",
    "accel_window",
    "velocity_window",
    "fallback_steps",
    "relocalise_steps",
    "relocalise_spacing",
)


def predict_config(p: Mapping[str, Any]) -> dict[str, Any]:
    """The ``predict`` keys as a plain dict; an unknown or missing key is one ValueError naming it."""
    unknown = sorted(set(p) - set(PREDICT_KEYS))
    if unknown:
        raise ValueError(f"predict.{unknown[0]}={p[unknown[0]]!r}: unknown predictor key")
    missing = [k for k in PREDICT_KEYS if k not in p]
    if missing:
        raise ValueError(f"predict.{missing[0]}: missing predictor key")
    return {k: p[k] for k in PREDICT_KEYS}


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
        fallback_steps=int(p.get("fallback_steps", 0)),  # absent in checkpoints written before the key
        relocalise_steps=int(p.get("relocalise_steps", 0)),  # likewise
        relocalise_spacing=float(p.get("relocalise_spacing", 20.0)),
        **kw,
    )
