"""Train a DDPG-family agent (Algorithm 1): ``python -m uav_torchrl.train algo=kbddpg env.size=200``.

One readable loop: collect ``frames_per_batch`` steps with the exploring actor (TorchRL ``Collector``),
store them in a uniform replay buffer, do one DDPG update per collected step (critic, then actor, then
the soft target update), and log one CSV row per finished episode. Writes ``episodes.csv``, the final
``actor.pt`` (the weight average with ``algo.actor_average`` > 0) / ``critic.pt`` and a Figure 11/12-style
``training.png`` to the Hydra output folder.
"""

from __future__ import annotations

import contextlib
import copy
import csv
import json
import math
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import hydra
import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase
from torchrl.collectors import Collector
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from tqdm import tqdm

from uav_torchrl.algos import (
    TrainedAgent,
    check_same_config,
    load_checkpoint,
    make_actor,
    make_critic,
    make_env,
    make_exploration,
    save_checkpoint,
)
from uav_torchrl.algos.averaging import make_average, update_average
from uav_torchrl.algos.checkpoint import CHECKPOINT_FORMAT, buffer_state, load_buffer_state, refuse_policy_only
from uav_torchrl.algos.diagnostics import DIAGNOSTIC_FIELDS, held_out_diagnostics
from uav_torchrl.algos.factory import (
    OBS,
    PRIVILEGED,
    bound_stats,
    capture_actions,
    critic_params,
    critic_privileged,
    loss_parts,
    make_algo_loss,
    sync_critic,
)
from uav_torchrl.algos.nstep import STEPS_KEY, n_step_transitions
from uav_torchrl.baselines import PriorPolicy
from uav_torchrl.envs import EnvConfig
from uav_torchrl.evaluate import COMPARE_FIELDS, compare_to_start
from uav_torchrl.files import atomic_torch_save, pyplot, remove_stale_temps, save_figure, write_json
from uav_torchrl.predict import AccelerationDataset, make_fill, make_predictor, predict_config
from uav_torchrl.schema import validate_config
from uav_torchrl.validation import (
    Check,
    boolean,
    choice,
    device,
    integer,
    number,
    path_or_null,
    resolve_device,
)

CONF_DIR = str(Path(__file__).resolve().parent.parent / "conf")
LOG_FIELDS = (
    "episode",
    "reward",
    "collision",
    "tracking_steps",
    "coverage",
    "entropy",
    "length",
    "loss_value",
    "loss_actor",
    "env_steps_per_s",
    "q_pred",
    "q_target",
    "actor_grad_norm",
    "zero_grad_share",
)
#: per-update diagnostics, logged per episode as their mean over the updates since the previous row
UPDATE_DIAGNOSTICS = ("q_pred", "q_target", "actor_grad_norm", "zero_grad_share")
#: what the replay buffer keeps of a transition: all DDPGLoss reads (the raw env keys, e.g. the 100-point
#: UAV history, would make a 100k buffer and its checkpoint ~15x larger)
BUFFER_KEYS = (OBS, "action", ("next", OBS), ("next", "reward"), ("next", "done"), ("next", "terminated"))
EVAL_FIELDS = ("coverage", "search_success_rate", "tracking_steps", "collision_rate", "episode_reward")
#: held-out diagnostics logged beside each evaluation (uav_torchrl.algos.diagnostics)
DIAG_EPISODES, DIAG_SEED = 8, 90_000
LOGGERS = ("csv", "tensorboard", "wandb", "none")
#: torch.optim.Adam implementations (``adam=``): fused (one kernel, ~4x faster steps on this CPU), foreach, for_loop
ADAM_IMPLS = ("fused", "foreach", "for_loop")
#: KbDDPG's prior anchor pi0(s), computed once per stored transition rather than once per update
ANCHOR_KEY = "anchor_action"


def make_adam(params, lr: float, betas: tuple[float, ...], impl: str = "fused") -> torch.optim.Adam:
    """Adam (Table 1 l and beta) with the chosen implementation; same update rule, different kernels."""
    kw = {"fused": {"fused": True}, "foreach": {"foreach": True}, "for_loop": {"foreach": False}}[impl]
    return torch.optim.Adam(params, lr=lr, betas=betas, **kw)


