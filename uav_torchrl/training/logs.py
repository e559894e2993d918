"""What a training run writes as it goes: episodes.csv, eval.csv (the periodic fixed-suite evaluation), the TorchRL
logger, and at the end the networks, timing.json, training.png and the start-vs-trained comparison."""

from __future__ import annotations

import csv
import math
import os
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase

from uav_torchrl.algos import TrainedAgent
from uav_torchrl.algos.diagnostics import DIAGNOSTIC_FIELDS, held_out_diagnostics
from uav_torchrl.algos.factory import sync_critic
from uav_torchrl.evaluate import compare_to_start
from uav_torchrl.files import atomic_torch_save, pyplot, remove_stale_temps, save_figure, write_json
from uav_torchrl.training.update import UPDATE_DIAGNOSTICS

if TYPE_CHECKING:
    from uav_torchrl.training.run import Run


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
EVAL_FIELDS = ("coverage", "search_success_rate", "tracking_steps", "collision_rate", "episode_reward")
#: held-out diagnostics logged beside each evaluation (uav_torchrl.algos.diagnostics)
DIAG_EPISODES, DIAG_SEED = 8, 90_000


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
    agent = TrainedAgent(run.actor, run.config["state"], run.config["predict"], gp)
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
        run.actor,
        run.critic,
        agent,
        run.env_config,
        DIAG_EPISODES,
        DIAG_SEED,
        float(run.algo.gamma),
        num_windows=int(cfg.state.num_windows),
        reward_scale=float(run.algo.reward_scale),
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


def finished_episodes(run: Run, nxt: TensorDictBase) -> Iterator[tuple[int, int]]:
    """(world, column) of each episode that ends in the batch's ``next`` steps ``[worlds, time]``, in time order,
    while the per-world reward and tracking sums (``run.ret``, ``run.track``) add up each step; exactly
    ``episodes`` are yielded over a run (later ends in the last batch are dropped). A yielded episode's sums
    are read by :func:`log_episode` before they restart at 0."""
    ret, track = run.ret, run.track
    for t in range(nxt.shape[1]):
        ret += nxt["reward"][:, t, 0]
        track += nxt["target_visible"][:, t, 0].float()
        for w in nxt["done"][:, t, 0].nonzero().squeeze(1).tolist():
            if len(run.rows) < int(run.cfg.episodes):
                yield w, t
            ret[w], track[w] = 0.0, 0.0


def log_episode(run: Run, nxt: TensorDictBase, w: int, t: int) -> None:
    """One row of episodes.csv (and the logger) for world ``w``'s episode that ended at column ``t``;
    then the periodic evaluation when it is due (and the checkpoint after the batch)."""
    ret, track = float(run.ret[w]), float(run.track[w])
    env_steps_per_s = run.frames / max(run.wall(), 1e-9)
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
    for name, module in (("actor.pt", run.actor), ("critic.pt", run.critic)):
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
        # what a run's floats depend on beside its seed: the same seed on another thread count is another run
        "torch_threads": torch.get_num_threads(),
        "mkl_cbwr": os.environ.get("MKL_CBWR"),
    }
    write_json(out / "timing.json", timing)
    plot_training(run.rows, out / "training.png", str(run.algo.name))
    if int(cfg.final_eval_episodes):  # the same (final) GP predictor behind both: only the actor differs
        gp = run.fill.predictor.state_dict() if run.fill is not None else None
        agents = [TrainedAgent(a, run.config["state"], run.config["predict"], gp) for a in (run.start_actor, run.actor)]
        result = compare_to_start(*agents, run.env_config, int(cfg.final_eval_episodes), int(cfg.eval_suite_seed))
        write_json(out / "before_after.json", result)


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
