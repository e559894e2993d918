"""TorchRL transforms that turn the env's raw keys into the policy state (Sec 3.1)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from torchrl.envs.transforms import Compose, Transform

from uav_torchrl.config import StateConfig, check_section
from uav_torchrl.envs import EnvConfig

from .state import (
    DynamicWindowAverage,
    PolicyObservation,
    TrajectoryCentering,
    feature_names_for,
    state_feature_names,
    window_sizes,
)


def make_state_transforms(
    env_config: EnvConfig,
    state: Mapping[str, Any] | None = None,
    predictor_fill: Transform | None = None,
    predicted: bool | None = None,
) -> Compose:
    """[GP fill ->] centring -> dynamic windows -> policy state, from ``state`` keys (:class:`StateConfig`; keys
    left out take its defaults, the paper's).

    With ``normalise`` (default) ranges are divided by R and window means by v * history_length so
    every state entry is O(1); bearings stay in radians (the prior policy reads them unscaled). With a
    ``predictor_fill`` (:class:`uav_torchrl.predict.TargetPredictorFill`) the state's target entry is the
    prediction while the target is lost and its flag is ``target_known`` (seen or predicted): the
    agent treats the predicted position as the true one (Sec 3.3). ``predicted=True`` without a fill
    builds the same state for an env that already carries the fill transform (evaluation).
    """
    cfg = check_section(StateConfig, state or {}, "state.")
    norm = cfg["normalise"]
    windows = DynamicWindowAverage(cfg["w0"], cfg["d"], cfg["u"], cfg["num_windows"])
    windows.check_history(env_config.history_length)  # at build time, not at the first step
    history_scale = 1.0 / (env_config.uav_speed * env_config.dt * env_config.history_length) if norm else 1.0
    rho_scale = 1.0 / env_config.fov_radius if norm else 1.0
    if predicted is None:
        predicted = predictor_fill is not None
    flag = "target_known" if predicted else "target_visible"
    keys: tuple[str, ...] = ("h_s", "obstacle_obs", "target_obs", "obstacle_visible", flag)
    if env_config.sweep_cue:  # beyond the paper: the env's sweep cue phi_s
        keys += ("search_obs",)
    cells = env_config.density_cells
    if cells:  # beyond the paper: the local density patch d_0 .. after it
        keys += ("density_obs",)
    searching = cfg["search_flag"]  # checked by PolicyObservation
    if searching:  # beyond the paper: the not-yet-seen flag
        keys += ("target_unseen_steps",)
    policy_obs = PolicyObservation(
        cfg["num_windows"],
        history_scale=history_scale,
        rho_scale=rho_scale,
        in_keys=keys,
        density_cells=cells,
        search_flag=searching,
        never_seen_after=env_config.max_steps,
    )
    first = [predictor_fill] if predictor_fill is not None else []
    return Compose(*first, TrajectoryCentering(frame=str(cfg["frame"])), windows, policy_obs)


__all__ = [
    "DynamicWindowAverage",
    "PolicyObservation",
    "TrajectoryCentering",
    "feature_names_for",
    "state_feature_names",
    "make_state_transforms",
    "window_sizes",
]