#: every run key of conf/train.yaml and its check (tests/test_bad_inputs.py holds a bad value for each)
TRAIN_KEYS: dict[str, Check] = {
    "episodes": integer(1),
    "num_envs": integer(1),
    "seed": integer(0),
    "frames_per_batch": integer(1),
    "updates_per_frame": number(0, 64),
    "batch_size": integer(1),
    "device": device,
    "adam": choice(*ADAM_IMPLS),
    "buffer_size": integer(1),
    "warmup_frames": integer(0),
    "checkpoint_every": integer(1),
    "resume": path_or_null,
    "use_predictor": boolean,
    "eval_every": integer(0),
    "eval_episodes": integer(1),
    "eval_suite_seed": integer(0),
    "final_eval_episodes": integer(0),
    "logger": choice(*LOGGERS),
    "wandb_online": boolean,
    "progress": boolean,
    "flush_denormal": boolean,
}


def flush_denormals_on() -> bool:
    """Whether this thread flushes float32 denormals to zero now (FTZ/DAZ: 1e-40 does not survive a cast)."""
    return float(torch.tensor(1e-40, dtype=torch.float32)) == 0.0


@contextlib.contextmanager
def flush_denormals(enabled: bool) -> Iterator[None]:
    """``torch.set_flush_denormal(enabled)`` for the block, the previous setting restored after. Training with
    it: the Adam moments of the critic's dead ReLU units (gradients 0 from then on) decay through the float32
    denormal range, where the CPU is slow (fused Adam 0.2 -> 1.1 ms per step in a profiled run); flushing them
    to 0 left the per-episode log of a 100-episode run unchanged (docs/performance.md)."""
    before = flush_denormals_on()
    torch.set_flush_denormal(bool(enabled))
    try:
        yield
    finally:
        torch.set_flush_denormal(before)


def validate(cfg: DictConfig) -> None:
    """One ValueError naming the first bad training key (run keys, then env/state/predict/algo)."""
    validate_config(cfg, TRAIN_KEYS)
    if cfg.batch_size > cfg.buffer_size:
        raise ValueError(f"batch_size={cfg.batch_size}: larger than buffer_size={cfg.buffer_size}")
    if critic_privileged(cfg.algo) and not int(cfg.env.privileged_blocks):
        raise ValueError("algo.critic_privileged=True: needs env.privileged_blocks > 0 (the env emits privileged_obs)")
    if critic_privileged(cfg.algo) and str(cfg.algo.get("loss", "ddpg")) == "td3":
        raise ValueError(
            "algo.critic_privileged=True: not with algo.loss=td3 (TorchRL's TD3Loss gives the critic the actor's keys)"
        )


def buffer_keys(algo: DictConfig) -> tuple:
    """What a stored transition holds: with n-step targets also their length k (``steps_to_next_obs``),
    with an asymmetric critic also ``privileged_obs`` (now and next)."""
    keys = BUFFER_KEYS + ((STEPS_KEY,) if int(algo.get("n_step", 1)) > 1 else ())
    return keys + ((PRIVILEGED, ("next", PRIVILEGED)) if critic_privileged(algo) else ())


def to_transitions(data: TensorDictBase, algo: DictConfig) -> TensorDictBase:
    """A ``[worlds, time]`` batch as the flat transitions the replay buffer stores (n-step ones if
    ``algo.n_step`` > 1)."""
    n_step = int(algo.get("n_step", 1))
    if n_step > 1:
        data = n_step_transitions(data, float(algo.gamma), n_step)
    return data.reshape(-1).select(*buffer_keys(algo))


def collect_demonstrations(env, episodes: int, max_frames: int, algo: DictConfig) -> TensorDictBase:
    """Transitions of the prior policy (the demonstrator of DDPGfD here), ``episodes`` per world."""
    prior = PriorPolicy(omega_max=env.base_env.config.omega_max)
    data = env.rollout(env.base_env.config.max_steps * episodes, prior, break_when_any_done=False)
    return to_transitions(data, algo)[:max_frames]


