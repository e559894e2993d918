"""Everything one training run builds (env with the GP fill and state transforms, actor, critic, loss, optimisers,
replay buffers) and carries between collection batches."""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch
from omegaconf import DictConfig, OmegaConf
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from uav_torchrl.algos import make_actor, make_critic, make_env, make_exploration
from uav_torchrl.algos.factory import critic_params, make_algo_loss
from uav_torchrl.envs import EnvConfig
from uav_torchrl.predict import AccelerationDataset, make_fill, make_predictor, predict_config
from uav_torchrl.training.update import UPDATE_DIAGNOSTICS, collect_demonstrations, make_adam
from uav_torchrl.validation import resolve_device


class Stopwatch:
    """Seconds spent inside a module's forward (forward hooks): the policy's share of collection."""

    def __init__(self, module: torch.nn.Module, seconds: float = 0.0) -> None:
        self.seconds, self._t = seconds, 0.0  # seconds: a resumed run's count so far
        module.register_forward_pre_hook(lambda *_: self._start())
        module.register_forward_hook(lambda *_: self._stop())

    def _start(self) -> None:
        self._t = time.perf_counter()

    def _stop(self) -> None:
        self.seconds += time.perf_counter() - self._t


@dataclass
class Run:
    """Everything one training run builds and carries between collection batches (see :func:`train`)."""

    cfg: DictConfig
    out: Path
    env_config: EnvConfig
    config: dict[str, Any]  # the algo/env/state/predict sections a checkpoint must match
    fill: Any  # the GP fill transform (Sec 3.3) or None
    env: Any
    actor: torch.nn.Module
    critic: torch.nn.Module
    start_actor: torch.nn.Module  # the policy training starts from (KbDDPG: the prior)
    loss: Any
    updater: Any
    explore: Any
    opt_actor: torch.optim.Optimizer
    opt_critic: torch.optim.Optimizer
    buffer: Any
    demos: Any = None
    n_demo: int = 0
    rows: list[dict[str, float]] = field(default_factory=list)
    evals: list[dict[str, float]] = field(default_factory=list)
    frames: int = 0
    updates: int = 0
    update_carry: float = 0.0
    losses: dict[str, float] = field(default_factory=lambda: {"loss_value": math.nan, "loss_actor": math.nan})
    diag_sum: dict[str, float] = field(default_factory=lambda: dict.fromkeys(UPDATE_DIAGNOSTICS, 0.0))
    diag_n: int = 0
    clock: dict[str, float] = field(default_factory=lambda: {"collect_s": 0.0, "update_s": 0.0, "eval_s": 0.0})
    # a resumed run's timing continues the checkpoint's: wall and policy seconds before this process, the
    # first episode the timing covers (> 1 only for a checkpoint written before timing was checkpointed)
    wall_before: float = 0.0
    policy_before: float = 0.0
    timed_from_episode: int = 1
    started: float = 0.0  # perf_counter() when this process's training loop began
    policy_clock: Any = None  # Stopwatch on the exploration policy, from policy_before on
    logger: Any = None
    store_anchor: bool = False  # pi0(s) goes into the buffer (KbDDPG's prior anchor; not in older resumed buffers)
    collector: Any = None  # the TorchRL Collector: its carried observation is part of a checkpoint
    ret: torch.Tensor | None = None  # per world: the reward and tracking steps of the episode in progress
    track: torch.Tensor | None = None
    checkpoint_due: bool = False  # a checkpoint_every-th episode ended in this batch: checkpoint after it

    @property
    def algo(self) -> DictConfig:
        return self.cfg.algo

    def wall(self) -> float:
        """Training wall seconds so far, the resumed-from run's included."""
        return self.wall_before + time.perf_counter() - self.started


def training_env(cfg: DictConfig) -> tuple[EnvConfig, dict[str, Any], Any, torch.device, Any]:
    """(env config, the config sections as trained, the GP fill or None, device, the env with the fill and state
    transforms) of a training config; the global seed is set first."""
    torch.manual_seed(int(cfg.seed))
    env_config = EnvConfig.from_any(cfg.env)
    config = {k: OmegaConf.to_container(cfg[k], resolve=True) for k in ("algo", "env", "state")}
    config["predict"] = predict_config(cfg.predict) if cfg.use_predictor else None
    fill = None
    if config["predict"] is not None:  # Sec 3.3: GP fill, refitted between episodes on the data so far
        p = config["predict"]
        fill = make_fill(make_predictor(p, int(cfg.seed)), AccelerationDataset(p["w"], p["m"], p["max_episodes"]), p)
    device = resolve_device("device", cfg.device)
    env = make_env(env_config, config["state"], int(cfg.num_envs), int(cfg.seed), fill, device=device)
    return env_config, config, fill, device, env


def build_run(cfg: DictConfig, out: Path) -> Run:
    """Env (with the GP fill and state transforms), actor, critic, loss, optimisers and replay buffers."""
    algo = cfg.algo
    env_config, config, fill, device, env = training_env(cfg)
    actor, critic = make_actor(algo, env).to(device), make_critic(algo, env).to(device)
    start_actor = copy.deepcopy(actor)
    loss, updater = make_algo_loss(actor, critic, algo)
    explore = make_exploration(actor, env, algo)
    betas = tuple(float(b) for b in algo.betas)
    adam = str(cfg.adam)
    opt_actor = make_adam(loss.actor_network_params.flatten_keys().values(), algo.lr_actor, betas, adam)
    opt_critic = make_adam(critic_params(loss).flatten_keys().values(), algo.lr_critic, betas, adam)
    buffer = TensorDictReplayBuffer(
        storage=LazyTensorStorage(int(cfg.buffer_size), device=device), batch_size=int(cfg.batch_size)
    )
    demos, n_demo = None, 0
    if algo.name == "ddpgfd":
        demos = TensorDictReplayBuffer(storage=LazyTensorStorage(int(cfg.buffer_size), device=device))
        demos.extend(collect_demonstrations(env, int(algo.demo_episodes), int(cfg.buffer_size)))
        n_demo = max(1, round(float(algo.demo_ratio) * int(cfg.batch_size)))
        buffer = TensorDictReplayBuffer(
            storage=LazyTensorStorage(int(cfg.buffer_size), device=device), batch_size=int(cfg.batch_size) - n_demo
        )
    return Run(
        cfg, out, env_config, config, fill, env, actor, critic, start_actor, loss, updater, explore,
        opt_actor, opt_critic, buffer, demos, n_demo,
    )  # fmt: skip
