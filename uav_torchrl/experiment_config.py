"""Structured configs of the experiments (figures, diagnostics, report, Table 2): one dataclass each, registered
in Hydra's ConfigStore as ``<name>_schema`` at import; their YAML files set the profiles and what
differs."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from omegaconf import MISSING

from uav_torchrl.config import ALGO_SCHEMAS, RunFolder, _c, store_schemas
from uav_torchrl.validation import (
    boolean,
    choice,
    int_list,
    integer,
    number,
    number_list,
    number_range,
    or_null,
    path_or_null,
    text,
)


def _algo_names(key: str, value: Any) -> None:
    if not isinstance(value, list | tuple) or not value or any(v not in ALGO_SCHEMAS for v in value):
        raise ValueError(f"{key}={value!r}: expected algorithms among {list(ALGO_SCHEMAS)}")


def _names(key: str, value: Any) -> None:
    if not isinstance(value, list | tuple) or not value or not all(isinstance(v, str) and v for v in value):
        raise ValueError(f"{key}={value!r}: must be a non-empty list of names")


def _folders(key: str, value: Any) -> None:
    ok = (
        value is None
        or (isinstance(value, str) and value)
        or (isinstance(value, list | tuple) and value and all(isinstance(v, str) and v for v in value))
    )
    if not ok:
        raise ValueError(f"{key}={value!r}: must be a folder, a list of folders or null")


def _profile_field() -> Any:
    return _c("quick", text)  # a block of ``profiles`` (checked against them by experiments.common.profile)


@dataclass
class Experiment(RunFolder):
    """Keys every figure experiment has: its profile (``quick`` for CI, ``full`` for the paper's sizes)."""

    profile: str = _profile_field()
    profiles: dict[str, Any] = field(default_factory=dict)  # the profiles' blocks (set in the experiment's file)
    env: Any = None
    state: Any = None  # (these three: composed by preset=paper; the experiment's trainings use them)
    algo: Any = None
    predict: Any = None


@dataclass
class Fig6Config(Experiment):
    seed: int = _c(3, integer(0))


@dataclass
class Fig7Config(Experiment):
    sweep_dir: Any = _c(None, _folders)  # a `train --multirun env.alpha=... seed=...` sweep folder (or a list)
    policy: str = _c("kbddpg", choice(*ALGO_SCHEMAS))  # the algorithm trained per alpha
    suite_seed: int = _c(3000, integer(0))


@dataclass
class Fig8Config(Experiment):
    checkpoint: str | None = _c(None, path_or_null)  # the agent to test; null = train one (the profile's train block)
    curve_speeds: list[float] = _c(None, number_list(0), factory=lambda: [0.5, 0.75])  # Fig 10 panels
    suite_seed: int = _c(2000, integer(0))


@dataclass
class Fig9Config(Experiment):
    seed: int = _c(5, integer(0))


@dataclass
class Fig11Config(Experiment):
    sweep_dir: Any = _c(None, _folders)  # a `train --multirun` sweep folder to aggregate instead of training here
    algos: list[str] = _c(None, _algo_names, factory=lambda: ["kbddpg", "ddpg", "ddpgfd", "kan_ddpg"])
    smooth: int = _c(5, integer(1))  # moving-average window (episodes) of the plotted curves


@dataclass
class Fig13Config(Experiment):
    checkpoint: str | None = _c(None, path_or_null)  # null = train one with the profile's train block
    obstacles: list[int] = _c(None, int_list(0), factory=lambda: [2, 3, 4, 5])  # Fig 13 (size 125)
    fig13_steps: int = _c(300, integer(1))  # Fig 13: T
    sizes: list[int] = _c(None, int_list(1), factory=lambda: [100, 150, 200, 300])  # Fig 14
    size_steps: list[int] = _c(None, int_list(1), factory=lambda: [300, 300, 500, 700])  # Fig 14: T per size
    suite_seed: int = _c(4000, integer(0))


@dataclass
class DiagnoseConfig(RunFolder):
    """``experiments.diagnose``: a checkpoint's critic and actor on held-out worlds, and the action-gradient check."""

    checkpoint: str = _c(MISSING, path_or_null)  # a training checkpoint.pt
    episodes: int = _c(16, integer(1))  # held-out worlds the deterministic actor flies (one episode each)
    seed: int = _c(90000, integer(0))  # their seed (training's periodic diagnostics use 8 worlds of it)
    k_p: float = _c(10.0, number(0))  # the prior policy's avoidance coefficient, for |pi - pi0|
    grad_pairs: int = _c(128, integer(0))  # paired worlds of the action-gradient check; 0 = off
    grad_step: int = _c(100, integer(0))  # the step at which one copy takes pi(s) + delta, the other pi(s) - delta
    grad_deltas: list[float] = _c(None, number_list(1e-3), factory=lambda: [0.05, 0.2, 0.5])  # sizes (rad/step)
    grad_repeats: int = _c(2, integer(1))  # futures per pair from the perturbed step
    env: Any = None


@dataclass
class CriticProbeConfig(RunFolder):
    """``experiments.critic_probe``: can a critic learn the action slope of a checkpoint's actor (offline TD fit)."""

    checkpoint: str = _c(MISSING, path_or_null)  # a training checkpoint.pt (critic shape, reward scale, GP, actor)
    actor: str = _c("start", choice("start", "trained"))  # start: KbDDPG's prior behind the run's GP
    sigma: float = _c(0.05, number(0))  # exploration noise of the data (rad/step)
    gamma: float | None = _c(None, or_null(number(0.0, 1.0)))  # null: the checkpoint's discount
    worlds: int = _c(50, integer(1))  # worlds flown at once ...
    episodes: int = _c(2, integer(1))  # ... this many episodes each
    updates: int = _c(20000, integer(1))  # critic updates
    batch_size: int = _c(256, integer(1))
    lr: float = _c(2.0e-3, number(0.0, lo_open=True))  # Table 1 l_c
    tau: float = _c(0.005, number(0.0, 1.0, lo_open=True))  # Table 1 soft update
    seed: int = _c(0, integer(0))
    grad_pairs: int = _c(128, integer(0))  # the fitted critic's action-gradient check (diagnose's keys)
    grad_step: int = _c(100, integer(0))
    grad_delta: float = _c(0.2, number(1e-3))
    grad_repeats: int = _c(2, integer(1))
    env: Any = None


@dataclass
class ReportConfig:
    """``experiments.report``: the newest run of every experiment gathered into one README with its figures."""

    root: str = _c("outputs/experiments", text)  # where the experiments write
    out: str = _c("outputs/report", text)  # the report folder (README.md + copied figures)
    prefer: list[str] = _c(None, _names, factory=lambda: ["full", "quick"])  # profile order
    strict: bool = _c(True, boolean)  # refuse the whole report when any experiment's inputs are missing


@dataclass
class PredictionConfig(RunFolder):
    """``experiments.prediction``: Table 2 and Figure 5 (the GP predictor on scripted occlusion events)."""

    profile: str = _profile_field()
    profiles: dict[str, Any] = field(default_factory=dict)
    seed: int = _c(0, integer(0))
    event_horizon: int = _c(150, integer(1))  # steps simulated per occlusion event
    occlusion_radius: list[float] = _c(None, number_range(0.0), factory=lambda: [4.0, 7.0])  # the scripted disc's
    env: Any = None
    predict: Any = None


#: the experiments' schemas (``<name>_schema`` in the ConfigStore)
EXPERIMENT_SCHEMAS: dict[str, type] = {
    "fig6_density": Fig6Config,
    "fig7_alpha": Fig7Config,
    "fig8_10_search": Fig8Config,
    "fig9_targets": Fig9Config,
    "fig11_12_training": Fig11Config,
    "fig13_14_scenarios": Fig13Config,
    "diagnose": DiagnoseConfig,
    "critic_probe": CriticProbeConfig,
    "report": ReportConfig,
    "prediction": PredictionConfig,
}


store_schemas(EXPERIMENT_SCHEMAS)  # in Hydra's ConfigStore, at import