def update(
    loss,
    updater,
    opt_actor,
    opt_critic,
    batch: TensorDictBase,
    demo: TensorDictBase | None,
    bc_weight: float,
    train_actor: bool = True,
    reward_scale: float = 1.0,
    anchor: torch.nn.Module | None = None,
    anchor_weight: float = 0.0,
) -> dict[str, float]:
    """One DDPG update (critic and actor, then the soft target update); DDPGfD adds a behaviour-cloning
    term on the demonstration part of the batch. The actor loss sees the critic detached (DDPGLoss) and
    the critic loss uses the target actor, so the summed backward gives each its own gradient.
    ``train_actor=False`` updates the critic only (the actor-delay warm-up). ``reward_scale`` multiplies
    the rewards the critic learns from (the logged episode rewards are not scaled). With ``anchor_weight``
    > 0 the actor loss becomes -Q / mean|Q| + anchor_weight * mean (pi(s) - anchor(s))^2 (TD3+BC's
    normalisation): the actor stays near ``anchor`` (KbDDPG's starting actor, i.e. the prior) where the
    critic's gradient is weak.

    Returns the losses and the diagnostics of this batch: mean predicted and target Q, the actor's
    gradient norm and the share of the batch whose actor gradient the action bound zeroed."""
    if demo is not None:  # collector data carry extra keys (trajectory ids): keep the shared ones
        keys = sorted(set(batch.keys(True, True)) & set(demo.keys(True, True)), key=str)
        batch = torch.cat((batch.select(*keys), demo.select(*keys)), dim=0)
    if reward_scale != 1.0:
        batch.set(("next", "reward"), batch.get(("next", "reward")) * reward_scale)
    value_loss, meta = loss_parts(loss).value(batch)
    opt_critic.zero_grad()
    opt_actor.zero_grad()
    grad_norm = math.nan
    if train_actor:
        with capture_actions(loss.actor_network) as pred:  # pi(s) as the actor loss computed it
            actor_loss, _ = loss_parts(loss).actor(batch)
        if demo is not None:
            demo_pred = loss.actor_network(demo.select(OBS).clone())["action"]
            actor_loss = actor_loss + bc_weight * ((demo_pred - demo["action"]) ** 2).mean()
        if anchor is not None and anchor_weight > 0:
            if ANCHOR_KEY in batch.keys():  # stored with the transition (train())
                target = batch.get(ANCHOR_KEY)
            else:
                with torch.no_grad():
                    target = anchor(batch.select(OBS).clone())["action"]
            q_scale = meta["pred_value"].detach().abs().mean().clamp(min=1e-6)
            actor_loss = actor_loss / q_scale + anchor_weight * ((pred[0] - target) ** 2).mean()
        # one backward before either step: the actor loss reads the critic's weights (detached, same
        # storage), so an in-place critic step first would invalidate its graph
        (value_loss + actor_loss).backward()
        grads = [p.grad for g in opt_actor.param_groups for p in g["params"] if p.grad is not None]
        grad_norm = float(torch.linalg.vector_norm(torch.stack([g.norm() for g in grads]))) if grads else 0.0
        opt_critic.step()
        opt_actor.step()
    else:  # critic only (the actor delay, TD3's policy delay): no actor loss is computed
        actor_loss = torch.full((), math.nan)
        value_loss.backward()
        opt_critic.step()
    updater.step()
    stats = bound_stats(loss.actor_network)
    return {
        "loss_value": float(value_loss.detach()),
        "loss_actor": float(actor_loss.detach()),
        "q_pred": float(meta["pred_value"].detach().mean()),
        "q_target": float(meta["target_value"].detach().mean()),
        "actor_grad_norm": grad_norm,
        "zero_grad_share": stats["blocked"] if stats is not None and train_actor else math.nan,
    }


def make_logger(cfg: DictConfig, out: Path):
    """The TorchRL logger named by ``logger`` (None for ``none``); wandb runs offline unless
    ``wandb_online``. A missing optional package is one ValueError naming the key."""
    kind = str(cfg.logger)
    if kind == "none":
        return None
    from torchrl.record.loggers import get_logger

    try:
        return get_logger(
            kind,
            logger_name=str(out / "logs"),
            experiment_name=f"{cfg.algo.name}_seed{cfg.seed}",
            wandb_kwargs={"offline": not bool(cfg.wandb_online), "project": "uav-torchrl"},
        )
    except (ImportError, ModuleNotFoundError) as err:
        hint = "pip install 'uav-torchrl[logging]'"
        raise ValueError(f"logger={kind!r}: needs an optional package: {hint} ({err})") from err


class _Stopwatch:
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
    policy_clock: Any = None  # _Stopwatch on the exploration policy, from policy_before on
    logger: Any = None
    average: torch.nn.Module | None = None  # algo.actor_average > 0: the EMA of the actor's weights (algos.averaging)
    store_anchor: bool = False  # pi0(s) goes into the buffer (KbDDPG's prior anchor; not in older resumed buffers)
    collector: Any = None  # the TorchRL Collector: its carried observation is part of a checkpoint
    ret: torch.Tensor | None = None  # per world: the reward and tracking steps of the episode in progress
    track: torch.Tensor | None = None
    checkpoint_due: bool = False  # a checkpoint_every-th episode ended in this batch: checkpoint after it

    @property
    def algo(self) -> DictConfig:
        return self.cfg.algo

    @property
    def product(self) -> torch.nn.Module:
        """The actor the run hands on (periodic and final evaluations, checkpoint agent): the averaged one when
        ``algo.actor_average`` > 0, else the last."""
        return self.average if self.average is not None else self.actor

    def wall(self) -> float:
        """Training wall seconds so far, the resumed-from run's included."""
        return self.wall_before + time.perf_counter() - self.started


