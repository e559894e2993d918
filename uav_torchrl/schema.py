"""Every entry point's config check in one call: its run keys (the schema's, :mod:`uav_torchrl.config`) plus each
group it composes (env, state, predict, algo). The first bad key gives one ``ValueError('<key>=<value>: why')``,
raised before any work, so nothing is written; ``tests/test_bad_inputs.py`` holds a bad value for every key."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from omegaconf import DictConfig, OmegaConf

from uav_torchrl.config import PredictConfig, StateConfig, algo_schema, check_section
from uav_torchrl.envs import EnvConfig
from uav_torchrl.predict import AccelerationDataset, make_fill, make_predictor
from uav_torchrl.transforms import make_state_transforms
from uav_torchrl.validation import Check, boolean, check_keys

#: the config groups an entry point may compose (their own checks refuse their unknown keys)
GROUP_KEYS = ("env", "state", "predict", "algo")
#: run keys every entry point has (conf/run_folder.yaml)
COMMON_KEYS: dict[str, Check] = {"overwrite": boolean}


def refuse_unknown_keys(plain: Mapping[str, Any], run_keys: Mapping[str, Check], also: tuple[str, ...] = ()) -> None:
    """One ValueError naming the first top-level key that is neither a run key, a group nor in ``also`` (a typo
    such as ``+checkpoint_evry=1`` would otherwise be ignored)."""
    for key, value in plain.items():
        if key not in run_keys and key not in COMMON_KEYS and key not in GROUP_KEYS and key not in also:
            raise ValueError(f"{key}={value!r}: unknown key (known: {sorted({*run_keys, *COMMON_KEYS})})")


def check_run_keys(plain: Mapping[str, Any], run_keys: Mapping[str, Check], also: tuple[str, ...] = ()) -> None:
    """An entry point's top-level keys: none unknown (:func:`refuse_unknown_keys`), each run key (and the common
    ones) passing its check."""
    refuse_unknown_keys(plain, run_keys, also)
    check_keys(plain, {**COMMON_KEYS, **run_keys})


def plain_config(cfg: Mapping[str, Any] | DictConfig) -> dict[str, Any]:
    """A resolved plain dict of ``cfg`` (Hydra's own ``hydra`` node left out)."""
    if isinstance(cfg, DictConfig):
        out = OmegaConf.to_container(cfg, resolve=True)
    else:
        out = dict(cfg)
    out.pop("hydra", None)
    return out  # type: ignore[return-value]


def validate_groups(cfg: Mapping[str, Any] | DictConfig) -> EnvConfig | None:
    """Check the env, state, predict and algo groups that ``cfg`` holds (a group set to null is not composed);
    returns the env config (or None)."""
    plain = plain_config(cfg)
    env = EnvConfig.from_any(plain["env"]) if plain.get("env") is not None else None
    if plain.get("state") is not None:  # types, then the transforms' own checks (window sizes against the history)
        make_state_transforms(env or EnvConfig(), check_section(StateConfig, plain["state"], "state."))
    if plain.get("predict") is not None:  # builds (does not fit) the predictor and its fill
        p = check_section(PredictConfig, plain["predict"], "predict.")
        make_fill(make_predictor(p), AccelerationDataset(p["w"], p["m"], p["max_episodes"]), p)
    if plain.get("algo") is not None:
        check_section(algo_schema(plain["algo"]), plain["algo"], "algo.")
    return env


def validate_config(
    cfg: Mapping[str, Any] | DictConfig, run_keys: Mapping[str, Check], also: tuple[str, ...] = ()
) -> EnvConfig | None:
    """Unknown top-level keys (those in ``also`` are checked by the caller), the run keys of ``run_keys``, then the
    groups (:func:`validate_groups`)."""
    plain = plain_config(cfg)  # resolved once for both
    check_run_keys(plain, run_keys, also)
    return validate_groups(plain)
