"""Train a DDPG-family agent (Algorithm 1): ``python -m uav_torchrl.train algo=kbddpg env.size=200``.

One readable loop: collect ``frames_per_batch`` steps with the exploring actor (TorchRL ``Collector``),
store them in a uniform replay buffer, do one DDPG update per collected step (critic, then actor, then
the soft target update), and log one CSV row per finished episode. Writes ``episodes.csv``, the final
``actor.pt`` / ``critic.pt`` and a Figure 11/12-style ``training.png`` to the Hydra output folder.
"""

from __future__ import annotations

import copy
import csv
import json
import math
import time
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
    check_algo,
    check_same_config,
    load_checkpoint,
    make_actor,
    make_critic,
    make_env,
    make_exploration,
    save_checkpoint,
)
from uav_torchrl.algos.checkpoint import CHECKPOINT_FORMAT, buffer_state, load_buffer_state
from uav_torchrl.algos.diagnostics import DIAGNOSTIC_FIELDS, held_out_diagnostics
from uav_torchrl.algos.factory import (
    OBS,
    bound_stats,
    capture_actions,
    critic_params,
    loss_parts,
    make_algo_loss,
    sync_critic,
)
from uav_torchrl.algos.schema import validate_algo
from uav_torchrl.baselines import PriorPolicy
from uav_torchrl.envs import EnvConfig
from uav_torchrl.files import atomic_torch_save, pyplot, remove_stale_temps, save_figure, write_json
from uav_torchrl.predict import AccelerationDataset, make_fill, make_predictor, predict_config
from uav_torchrl.stats import mean_ci
from uav_torchrl.validation import integer_at_least, resolve_device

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


def validate(cfg: DictConfig) -> None:
    """One ValueError naming the first bad training key."""
    check_algo(str(cfg.algo.name))
    resolve_device("device", cfg.get("device", "cpu"))
    integer_at_least("seed", cfg.seed, minimum=0)
    for key in ("use_predictor", "progress", "wandb_online"):
        if not isinstance(cfg.get(key, False), bool):
            raise ValueError(f"{key}={cfg.get(key)!r}: must be true or false")
    integer_at_least("episodes", cfg.episodes)
    integer_at_least("num_envs", cfg.num_envs)
    integer_at_least("frames_per_batch", cfg.frames_per_batch)
    integer_at_least("batch_size", cfg.batch_size)
    integer_at_least("buffer_size", cfg.buffer_size)
    integer_at_least("warmup_frames", cfg.warmup_frames, minimum=0)
    upf = cfg.updates_per_frame
    if isinstance(upf, bool) or not isinstance(upf, int | float) or not 0 <= float(upf) <= 64:
        raise ValueError(f"updates_per_frame={cfg.updates_per_frame!r}: must be a number in [0, 64]")
    integer_at_least("checkpoint_every", cfg.checkpoint_every)
    integer_at_least("eval_every", cfg.eval_every, minimum=0)
    integer_at_least("eval_episodes", cfg.eval_episodes)
    integer_at_least("final_eval_episodes", cfg.get("final_eval_episodes", 0), minimum=0)
    integer_at_least("algo.actor_delay_frames", cfg.algo.get("actor_delay_frames", 0), minimum=0)
    if str(cfg.get("adam", "fused")) not in ADAM_IMPLS:
        raise ValueError(f"adam={cfg.adam!r}: expected one of {ADAM_IMPLS}")
    if str(cfg.logger) not in LOGGERS:
        raise ValueError(f"logger={cfg.logger!r}: unknown logger, expected one of {LOGGERS}")
    if cfg.use_predictor:  # builds (does not fit) the predictor: its keys are checked there
        p = predict_config(cfg.predict)
        make_fill(make_predictor(p), AccelerationDataset(p["w"], p["m"], p["max_episodes"]), p)
    if cfg.batch_size > cfg.buffer_size:
        raise ValueError(f"batch_size={cfg.batch_size}: larger than buffer_size={cfg.buffer_size}")
    validate_algo(OmegaConf.to_container(cfg.algo, resolve=True))