def build_run(cfg: DictConfig, out: Path) -> Run:
    """Env (with the GP fill and state transforms), actor, critic, loss, optimisers and replay buffers."""
    validate(cfg)
    algo = cfg.algo
    torch.manual_seed(int(cfg.seed))
    env_config = EnvConfig.from_any(cfg.env)
    config = {k: OmegaConf.to_container(cfg[k], resolve=True) for k in ("algo", "env", "state")}
    config["predict"] = predict_config(cfg.predict) if cfg.use_predictor else None
    fill = None
    if config["predict"] is not None:  # Sec 3.3: GP fill, refitted between episodes on the data so far
        p = config["predict"]
        fill = make_fill(make_predictor(p, int(cfg.seed)), AccelerationDataset(p["w"], p["m"], p["max_episodes"]), p)
    device = resolve_device("device", cfg.get("device", "cpu"))
    env = make_env(env_config, config["state"], int(cfg.num_envs), int(cfg.seed), fill, device=device)
    actor, critic = make_actor(algo, env).to(device), make_critic(algo, env).to(device)
    start_actor = copy.deepcopy(actor)
    loss, updater = make_algo_loss(actor, critic, algo)
    explore = make_exploration(actor, env, algo)
    betas = tuple(float(b) for b in algo.betas)
    adam = str(cfg.get("adam", "fused"))
    opt_actor = make_adam(loss.actor_network_params.flatten_keys().values(), algo.lr_actor, betas, adam)
    opt_critic = make_adam(critic_params(loss).flatten_keys().values(), algo.lr_critic, betas, adam)
    buffer = TensorDictReplayBuffer(
        storage=LazyTensorStorage(int(cfg.buffer_size), device=device), batch_size=int(cfg.batch_size)
    )
    demos, n_demo = None, 0
    if algo.name == "ddpgfd":
        demos = TensorDictReplayBuffer(storage=LazyTensorStorage(int(cfg.buffer_size), device=device))
        demos.extend(collect_demonstrations(env, int(algo.demo_episodes), int(cfg.buffer_size), algo))
        n_demo = max(1, round(float(algo.demo_ratio) * int(cfg.batch_size)))
        buffer = TensorDictReplayBuffer(
            storage=LazyTensorStorage(int(cfg.buffer_size), device=device), batch_size=int(cfg.batch_size) - n_demo
        )
    run = Run(
        cfg, out, env_config, config, fill, env, actor, critic, start_actor, loss, updater, explore,
        opt_actor, opt_critic, buffer, demos, n_demo,
    )  # fmt: skip
    run.average = make_average(actor, float(algo.get("actor_average", 0.0)))
    return run


def restore(run: Run, path: str) -> dict[str, Any]:
    """Load a checkpoint into ``run`` (networks, targets, optimisers, buffers, noise, GP, logs, counters);
    returns it: the global RNG and the GP data are set after the collector exists (:func:`train`)."""
    state = load_checkpoint(path, str(run.algo.name))
    refuse_policy_only(state, path, "resume", "replay buffer, optimisers or critic to resume from")
    check_same_config(state, run.config, path)
    try:
        run.loss.load_state_dict(state["loss"])
        run.opt_actor.load_state_dict(state["opt_actor"])
        run.opt_critic.load_state_dict(state["opt_critic"])
        load_buffer_state(run.buffer, state["buffer"])
        if run.demos is not None:
            load_buffer_state(run.demos, state["demos"])
        run.explore[1].load_state_dict(state["noise"])
        if run.average is not None:
            run.average.load_state_dict(state["actor_average"])
        if run.fill is not None:
            run.fill.predictor.load_state_dict(state["predictor"])
            state["gp_dataset"] = AccelerationDataset.from_state_dict(state["gp_data"])
    except (RuntimeError, KeyError, ValueError, TypeError) as err:
        raise ValueError(f"resume={path!r}: checkpoint does not fit this config ({err})") from err
    run.rows, run.evals = list(state["rows"]), list(state["evals"])
    run.frames, run.updates = int(state["frames"]), state["updates"]
    if len(run.rows) > int(run.cfg.episodes):
        raise ValueError(f"episodes={run.cfg.episodes}: the checkpoint {path!r} already holds {len(run.rows)} episodes")
    # the env generator as it was before the reset that drew the worlds in play at the checkpoint: the collector's
    # first reset draws them again; the saved episodes in progress then replace them (a checkpoint without them:
    # those episodes restart)
    run.env.base_env._generator.set_state(state.get("env_rng_before_reset", state["env_rng"]))
    run.update_carry = float(state.get("update_carry", 0.0))
    clock = state.get("clock")
    if clock is not None:
        run.clock = {k: float(clock[k]) for k in run.clock}
        run.wall_before, run.policy_before = float(clock["wall_s"]), float(clock["policy_s"])
        run.timed_from_episode = int(clock.get("timed_from_episode", 1))
    else:  # written before timing was checkpointed: timing.json covers only the episodes run from here
        run.timed_from_episode = len(run.rows) + 1
    return state


