"""Environment configuration: one dataclass, the schema of the ``env`` config group (``env=paper`` is it as is).

Defaults are Table 1 of Feng et al. (2025) where the paper gives a value; the rest are our documented choices.
The Hydra default environment, ``conf/env/default.yaml``, sets over it the keys beyond the paper that the study
(docs/study.md) kept. :meth:`EnvConfig.validate` is every key's range check.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any


def _default_target_controls() -> list[list[float]]:
    # (acceleration, heading rate) pairs of the target's Markov chain (Sec 2.2, set L).
    return [[0.0, 0.0], [0.0, 0.15], [0.0, -0.15], [0.0, 0.4], [0.0, -0.4]]


@dataclass
class EnvConfig:
    """Every parameter of :class:`~uav_torchrl.envs.UAVSearchTrackEnv` (paper Sec 2, 3.2, 3.4, Table 1)."""

    # --- Table 1 -------------------------------------------------------------------------------
    size: int = 125  # M: the world is an M x M grid of cells
    uav_speed: float = 3.0  # v: UAV speed (cells per unit time)
    omega_max: float = 1.0  # UAV heading-rate action bound: omega in [-omega_max, omega_max]
    fov_radius: float = 12.0  # R: sensing range (cells)
    alpha: float = 0.015  # decay coefficient of the information correlation density (Sec 3.2)
    max_steps: int = 500  # T: episode length (truncation)
    k1: float = 200.0  # search reward coefficient
    k2: float = 5.0  # tracking reward coefficient
    k3: float = 25.0  # target-loss penalty coefficient
    k4: float = 200.0  # collision penalty coefficient
    k5: float = 0.0  # beyond the paper: coverage reward r5 = k5 * cells first seen this step / (2 R v dt)
    history_length: int = 100  # UAV positions kept for the state extractor (Sec 4.1)
    # --- left open by the paper: our choices -----------------------------------------------
    dt: float = 1.0  # integration step of both unicycle models
    action_accel: bool = False  # if True the action is (omega, a): heading rate and acceleration
    accel_max: float = 0.5  # |a| bound when action_accel is True
    speed_range: list[float] = field(default_factory=lambda: [1.0, 5.0])  # UAV speed clamp with accel
    num_obstacles: int = 4  # |Z| polygons per world
    obstacle_radius: list[float] = field(default_factory=lambda: [5.0, 12.0])  # vertex radius range
    num_occlusions: int = 3  # |B| line-of-sight occlusion polygons per world
    occlusion_radius: list[float] = field(default_factory=lambda: [6.0, 12.0])
    polygon_vertices: int = 7  # vertices of every random star-shaped polygon
    obstacle_gap: float = 6.0  # free corridor kept between obstacles' bounding circles (cells)
    placement_tries: int = 200  # candidate centres drawn per obstacle before giving up
    start_clearance: float = 6.0  # the UAV starts at least this far from obstacles and the border
    sigma_g: float = 0.05  # std of the noise on the observed target (rho_g, phi_g)
    sigma_o: float = 0.05  # std of the noise on the observed nearest obstacle (rho_o, phi_o)
    target_speed: float = 0.5  # initial target speed v_g (cells per unit time)
    target_controls: list[list[float]] = field(default_factory=_default_target_controls)
    target_p_l: float = 0.9  # self-transition probability p_l of the control Markov chain
    target_lookahead: float = 4.0  # velocity-obstacle horizon: free distance the target keeps ahead
    compile_fov: bool = False  # torch.compile the per-step FOV kernel (~1.5x faster steps, ~20 s to compile)
    map_bank: int = 0  # > 0: draw this many maps at construction and reuse them on resets (0: a new map each reset)
    # --- beyond the paper: the coverage sweep's bearing in the state ---------------------
    sweep_cue: bool = False  # true: emit search_obs, the bearing to the coverage sweep's current waypoint
    sweep_regions: int = 2  # sub-regions per side of the sweep, the cue's and the coverage planner's
    planner_regions: int = 0  # the coverage planner's sub-regions per side instead (0: sweep_regions)
    # --- beyond the paper: the local information density in the actor's state -----
    density_patch: int = 0  # K > 0: emit density_obs, Phi sampled on a K x K grid in the UAV's body frame
    density_patch_span: float = 2.0  # the grid spans +- this many FOV radii ahead/behind and left/right
    coverage_patch: bool = False  # density_obs also carries K x K seen-ever flags on the same grid
    # --- beyond the paper: an obstacle bearing that does not flip in a corner -------
    obstacle_bearing_power: float = 0.0  # 0: phi_o to the nearest obstacle cell; p > 0: to the d^-p weighted mean
    # --- beyond the paper: a safety filter on the heading rate ---------------------
    shield_horizon: int = 0  # H > 0: fly the nearest heading rate whose constant-rate arc stays clear for H steps
    shield_rates: int = 11  # candidate rates, evenly spaced over [-omega_max, omega_max], beside the commanded one

    @classmethod
    def from_any(cls, config: EnvConfig | Mapping[str, Any] | None = None, **overrides: Any) -> EnvConfig:
        """Build a validated config from a dataclass, a mapping or OmegaConf node, plus overrides."""
        if config is None:
            values: dict[str, Any] = {}
        elif isinstance(config, EnvConfig):
            values = dataclasses.asdict(config)
        elif isinstance(config, Mapping) or hasattr(config, "items"):
            try:  # OmegaConf nodes: resolve to plain containers
                from omegaconf import DictConfig, OmegaConf

                if isinstance(config, DictConfig):
                    config = OmegaConf.to_container(config, resolve=True)
            except ImportError:  # pragma: no cover - omegaconf is a dependency
                pass
            values = dict(config.items())
        else:
            raise ValueError(f"config={config!r}: expected an EnvConfig, a mapping or None")
        values.update(overrides)
        known = {f.name for f in dataclasses.fields(cls)}
        for key in values:
            if key not in known:
                raise ValueError(f"env.{key}={values[key]!r}: unknown environment key")
        cfg = cls(**values)
        cfg.validate()
        return cfg

    def validate(self) -> None:
        """Raise one ``ValueError`` naming the first offending key and its value."""

        def bad(key: str, why: str) -> None:
            raise ValueError(f"env.{key}={getattr(self, key)!r}: {why}")

        def number(key: str, *, integer: bool = False) -> float:
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or (integer and not isinstance(v, int)):
                bad(key, "must be an integer" if integer else "must be a number")
            if not math.isfinite(v):
                bad(key, "must be finite")
            return v

        def pair(key: str) -> tuple[float, float]:
            v = getattr(self, key)
            if not isinstance(v, (list, tuple)) or len(v) != 2:
                bad(key, "must be a [min, max] pair")
            lo, hi = v
            if not all(isinstance(x, (int, float)) and math.isfinite(x) for x in v) or lo <= 0 or hi < lo:
                bad(key, "must satisfy 0 < min <= max")
            return float(lo), float(hi)

        if number("size", integer=True) <= 0:
            bad("size", "must be positive")
        if number("fov_radius") <= 0:
            bad("fov_radius", "must be positive")
        if self.size < 2 * self.fov_radius:
            bad("size", f"must be at least 2 * fov_radius = {2 * self.fov_radius}")
        if number("uav_speed") <= 0:
            bad("uav_speed", "must be positive")
        if number("omega_max") <= 0:
            bad("omega_max", "must be positive")
        if not 0.0 <= number("alpha") <= 1.0:
            bad("alpha", "must lie in [0, 1]")
        if number("max_steps", integer=True) <= 0:
            bad("max_steps", "must be positive")
        for key in ("k1", "k2", "k3", "k4", "k5"):
            if number(key) < 0:
                bad(key, "must be non-negative (penalties are applied with a minus sign)")
        if number("history_length", integer=True) < 1:
            bad("history_length", "must be at least 1")
        if number("dt") <= 0:
            bad("dt", "must be positive")
        if not isinstance(self.action_accel, bool):
            bad("action_accel", "must be true or false")
        if number("accel_max") < 0:
            bad("accel_max", "must be non-negative")
        lo, hi = pair("speed_range")
        if self.action_accel and not lo <= self.uav_speed <= hi:
            bad("uav_speed", f"must lie in speed_range {self.speed_range}")
        if number("num_obstacles", integer=True) < 0:
            bad("num_obstacles", "must be non-negative")
        if number("num_occlusions", integer=True) < 0:
            bad("num_occlusions", "must be non-negative")
        for key in ("obstacle_radius", "occlusion_radius"):
            _, r_max = pair(key)
            if 2 * r_max >= self.size:
                bad(key, f"polygons of radius {r_max} do not fit in a {self.size} map")
        if number("polygon_vertices", integer=True) < 3:
            bad("polygon_vertices", "must be at least 3")
        if number("obstacle_gap") < 0:
            bad("obstacle_gap", "must be non-negative")
        if number("placement_tries", integer=True) < 1:
            bad("placement_tries", "must be at least 1")
        if number("start_clearance") < 0:
            bad("start_clearance", "must be non-negative")
        for key in ("sigma_g", "sigma_o"):
            if number(key) < 0:
                bad(key, "noise standard deviation must be non-negative")
        if number("target_speed") < 0:
            bad("target_speed", "must be non-negative")
        ctrl = self.target_controls
        if (
            not isinstance(ctrl, (list, tuple))
            or len(ctrl) == 0
            or not all(
                isinstance(u, (list, tuple))
                and len(u) == 2
                and all(isinstance(x, (int, float)) and math.isfinite(x) for x in u)
                for u in ctrl
            )
        ):
            bad("target_controls", "must be a non-empty list of [acceleration, heading_rate] pairs")
        if not 0.0 <= number("target_p_l") <= 1.0:
            bad("target_p_l", "must lie in [0, 1]")
        if number("target_lookahead") <= 0:
            bad("target_lookahead", "must be positive")
        if not isinstance(self.compile_fov, bool):
            bad("compile_fov", "must be true or false")
        if not 0 <= number("map_bank", integer=True) <= 10_000:  # the bank holds 2 x map_bank x size^2 bytes
            bad("map_bank", "must lie in [0, 10000] (0: a new map on every reset)")
        if not isinstance(self.sweep_cue, bool):
            bad("sweep_cue", "must be true or false")
        if number("sweep_regions", integer=True) < 1:
            bad("sweep_regions", "must be at least 1")
        if number("planner_regions", integer=True) < 0:
            bad("planner_regions", "must be at least 0 (0: the planner follows env.sweep_regions)")
        if not 0 <= number("density_patch", integer=True) <= 15:
            bad("density_patch", "must lie in [0, 15] (0: off)")
        if number("density_patch_span") <= 0:
            bad("density_patch_span", "must be positive (FOV radii)")
        if not isinstance(self.coverage_patch, bool):
            bad("coverage_patch", "must be true or false")
        if self.coverage_patch and self.density_patch == 0:
            bad("coverage_patch", "needs env.density_patch > 0 (it samples the density patch's grid)")
        if not 0 <= number("obstacle_bearing_power") <= 16:
            bad("obstacle_bearing_power", "must lie in [0, 16] (0: the nearest obstacle cell, the paper)")
        if number("shield_horizon", integer=True) < 0:
            bad("shield_horizon", "must be non-negative (0: off)")
        v_max = self.max_uav_speed
        if self.shield_horizon * v_max * self.dt > self.fov_radius:
            reach = math.floor(self.fov_radius / (v_max * self.dt))
            bad(
                "shield_horizon",
                f"looks {self.shield_horizon * v_max * self.dt:g} cells ahead, beyond the sensing "
                f"range fov_radius = {self.fov_radius:g} (at most {reach} steps at speed {v_max:g})",
            )
        if number("shield_rates", integer=True) < 2:
            bad("shield_rates", "must be at least 2 (the candidate rates include both bounds)")

    @property
    def density_cells(self) -> int:
        """Entries of ``density_obs``: K^2 density samples, and K^2 seen-ever flags with ``coverage_patch``."""
        return self.density_patch**2 * (2 if self.coverage_patch else 1)

    @property
    def max_uav_speed(self) -> float:
        """The fastest the UAV can fly: v, or the top of ``speed_range`` when the action accelerates."""
        return max(self.uav_speed, self.speed_range[1]) if self.action_accel else self.uav_speed

    @property
    def pad(self) -> int:
        """Border (cells) added around the grid so every FOV window is an in-bounds slice."""
        return int(math.ceil(self.fov_radius)) + int(math.ceil(self.max_uav_speed * self.dt)) + 2