def collect_demonstrations(env, episodes: int, max_frames: int) -> TensorDictBase:
    """Transitions of the prior policy (the demonstrator of DDPGfD here), ``episodes`` per world."""
    prior = PriorPolicy(omega_max=env.base_env.config.omega_max)
    data = env.rollout(env.base_env.config.max_steps * episodes, prior, break_when_any_done=False)
    return data.reshape(-1)[:max_frames].select(*BUFFER_KEYS)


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


#: metrics compared by the end-of-run evaluation of the starting and the trained actor
COMPARE_FIELDS = ("tracking_steps", "search_success", "coverage", "collision", "reward")


def compare_to_start(
    start: TrainedAgent, trained: TrainedAgent, env_config: EnvConfig, episodes: int, suite_seed: int
) -> dict[str, dict[str, Any]]:
    """Both actors on the same fixed suite (uav_torchrl.evaluate): per metric the mean and 95% interval of
    each and of the paired per-world difference (trained - start), and a verdict line on tracking steps
    and collisions (``helped`` needs the difference's interval above 0 and no more collisions)."""
    from uav_torchrl.evaluate import evaluate_policy

    _, a = evaluate_policy("start", env_config, episodes, suite_seed=suite_seed, agent=start)  # on the actors' device
    _, b = evaluate_policy("trained", env_config, episodes, suite_seed=suite_seed, agent=trained)
    out: dict[str, dict[str, Any]] = {}
    for k in COMPARE_FIELDS:
        out[k] = {"start": mean_ci(a[k]), "trained": mean_ci(b[k]), "difference": mean_ci(b[k] - a[k])}
    track, coll = out["tracking_steps"]["difference"], out["collision"]["difference"]
    if track["ci_low"] > 0 and coll["mean"] <= 0:
        verdict = "helped"
    elif track["ci_high"] < 0 or coll["ci_low"] > 0:
        verdict = "hurt"
    else:
        verdict = "no clear difference"
    out["verdict"] = {
        "text": f"training {verdict}: tracking steps {track['mean']:+.1f} [{track['ci_low']:+.1f}, "
        f"{track['ci_high']:+.1f}], collision rate {coll['mean']:+.3f} (paired over {episodes} suite worlds, "
        f"seed {suite_seed})",
        "helped": verdict == "helped",
    }
    return out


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

    def __init__(self, module: torch.nn.Module) -> None:
        self.seconds, self._t = 0.0, 0.0
        module.register_forward_pre_hook(lambda *_: self._start())
        module.register_forward_hook(lambda *_: self._stop())

    def _start(self) -> None:
        self._t = time.perf_counter()

    def _stop(self) -> None:
        self.seconds += time.perf_counter() - self._t