def collection_state(run: Run) -> dict[str, Any]:
    """What the episodes in progress need to go on exactly after a resume (written between collection batches):
    the collector's carried observation, every world's state and the env's generators, the GP fill's episodes,
    the per-world reward and tracking sums, and the update diagnostics not yet logged."""
    fill = run.fill
    return {
        "carrier": run.collector._carrier.clone(),  # TorchRL keeps the next step's input here between batches
        "env": run.env.base_env.world_state(),
        "fill": fill.episode_state() if fill is not None else None,
        "ret": run.ret.clone(),
        "track": run.track.clone(),
        "losses": dict(run.losses),
        "diag_sum": dict(run.diag_sum),
        "diag_n": run.diag_n,
    }


def load_collection_state(run: Run, state: dict[str, Any]) -> None:
    """Put :func:`collection_state` back into a freshly built run whose collector has made its first reset."""
    device = run.ret.device
    run.collector._carrier = state["carrier"].to(device)
    run.env.base_env.load_world_state(state["env"])
    if run.fill is not None:
        run.fill.load_episode_state(state["fill"])
    run.ret, run.track = state["ret"].to(device), state["track"].to(device)
    run.losses, run.diag_sum, run.diag_n = dict(state["losses"]), dict(state["diag_sum"]), int(state["diag_n"])


def save_run(run: Run) -> None:
    """``checkpoint.pt``: everything :func:`restore` reads, written atomically between collection batches."""
    fill, env = run.fill, run.env
    save_checkpoint(
        run.out / "checkpoint.pt",
        {
            "format": CHECKPOINT_FORMAT,
            "algo": str(run.algo.name),
            "config": run.config,
            "rows": run.rows,
            "evals": run.evals,
            "frames": run.frames,
            "updates": run.updates,
            "actor": run.actor.state_dict(),
            "actor_average": run.average.state_dict() if run.average is not None else None,
            "loss": run.loss.state_dict(),
            "opt_actor": run.opt_actor.state_dict(),
            "opt_critic": run.opt_critic.state_dict(),
            "buffer": buffer_state(run.buffer),
            "demos": buffer_state(run.demos) if run.demos is not None else None,
            "noise": run.explore[1].state_dict(),
            "predictor": fill.predictor.state_dict() if fill is not None else None,
            "gp_data": fill.dataset.state_dict() if fill is not None else None,
            "gp_since_fit": fill._since_fit if fill is not None else 0,
            "rng": torch.get_rng_state(),
            "cuda_rng": torch.cuda.get_rng_state_all() if torch.cuda.is_available() else None,
            "collection": collection_state(run),
            "env_rng": env.base_env._generator.get_state(),
            "env_rng_before_reset": env.base_env.rng_before_reset,
            "update_carry": run.update_carry,
            "clock": {
                **run.clock,
                "wall_s": run.wall(),
                "policy_s": run.policy_clock.seconds,
                "timed_from_episode": run.timed_from_episode,
            },
        },
    )


EVAL_CSV_FIELDS = (
    "episode",
    *(f"{k}{s}" for k in EVAL_FIELDS for s in ("", "_ci_low", "_ci_high")),
    *DIAGNOSTIC_FIELDS,
)


def start_logs(run: Run) -> None:
    """episodes.csv and eval.csv rewritten from the (resumed) logs, the resolved config, the TorchRL logger."""
    out = run.out
    out.mkdir(parents=True, exist_ok=True)
    remove_stale_temps(out)  # a run killed mid-write (e.g. of checkpoint.pt) left its temp file here
    (out / "resolved_config.yaml").write_text(OmegaConf.to_yaml(run.cfg, resolve=True))
    for name, fields, rows in (("episodes.csv", LOG_FIELDS, run.rows), ("eval.csv", EVAL_CSV_FIELDS, run.evals)):
        with open(out / name, "w", newline="") as f:  # never half a row
            writer = csv.writer(f)
            writer.writerow(fields)
            writer.writerows([r.get(k, math.nan) for k in fields] for r in rows)
    run.logger = make_logger(run.cfg, out)


