"""A run folder that holds files is never overwritten by accident.

Every Hydra entry point composes ``conf/run_folder.yaml``, which registers :class:`RunFolderGuard`. Hydra calls it
before it writes anything into the run folder (``.hydra/``, the log): it runs the entry point's own config check (a
bad value or an unknown key is refused with the folder untouched), then refuses a folder that already holds files
unless the run continues that folder's checkpoint (``resume=<folder>/checkpoint.pt``) or ``overwrite=true`` says to
replace them, and names a folder that cannot be written.
"""

from __future__ import annotations

import copy
import importlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hydra.core.hydra_config import HydraConfig
from hydra.experimental.callback import Callback
from omegaconf import DictConfig, open_dict

#: config name -> the entry point's config check (``module:function``); the experiments share one
VALIDATORS = {
    "train": "uav_torchrl.train:validate",
    "evaluate": "uav_torchrl.evaluate:validate",
    "rollout": "uav_torchrl.rollout:validate",
    "explain": "uav_torchrl.explain:validate",
    "prediction": "uav_torchrl.experiments.prediction:validate",
}
EXPERIMENT_VALIDATOR = "uav_torchrl.experiments.common:validate_experiment"


def validator(config_name: str) -> Callable[[Any], None]:
    """The config check of the entry point whose primary config is ``config_name``."""
    module, name = VALIDATORS.get(config_name, EXPERIMENT_VALIDATOR).split(":")
    return getattr(importlib.import_module(module), name)


def refuse(message: str) -> None:
    """Stop the command with one line on stderr and exit status 1 (nothing written)."""
    raise SystemExit(f"error: {message}")


def check_folder(folder: Path, key: str, overwrite: bool, resume: str | None = None, can_resume: bool = False) -> None:
    """Refuse ``folder`` if it holds files, unless ``overwrite`` or it is the folder of the ``resume`` checkpoint;
    then refuse it if it cannot be created or written. ``key`` names the setting that chose the folder;
    ``can_resume``: the entry point has a ``resume`` key (the message offers it)."""
    if folder.is_dir() and any(folder.iterdir()) and not overwrite:
        if resume and Path(resume).resolve().parent == folder.resolve():
            return  # the run continues this folder's own checkpoint
        way = f"pass resume={folder}/checkpoint.pt to continue it, " if can_resume else ""
        refuse(f"{key}={str(folder)!r}: holds a run already; {way}choose another folder, or pass overwrite=true")
    existing = folder  # the folder, or the nearest ancestor that exists (Hydra creates the rest)
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        refuse(f"{key}={str(folder)!r}: cannot create the run folder ({str(existing)!r} is a file)")
    if not os.access(existing, os.W_OK | os.X_OK):
        refuse(f"{key}={str(folder)!r}: cannot write the run folder ({str(existing)!r} is not writable)")


class RunFolderGuard(Callback):
    """Hydra callback: the entry point's config check and the run-folder checks before anything is written."""

    def on_run_start(self, config: DictConfig, config_name: str | None = None, **kwargs: Any) -> None:
        HydraConfig.instance().set_config(config)  # as run_job does next: ${hydra:...} and the run dir resolve
        task = copy.deepcopy(config)
        with open_dict(task):
            del task["hydra"]
        try:
            validator(str(config_name))(task)
        except ValueError as err:
            refuse(str(err))
        folder = Path(str(config.hydra.run.dir))
        resume = config["resume"] if "resume" in config else None  # (a training only)
        check_folder(folder, "hydra.run.dir", bool(config.overwrite), resume, "resume" in config)

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        check_folder(Path(str(config.hydra.sweep.dir)), "hydra.sweep.dir", bool(config.overwrite))
