"""Shared plumbing of the figure experiments: profiles, the training config, trained agents, outputs.

Every experiment writes to ``outputs/experiments/<name>/<profile>/<time>/``: its PNG figure(s), the data
they are drawn from (CSV / JSON) and ``summary.json`` (numbers, paper reference, figure files), which
:mod:`uav_torchrl.experiments.report` gathers.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf, open_dict

from uav_torchrl.files import atomic_write, pyplot, save_figure, write_json  # noqa: F401 (the experiments use them)
from uav_torchrl.schema import check_run_keys, plain_config, validate_groups

CONF = Path(__file__).resolve().parent.parent.parent / "conf"
SUMMARY = "summary.json"


def profile(cfg: Mapping[str, Any] | DictConfig) -> Any:
    """The selected ``profiles[profile]`` block; one ValueError naming ``profile`` if it is unknown."""
    if cfg["profile"] not in cfg["profiles"]:
        raise ValueError(f"profile={cfg['profile']!r}: expected one of {list(cfg['profiles'])}")
    return cfg["profiles"][cfg["profile"]]


def group_config(group: str, name: str) -> DictConfig:
    """``conf/<group>/<name>.yaml`` over the schema it starts from (:data:`uav_torchrl.config.GROUP_SCHEMAS`): the
    group option as Hydra composes it, every key present."""
    from uav_torchrl.config import GROUP_SCHEMAS

    own = OmegaConf.load(CONF / group / f"{name}.yaml")
    schema = GROUP_SCHEMAS[(group, str(own.defaults[0]))]
    values = OmegaConf.to_container(own, resolve=False)  # (an interpolation such as `${seed}` is the run's)
    values.pop("defaults")
    return OmegaConf.merge(OmegaConf.structured(schema), values)


def preset_groups(cfg: Mapping[str, Any] | DictConfig) -> dict[str, Any]:
    """The state, predict and algo groups an experiment composed (``preset=paper``), for its trainings; {} if none."""
    return {g: cfg[g] for g in ("state", "predict", "algo") if g in cfg and cfg[g] is not None}


def train_config(
    algo: str, env: Mapping[str, Any] | DictConfig, groups: Mapping[str, Any] | None = None, **overrides: Any
) -> DictConfig:
    """The training config ``python -m uav_torchrl.train algo=<algo>`` composes (conf/train.yaml and its
    default groups), with ``env`` replaced, the state and predict ``groups`` (and the algo group where it is this
    algorithm's) in place of the defaults, and dotted ``overrides`` applied (for in-process training)."""
    from uav_torchrl.algos import check_algo

    check_algo(algo)
    cfg = compose_config("train", [f"algo={algo}"])

    def plain(node: Any) -> DictConfig:
        return OmegaConf.create(OmegaConf.to_container(node, resolve=True) if isinstance(node, DictConfig) else node)

    cfg.env = plain(env)
    for group, node in (groups or {}).items():
        if group != "algo" or node["name"] == algo:
            cfg[group] = plain(node)
    for key, val in overrides.items():
        OmegaConf.update(cfg, key, val)
    return cfg


def compose_config(config_name: str, overrides: list[str]) -> DictConfig:
    """``conf/<config_name>.yaml`` with ``overrides`` as Hydra composes it, without its ``hydra`` node (inside a
    running Hydra app too, which shares the same config folder)."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    if GlobalHydra.instance().is_initialized():
        cfg = compose(config_name=config_name, overrides=overrides)
    else:
        with initialize_config_dir(config_dir=str(CONF), version_base=None):
            cfg = compose(config_name=config_name, overrides=overrides)
    if "hydra" in cfg:
        with open_dict(cfg):
            del cfg["hydra"]
    return cfg


def train_agent(
    out: Path, algo: str, env: Mapping[str, Any] | DictConfig, groups: Mapping[str, Any] | None = None, **overrides: Any
) -> Path:
    """Train in-process into ``out`` (no progress bar, csv log only; ``groups``: :func:`train_config`); returns its
    ``checkpoint.pt``."""
    from uav_torchrl.train import train

    overrides = {"progress": False, "logger": "none", "eval_every": 0, **overrides}
    train(train_config(algo, env, groups, **overrides), out)
    return out / "checkpoint.pt"


def write_csv(path: Path, header: Iterable[str], rows: Iterable[Iterable[Any]]) -> None:
    lines = [",".join(header)]
    lines += [",".join(f"{v:.6g}" if isinstance(v, float) else str(v) for v in row) for row in rows]
    atomic_write(path, "\n".join(lines) + "\n")


def write_summary(
    out: Path,
    name: str,
    cfg: DictConfig,
    figures: list[str],
    data: list[str],
    results: Mapping[str, Any],
    paper: str,
    verdict: str,
) -> dict[str, Any]:
    """``summary.json``: what the report shows for this experiment (figure/data files relative to ``out``)."""
    summary = {
        "experiment": name,
        "profile": str(cfg.profile),
        "figures": figures,
        "data": data,
        "results": dict(results),
        "paper": paper,
        "verdict": verdict,
        "config": OmegaConf.to_container(cfg, resolve=True),
    }
    write_json(out / SUMMARY, summary)
    return summary


def agent_checkpoint(cfg: DictConfig, out: Path) -> str:
    """``checkpoint`` if given (a training checkpoint.pt), else a KbDDPG agent trained in-process with the
    profile's ``train`` block (episodes + dotted overrides) into ``out/agent``; its path either way."""
    if cfg.checkpoint:
        from uav_torchrl.algos import load_checkpoint

        load_checkpoint(cfg.checkpoint, None, key="checkpoint")  # a bad file fails before any work
        return str(cfg.checkpoint)
    block = profile(cfg).get("train")
    if block is None:
        raise ValueError(f"checkpoint=None: profile {cfg.profile!r} has no train block; pass checkpoint=PATH")
    overrides = {"episodes": int(block.episodes), **OmegaConf.to_container(block.get("overrides", {}), resolve=True)}
    return str(train_agent(out / "agent", str(block.get("algo", "kbddpg")), cfg.env, preset_groups(cfg), **overrides))


def _experiment_keys() -> dict[str, Any]:
    from uav_torchrl.config import run_keys
    from uav_torchrl.experiment_config import EXPERIMENT_SCHEMAS

    keys: dict[str, Any] = {}
    for schema in EXPERIMENT_SCHEMAS.values():
        keys.update(run_keys(schema))
    return keys


#: the run keys of every experiment (uav_torchrl.experiment_config) and their checks
EXPERIMENT_KEYS = _experiment_keys()


def validate_experiment(cfg: Mapping[str, Any] | DictConfig) -> None:
    """One ValueError naming the first bad key of an experiment's config: run keys, profile, groups."""
    plain = plain_config(cfg)
    check_run_keys(plain, EXPERIMENT_KEYS, also=("profile", "profiles"))
    if "profiles" in cfg:
        profile(cfg)  # type: ignore[arg-type]
    validate_groups(plain)  # the env (and predict) group the experiment composes


def experiment_main(config_name: str, run: Any) -> Any:
    """The Hydra entry point of an experiment: ``run(cfg, out) -> summary`` in the run folder, then its
    verdict and the files written."""
    import hydra
    from hydra.core.hydra_config import HydraConfig

    @hydra.main(version_base=None, config_path=str(CONF), config_name=config_name)
    def main(cfg: DictConfig) -> None:
        validate_experiment(cfg)
        out = Path(HydraConfig.get().runtime.output_dir)
        summary = run(cfg, out)
        print(summary["verdict"])
        print(f"wrote {out}/: " + ", ".join([*summary["figures"], *summary["data"], SUMMARY]))

    return main


def sweep_dirs(cfg: Mapping[str, Any] | DictConfig) -> list[Path]:
    """``sweep_dir`` as a list of folders (one path or a list of them, e.g. two seed sweeps)."""
    value = cfg.get("sweep_dir")  # (a summary of an experiment without one: none)
    if not value:
        return []
    if isinstance(value, str):
        return [Path(value)]
    return [Path(str(v)) for v in value]