def evaluate_now(run: Run) -> None:
    """Fixed evaluation suite (uav_torchrl.evaluate) and the held-out diagnostics on the current actor."""
    from uav_torchrl.evaluate import evaluate_policy

    t0 = time.perf_counter()
    cfg, fill, logger, step = run.cfg, run.fill, run.logger, len(run.rows)
    gp = fill.predictor.state_dict() if fill is not None else None
    agent = TrainedAgent(run.product, run.config["state"], run.config["predict"], gp)
    summary, _ = evaluate_policy(
        "trained", run.env_config, int(cfg.eval_episodes), suite_seed=int(cfg.eval_suite_seed), agent=agent
    )
    row: dict[str, float] = {"episode": step}
    for k in EVAL_FIELDS:
        row[k], row[f"{k}_ci_low"], row[f"{k}_ci_high"] = (summary[k][s] for s in ("mean", "ci_low", "ci_high"))
        if logger is not None:
            logger.log_scalar(f"eval/{k}", row[k], step=step)
    sync_critic(run.loss, run.critic)
    diag = held_out_diagnostics(
        run.product,
        run.critic,
        agent,
        run.env_config,
        DIAG_EPISODES,
        DIAG_SEED,
        float(run.algo.gamma),
        num_windows=int(cfg.state.num_windows),
        reward_scale=float(run.algo.get("reward_scale", 1.0)),
        start=run.start_actor if run.algo.name == "kbddpg" else None,  # KbDDPG: pi0 is its compiled prior
    )
    row.update(diag)
    if logger is not None:
        for k, v in diag.items():
            logger.log_scalar(f"diagnostics/{k}", v, step=step)
    run.evals.append(row)
    with open(run.out / "eval.csv", "a", newline="") as f:
        csv.writer(f).writerow([row[k] for k in EVAL_CSV_FIELDS])
    run.clock["eval_s"] += time.perf_counter() - t0


def store(run: Run, data: TensorDictBase) -> None:
    """The batch's transitions into the replay buffer (with KbDDPG's prior anchor pi0(s) where it is used)."""
    stored = to_transitions(data, run.algo)
    if run.store_anchor:
        with torch.no_grad():
            stored.set(ANCHOR_KEY, run.start_actor(stored.select(OBS).clone())["action"])
    run.buffer.extend(stored)
    run.frames += data.numel()
    run.explore[1].step(data.numel())


def update_round(run: Run, new_frames: int) -> None:
    """``updates_per_frame`` updates per new frame (fractions carry over) once the warm-up is collected."""
    cfg, algo = run.cfg, run.algo
    if len(run.buffer) < max(int(cfg.warmup_frames), int(cfg.batch_size)):
        return
    actor_from = int(cfg.warmup_frames) + int(algo.get("actor_delay_frames", 0))
    policy_delay = int(algo.get("policy_delay", 1))
    run.update_carry += new_frames * float(cfg.updates_per_frame)
    for _ in range(int(run.update_carry)):
        demo = run.demos.sample(run.n_demo) if run.demos is not None else None  # before the batch: RNG order
        result = update(
            run.loss,
            run.updater,
            run.opt_actor,
            run.opt_critic,
            run.buffer.sample(),
            demo,
            float(algo.get("bc_weight", 0.0)),
            train_actor=run.frames >= actor_from and run.updates % policy_delay == 0,
            reward_scale=float(algo.get("reward_scale", 1.0)),
            anchor=run.start_actor,
            anchor_weight=float(algo.get("prior_weight", 0.0)),
        )
        if run.average is not None:
            update_average(run.average, run.actor, float(algo.actor_average))
        run.losses = {k: result[k] for k in ("loss_value", "loss_actor")}
        for k in UPDATE_DIAGNOSTICS:
            run.diag_sum[k] += result[k]
        run.diag_n += 1
        run.updates += 1
    run.update_carry -= int(run.update_carry)