def train(cfg: DictConfig, out: Path) -> list[dict[str, float]]:
    """Run the configured training (Algorithm 1); returns the per-episode log rows."""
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
    n = int(cfg.num_envs)
    device = resolve_device("device", cfg.get("device", "cpu"))
    env = make_env(env_config, config["state"], n, int(cfg.seed), fill, device=device)
    actor, critic = make_actor(algo, env).to(device), make_critic(algo, env).to(device)
    start_actor = copy.deepcopy(actor)  # the policy training starts from (KbDDPG: the prior), for the end
    loss, updater = make_algo_loss(actor, critic, algo)
    policy_delay = int(algo.get("policy_delay", 1))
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
        demos.extend(collect_demonstrations(env, int(algo.demo_episodes), int(cfg.buffer_size)))
        n_demo = max(1, round(float(algo.demo_ratio) * int(cfg.batch_size)))
        buffer = TensorDictReplayBuffer(
            storage=LazyTensorStorage(int(cfg.buffer_size), device=device), batch_size=int(cfg.batch_size) - n_demo
        )
    rows: list[dict[str, float]] = []
    evals: list[dict[str, float]] = []
    frames, updates, update_carry = 0, 0, 0.0
    if cfg.get("resume"):  # networks, targets, optimisers, buffers, GP data, noise, RNG states, logs
        path = str(cfg.resume)
        state = load_checkpoint(path, str(algo.name))
        check_same_config(state, config, path)
        try:
            loss.load_state_dict(state["loss"])
            opt_actor.load_state_dict(state["opt_actor"])
            opt_critic.load_state_dict(state["opt_critic"])
            load_buffer_state(buffer, state["buffer"])
            if demos is not None:
                load_buffer_state(demos, state["demos"])
            explore[1].load_state_dict(state["noise"])
            if fill is not None:
                fill.predictor.load_state_dict(state["predictor"])
                gp_data, gp_since_fit = (
                    AccelerationDataset.from_state_dict(state["gp_data"]),
                    int(state["gp_since_fit"]),
                )
        except (RuntimeError, KeyError, ValueError, TypeError) as err:
            raise ValueError(f"resume={path!r}: checkpoint does not fit this config ({err})") from err
        rows, evals, frames, updates = list(state["rows"]), list(state["evals"]), int(state["frames"]), state["updates"]
        if len(rows) > int(cfg.episodes):
            raise ValueError(f"episodes={cfg.episodes}: the checkpoint {path!r} already holds {len(rows)} episodes")
        # the env generator as it was before the reset that drew the worlds in play at the checkpoint: the
        # collector's first reset below draws them again (unfinished episodes of the killed run restart)
        env.base_env._generator.set_state(state.get("env_rng_before_reset", state["env_rng"]))
        update_carry = float(state.get("update_carry", 0.0))
    collector = Collector(
        env, explore, frames_per_batch=int(cfg.frames_per_batch), total_frames=-1, auto_register_policy_transforms=False
    )
    if cfg.get("resume"):  # after the collector's construction: its reset commits (empty) GP episodes and
        torch.set_rng_state(state["rng"])  # its policy probe draws exploration noise from the global RNG
        if fill is not None:
            fill.dataset, fill._since_fit = gp_data, gp_since_fit
    policy_clock = _Stopwatch(explore)
    logger = make_logger(cfg, out)
    ret, track = torch.zeros(n, device=device), torch.zeros(n, device=device)
    out.mkdir(parents=True, exist_ok=True)
    remove_stale_temps(out)  # a run killed mid-write (e.g. of checkpoint.pt) left its temp file here
    (out / "resolved_config.yaml").write_text(OmegaConf.to_yaml(cfg, resolve=True))
    log_path, eval_path = out / "episodes.csv", out / "eval.csv"
    with open(log_path, "w", newline="") as f:  # rewritten from the (resumed) log: never half a row
        writer = csv.writer(f)
        writer.writerow(LOG_FIELDS)
        writer.writerows([r.get(k, math.nan) for k in LOG_FIELDS] for r in rows)
    eval_fields = (
        "episode",
        *(f"{k}{s}" for k in EVAL_FIELDS for s in ("", "_ci_low", "_ci_high")),
        *DIAGNOSTIC_FIELDS,
    )
    with open(eval_path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(eval_fields)
        writer.writerows([r.get(k, math.nan) for k in eval_fields] for r in evals)
    start, losses = time.perf_counter(), {"loss_value": math.nan, "loss_actor": math.nan}
    clock = {"collect_s": 0.0, "update_s": 0.0, "eval_s": 0.0}
    actor_from = int(cfg.warmup_frames) + int(algo.get("actor_delay_frames", 0))
    reward_scale = float(algo.get("reward_scale", 1.0))
    anchor_weight = float(algo.get("prior_weight", 0.0))
    diag_sum, diag_n = dict.fromkeys(UPDATE_DIAGNOSTICS, 0.0), 0

    def checkpoint() -> None:
        save_checkpoint(
            out / "checkpoint.pt",
            {
                "format": CHECKPOINT_FORMAT,
                "algo": str(algo.name),
                "config": config,
                "rows": rows,
                "evals": evals,
                "frames": frames,
                "updates": updates,
                "actor": actor.state_dict(),
                "loss": loss.state_dict(),
                "opt_actor": opt_actor.state_dict(),
                "opt_critic": opt_critic.state_dict(),
                "buffer": buffer_state(buffer),
                "demos": buffer_state(demos) if demos is not None else None,
                "noise": explore[1].state_dict(),
                "predictor": fill.predictor.state_dict() if fill is not None else None,
                "gp_data": fill.dataset.state_dict() if fill is not None else None,
                "gp_since_fit": fill._since_fit if fill is not None else 0,
                "rng": torch.get_rng_state(),
                "env_rng": env.base_env._generator.get_state(),
                "env_rng_before_reset": env.base_env.rng_before_reset,
                "update_carry": update_carry,
            },
        )

    def evaluate_now() -> None:
        """Fixed evaluation suite (uav_torchrl.evaluate) on the current deterministic actor."""
        from uav_torchrl.evaluate import evaluate_policy

        t0 = time.perf_counter()
        agent = TrainedAgent(
            actor, config["state"], config["predict"], fill.predictor.state_dict() if fill is not None else None
        )
        summary, _ = evaluate_policy(
            "trained", env_config, int(cfg.eval_episodes), suite_seed=int(cfg.eval_suite_seed), agent=agent
        )
        row: dict[str, float] = {"episode": len(rows)}
        for k in EVAL_FIELDS:
            row[k], row[f"{k}_ci_low"], row[f"{k}_ci_high"] = (summary[k][s] for s in ("mean", "ci_low", "ci_high"))
            if logger is not None:
                logger.log_scalar(f"eval/{k}", row[k], step=len(rows))
        sync_critic(loss, critic)
        diag = held_out_diagnostics(
            actor,
            critic,
            agent,
            env_config,
            DIAG_EPISODES,
            DIAG_SEED,
            float(algo.gamma),
            num_windows=int(cfg.state.num_windows),
            reward_scale=reward_scale,
        )
        row.update(diag)
        if logger is not None:
            for k, v in diag.items():
                logger.log_scalar(f"diagnostics/{k}", v, step=len(rows))
        evals.append(row)
        with open(eval_path, "a", newline="") as f:
            csv.writer(f).writerow([row[k] for k in eval_fields])
        clock["eval_s"] += time.perf_counter() - t0

    bar = tqdm(total=int(cfg.episodes), initial=len(rows), desc=f"train {algo.name}", disable=not cfg.progress)
    iterator = iter(collector)
    while len(rows) < int(cfg.episodes):
        t0 = time.perf_counter()
        data = next(iterator).reshape(n, -1)
        t1 = time.perf_counter()
        clock["collect_s"] += t1 - t0
        stored = data.reshape(-1).select(*BUFFER_KEYS)
        if anchor_weight > 0 and (len(buffer) == 0 or ANCHOR_KEY in buffer[:1].keys()):  # not in older buffers
            with torch.no_grad():
                stored.set(ANCHOR_KEY, start_actor(stored.select(OBS).clone())["action"])
        buffer.extend(stored)
        frames += data.numel()
        explore[1].step(data.numel())
        if len(buffer) >= max(int(cfg.warmup_frames), int(cfg.batch_size)):
            bc = float(algo.get("bc_weight", 0.0))
            update_carry += data.numel() * float(cfg.updates_per_frame)  # fractional rates accumulate
            for _ in range(int(update_carry)):
                demo = demos.sample(n_demo) if demos is not None else None
                result = update(
                    loss,
                    updater,
                    opt_actor,
                    opt_critic,
                    buffer.sample(),
                    demo,
                    bc,
                    train_actor=frames >= actor_from and updates % policy_delay == 0,
                    reward_scale=reward_scale,
                    anchor=start_actor,
                    anchor_weight=anchor_weight,
                )
                losses = {k: result[k] for k in ("loss_value", "loss_actor")}
                for k in UPDATE_DIAGNOSTICS:
                    diag_sum[k] += result[k]
                diag_n += 1
                updates += 1
            update_carry -= int(update_carry)
        clock["update_s"] += time.perf_counter() - t1
        nxt = data["next"]
        for t in range(data.shape[1]):  # episode bookkeeping, one column of steps at a time
            if len(rows) >= int(cfg.episodes):  # exactly `episodes` rows: later ends in this batch are dropped
                break
            ret += nxt["reward"][:, t, 0]
            track += nxt["target_visible"][:, t, 0].float()
            for w in nxt["done"][:, t, 0].nonzero().squeeze(1).tolist():
                if len(rows) >= int(cfg.episodes):
                    break
                row = {
                    "episode": len(rows) + 1,
                    "reward": float(ret[w]),
                    "collision": float(nxt["terminated"][w, t, 0]),
                    "tracking_steps": float(track[w]),
                    "coverage": float(nxt["coverage"][w, t, 0]),
                    "entropy": float(nxt["entropy"][w, t, 0]),
                    "length": float(nxt["step_count"][w, t, 0]),
                    **losses,
                    "env_steps_per_s": frames / max(time.perf_counter() - start, 1e-9),
                    **{k: diag_sum[k] / diag_n if diag_n else math.nan for k in UPDATE_DIAGNOSTICS},
                }
                diag_sum, diag_n = dict.fromkeys(UPDATE_DIAGNOSTICS, 0.0), 0
                rows.append(row)
                bar.update(1)
                ret[w], track[w] = 0.0, 0.0
                with open(log_path, "a", newline="") as f:
                    csv.writer(f).writerow([row[k] for k in LOG_FIELDS])
                if logger is not None:
                    for k in LOG_FIELDS[1:]:
                        logger.log_scalar(f"train/{k}", row[k], step=len(rows))
                if int(cfg.eval_every) and len(rows) % int(cfg.eval_every) == 0:
                    evaluate_now()
                if len(rows) % int(cfg.checkpoint_every) == 0:
                    checkpoint()
    bar.close()
    collector.shutdown()
    checkpoint()
    sync_critic(loss, critic)
    for name, module in (("actor.pt", actor), ("critic.pt", critic)):
        atomic_torch_save(module.state_dict(), out / name)
    wall = time.perf_counter() - start
    env_s = clock["collect_s"] - policy_clock.seconds
    timing = {
        "wall_s": wall,
        "env_transforms_gp_s": env_s,
        "policy_inference_s": policy_clock.seconds,
        "update_s": clock["update_s"],
        "eval_s": clock["eval_s"],
        "env_share_of_training": env_s / max(wall - clock["eval_s"], 1e-9),
        "frames": frames,
        "updates": updates,
    }
    write_json(out / "timing.json", timing)
    plot_training(rows, out / "training.png", str(algo.name))
    if int(cfg.final_eval_episodes):  # the same (final) GP predictor behind both: only the actor differs
        gp = fill.predictor.state_dict() if fill is not None else None
        agents = [TrainedAgent(a, config["state"], config["predict"], gp) for a in (start_actor, actor)]
        result = compare_to_start(*agents, env_config, int(cfg.final_eval_episodes), int(cfg.eval_suite_seed))
        write_json(out / "before_after.json", result)
    return rows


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
    if ba.exists():
        result = json.loads(ba.read_text())
        print("  fixed suite, start -> trained actor (mean [95% CI]):")
        for k in COMPARE_FIELDS:
            s, t = result[k]["start"], result[k]["trained"]
            print(
                f"    {k:15s} {s['mean']:8.3f} [{s['ci_low']:.3f}, {s['ci_high']:.3f}]  ->"
                f"  {t['mean']:8.3f} [{t['ci_low']:.3f}, {t['ci_high']:.3f}]"
            )
        print(f"  {result['verdict']['text']}")
        print("  (training-episode columns above are single noisy worlds; the suite numbers are the measure)")
        objective = float(result["tracking_steps"]["trained"]["mean"])
    print(f"wrote {out}/episodes.csv, eval.csv, timing.json, actor.pt, critic.pt, training.png, before_after.json")
    return objective


if __name__ == "__main__":
    main()