def log_episode(
    run: Run, nxt: TensorDictBase, w: int, t: int, ret: float, track: float, env_steps_per_s: float
) -> None:
    """One row of episodes.csv (and the logger) for world ``w``'s episode that ended at column ``t``;
    then the periodic evaluation when it is due (and the checkpoint after the batch)."""
    cfg = run.cfg
    d_n, d_sum = run.diag_n, run.diag_sum
    row = {
        "episode": len(run.rows) + 1,
        "reward": ret,
        "collision": float(nxt["terminated"][w, t, 0]),
        "tracking_steps": track,
        "coverage": float(nxt["coverage"][w, t, 0]),
        "entropy": float(nxt["entropy"][w, t, 0]),
        "length": float(nxt["step_count"][w, t, 0]),
        **run.losses,
        "env_steps_per_s": env_steps_per_s,
        **{k: d_sum[k] / d_n if d_n else math.nan for k in UPDATE_DIAGNOSTICS},
    }
    run.diag_sum, run.diag_n = dict.fromkeys(UPDATE_DIAGNOSTICS, 0.0), 0
    run.rows.append(row)
    with open(run.out / "episodes.csv", "a", newline="") as f:
        csv.writer(f).writerow([row[k] for k in LOG_FIELDS])
    if run.logger is not None:
        for k in LOG_FIELDS[1:]:
            run.logger.log_scalar(f"train/{k}", row[k], step=len(run.rows))
    if int(cfg.eval_every) and len(run.rows) % int(cfg.eval_every) == 0:
        evaluate_now(run)
    if len(run.rows) % int(cfg.checkpoint_every) == 0:
        run.checkpoint_due = True  # written after this batch, where the whole collection state is at hand


def finish(run: Run) -> None:
    """Networks, timing.json, training.png and the start-vs-trained suite comparison (after the final checkpoint)."""
    cfg, out, clock = run.cfg, run.out, run.clock
    wall, policy_seconds = run.wall(), run.policy_clock.seconds
    sync_critic(run.loss, run.critic)
    for name, module in (("actor.pt", run.product), ("critic.pt", run.critic)):
        atomic_torch_save(module.state_dict(), out / name)
    env_s = clock["collect_s"] - policy_seconds
    timing = {
        "wall_s": wall,
        "env_transforms_gp_s": env_s,
        "policy_inference_s": policy_seconds,
        "update_s": clock["update_s"],
        "eval_s": clock["eval_s"],
        "env_share_of_training": env_s / max(wall - clock["eval_s"], 1e-9),
        "frames": run.frames,
        "updates": run.updates,
        "timed_from_episode": run.timed_from_episode,  # 1: the whole run, across any resumes
    }
    write_json(out / "timing.json", timing)
    plot_training(run.rows, out / "training.png", str(run.algo.name))
    if int(cfg.final_eval_episodes):  # the same (final) GP predictor behind both: only the actor differs
        gp = run.fill.predictor.state_dict() if run.fill is not None else None
        agents = [
            TrainedAgent(a, run.config["state"], run.config["predict"], gp) for a in (run.start_actor, run.product)
        ]
        result = compare_to_start(*agents, run.env_config, int(cfg.final_eval_episodes), int(cfg.eval_suite_seed))
        write_json(out / "before_after.json", result)


def train(cfg: DictConfig, out: Path) -> list[dict[str, float]]:
    """Run the configured training (Algorithm 1): collect, store, update, log; returns the per-episode rows.
    With ``flush_denormal`` (default) float32 denormals are flushed to zero while it runs (:func:`flush_denormals`)."""
    with flush_denormals(bool(cfg.get("flush_denormal", True))):
        return _train(cfg, out)


def _train(cfg: DictConfig, out: Path) -> list[dict[str, float]]:
    run = build_run(cfg, out)
    state = restore(run, str(cfg.resume)) if cfg.get("resume") else None
    anchored = float(cfg.algo.get("prior_weight", 0.0)) > 0
    run.store_anchor = anchored and (len(run.buffer) == 0 or ANCHOR_KEY in run.buffer[:1].keys())
    run.collector = collector = Collector(
        run.env, run.explore, frames_per_batch=int(cfg.frames_per_batch), total_frames=-1,
        auto_register_policy_transforms=False,
    )  # fmt: skip
    n, episodes = int(cfg.num_envs), int(cfg.episodes)
    device = next(run.actor.parameters()).device
    run.ret, run.track = torch.zeros(n, device=device), torch.zeros(n, device=device)
    if state is not None:  # after the collector's construction: its reset commits (empty) GP episodes and
        torch.set_rng_state(state["rng"])  # its policy probe draws exploration noise from the global RNG
        if state.get("cuda_rng") is not None and torch.cuda.is_available():
            torch.cuda.set_rng_state_all(state["cuda_rng"])
        if run.fill is not None:
            run.fill.dataset, run.fill._since_fit = state["gp_dataset"], int(state["gp_since_fit"])
        if state.get("collection") is not None:  # the episodes in progress go on (else they restart, see restore)
            load_collection_state(run, state["collection"])
    run.policy_clock = _Stopwatch(run.explore, run.policy_before)
    start_logs(run)
    bar = tqdm(total=episodes, initial=len(run.rows), desc=f"train {cfg.algo.name}", disable=not cfg.progress)
    run.started, batches = time.perf_counter(), iter(collector)
    while len(run.rows) < episodes:
        t0 = time.perf_counter()
        data = next(batches).reshape(n, -1)  # collect (exploration noise on)
        t1 = time.perf_counter()
        run.clock["collect_s"] += t1 - t0
        store(run, data)
        update_round(run, data.numel())
        run.clock["update_s"] += time.perf_counter() - t1
        nxt, ret, track = data["next"], run.ret, run.track
        for t in range(data.shape[1]):  # log: one column of steps at a time, each finished episode a row
            ret += nxt["reward"][:, t, 0]
            track += nxt["target_visible"][:, t, 0].float()
            for w in nxt["done"][:, t, 0].nonzero().squeeze(1).tolist():
                if len(run.rows) < episodes:  # exactly `episodes` rows: later ends in this batch are dropped
                    speed = run.frames / max(run.wall(), 1e-9)
                    log_episode(run, nxt, w, t, float(ret[w]), float(track[w]), speed)
                    bar.update(1)
                ret[w], track[w] = 0.0, 0.0
        if run.checkpoint_due and len(run.rows) < episodes:
            save_run(run)
            run.checkpoint_due = False
    bar.close()
    save_run(run)  # the final checkpoint, while the collector still holds its state
    collector.shutdown()
    finish(run)
    return run.rows


def plot_training(rows: list[dict[str, float]], path: Path, label: str) -> None:
    """Figure 11/12 style: episode reward, collision and tracking duration per training episode."""
    plt = pyplot()
    ep = [r["episode"] for r in rows]
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6), dpi=100)
    for ax, key, title in zip(
        axes,
        ("reward", "collision", "tracking_steps"),
        ("episode reward", "collision", "tracking duration (steps)"),
        strict=True,
    ):
        ax.plot(ep, [r[key] for r in rows], ".-", label=label)
        ax.set_xlabel("episode")
        ax.set_title(title)
    axes[0].legend()
    fig.tight_layout()
    save_figure(fig, path, dpi="figure")


@hydra.main(version_base=None, config_path=CONF_DIR, config_name="train")
def main(cfg: DictConfig) -> float | None:
    """Hydra entry point. Returns the trained actor's mean tracking steps on the final fixed suite (the
    objective a sweeper such as Optuna maximises), or None when ``final_eval_episodes=0``."""
    out = Path(hydra.core.hydra_config.HydraConfig.get().runtime.output_dir)
    rows = train(cfg, out)
    first, last = rows[: max(1, len(rows) // 10)], rows[-max(1, len(rows) // 10) :]

    def mean(rs: list[dict[str, float]], k: str) -> float:
        return sum(r[k] for r in rs) / len(rs)

    print(f"algo={cfg.algo.name} episodes={len(rows)}")
    for k in ("reward", "collision", "tracking_steps"):
        print(f"  {k:15s} first {mean(first, k):9.2f}   last {mean(last, k):9.2f}")
    timing = json.loads((out / "timing.json").read_text())
    print(
        f"  wall {timing['wall_s']:.0f} s; env + transforms + GP {100 * timing['env_share_of_training']:.1f}% of the"
        f" training time (updates {timing['update_s']:.0f} s, evaluation {timing['eval_s']:.0f} s)"
    )
    ba, objective = out / "before_after.json", None
    if int(cfg.final_eval_episodes):  # (a file left by an earlier run in this folder is not this run's)
        result = json.loads(ba.read_text())
        print("  fixed suite, start -> trained actor (mean [95% CI]):")
        for k in COMPARE_FIELDS:
            # strict JSON stores an undefined mean (e.g. no world ever saw its target) as null
            s, t = ({q: math.nan if v is None else v for q, v in result[k][x].items()} for x in ("start", "trained"))
            print(
                f"    {k:15s} {s['mean']:8.3f} [{s['ci_low']:.3f}, {s['ci_high']:.3f}]  ->"
                f"  {t['mean']:8.3f} [{t['ci_low']:.3f}, {t['ci_high']:.3f}]"
            )
        print(f"  {result['verdict']['text']}")
        print("  (training-episode columns above are single noisy worlds; the suite numbers are the measure)")
        objective = float(result["tracking_steps"]["trained"]["mean"])
    written = ["episodes.csv", "eval.csv", "timing.json", "checkpoint.pt", "actor.pt", "critic.pt", "training.png"]
    print(f"wrote {out}/" + ", ".join(written + (["before_after.json"] if objective is not None else [])))
    return objective


if __name__ == "__main__":
    main()
