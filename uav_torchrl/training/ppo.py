"""PPO over many worlds at once (``algo=ppo``; beyond the paper): TorchRL's ``Collector``, ``GAE`` and
``ClipPPOLoss``, a replay buffer as the minibatch sampler, as TorchRL's ``sota-implementations/ppo`` does.

One loop: collect ``num_envs x algo.rollout_steps`` frames with the stochastic policy, compute advantages, take
``algo.epochs`` passes of minibatch updates, log one row per finished episode, evaluate on the fixed suite every
``eval_every`` episodes and write a checkpoint (the agent, for evaluate/explain; a PPO run does not resume) every
``checkpoint_every``. The worlds' episode clocks start staggered, so every batch holds every phase of an episode;
the first, shortened episode of each world is not logged.
"""

from __future__ import annotations

import copy
import csv
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch
from omegaconf import DictConfig
from tensordict import TensorDictBase
from torchrl.collectors import Collector
from torchrl.data import LazyTensorStorage, SamplerWithoutReplacement, TensorDictReplayBuffer
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE
from tqdm import tqdm

from uav_torchrl.algos.checkpoint import CHECKPOINT_FORMAT, TrainedAgent, save_checkpoint
from uav_torchrl.algos.ppo import OBS, deterministic_actor, make_ppo_policy, make_value, stochastic_actor
from uav_torchrl.envs import EnvConfig
from uav_torchrl.evaluate import compare_to_start, evaluate_policy
from uav_torchrl.files import write_json
from uav_torchrl.training.logs import EVAL_FIELDS, plot_training
from uav_torchrl.training.run import training_env

#: one row of episodes.csv per finished episode
PPO_LOG_FIELDS = ("episode", "frames", "reward", "collision", "tracking_steps", "coverage", "length", "loss_objective",
                  "loss_critic", "entropy", "std", "frames_per_s")  # fmt: skip
#: what a batch keeps for the loss (the env's other keys, the 100-point history among them, are dropped)
KEEP = (OBS, "action", "action_log_prob", ("next", OBS), ("next", "reward"), ("next", "done"), ("next", "terminated"),
        ("next", "target_visible"), ("next", "coverage"))  # fmt: skip


@dataclass
class PPORun:
    """Everything a PPO run holds: config, env (with the GP fill), policy and its start, loss, optimiser, logs."""

    cfg: DictConfig
    out: Path
    env_config: EnvConfig
    config: dict[str, Any]  # the algo, env, state and predict sections as trained (the checkpoint's config)
    fill: Any
    env: Any
    policy: Any
    start: Any  # the deterministic start actor (before/after comparison)
    loss: ClipPPOLoss
    gae: GAE
    opt: torch.optim.Optimizer
    buffer: Any
    rows: list[dict[str, float]] = field(default_factory=list)
    evals: list[dict[str, float]] = field(default_factory=list)
    clock: dict[str, float] = field(default_factory=lambda: {"collect_s": 0.0, "update_s": 0.0, "eval_s": 0.0})
    frames: int = 0
    updates: int = 0
    started: float = 0.0
    last: dict[str, float] = field(default_factory=dict)  # the latest update's losses, logged with each episode


def build_ppo(cfg: DictConfig, out: Path) -> PPORun:
    """Env with the GP fill and state transforms, the Gaussian policy, value network, ClipPPOLoss, GAE, Adam and the
    minibatch sampler."""
    algo, n = cfg.algo, int(cfg.num_envs)
    env_config, config, fill, device, env = training_env(cfg)
    policy = make_ppo_policy(algo, env).to(device)
    start = copy.deepcopy(deterministic_actor(policy))
    actor, value = stochastic_actor(policy), make_value(algo, env).to(device)
    loss = ClipPPOLoss(
        actor, value, clip_epsilon=float(algo.clip_epsilon), entropy_bonus=float(algo.entropy_coeff) > 0,
        entropy_coeff=float(algo.entropy_coeff), critic_coeff=float(algo.critic_coeff), loss_critic_type="l2",
        normalize_advantage=True,
    )  # fmt: skip
    gae = GAE(gamma=float(algo.gamma), lmbda=float(algo.gae_lambda), value_network=value, average_gae=False)
    opt = torch.optim.Adam(loss.parameters(), lr=float(algo.lr))
    frames = n * int(algo.rollout_steps)
    buffer = TensorDictReplayBuffer(
        storage=LazyTensorStorage(frames, device=device), sampler=SamplerWithoutReplacement(),
        batch_size=min(int(algo.minibatch_size), frames),
    )  # fmt: skip
    last = {"loss_objective": math.nan, "loss_critic": math.nan, "entropy": math.nan, "std": float(algo.init_std)}
    return PPORun(cfg, out, env_config, config, fill, env, policy, start, loss, gae, opt, buffer, last=last)


def train_ppo(cfg: DictConfig, out: Path) -> list[dict[str, float]]:
    """Train PPO as configured; returns the per-episode rows (``episodes`` of them)."""
    if cfg.resume:
        raise ValueError(f"resume={cfg.resume!r}: a PPO run does not resume (algo.name=ppo); start a new run")
    run, n, episodes = build_ppo(cfg, out), int(cfg.num_envs), int(cfg.episodes)
    actor = run.loss.actor_network
    collector = Collector(
        run.env, actor, frames_per_batch=n * int(cfg.algo.rollout_steps), total_frames=-1,
        auto_register_policy_transforms=False,
    )  # fmt: skip
    run.env.base_env.stagger(torch.Generator().manual_seed(int(cfg.seed)))  # after the collector's first reset
    sums = torch.zeros(2, n, device=run.env.device)  # per world: the episode's reward and tracking steps so far
    logged = torch.zeros(n, dtype=torch.bool, device=run.env.device)  # a world's first (staggered) episode: skipped
    (out / "episodes.csv").write_text(",".join(PPO_LOG_FIELDS) + "\n")
    (out / "eval.csv").write_text(",".join(["episode", "frames", *EVAL_FIELDS]) + "\n")
    bar = tqdm(total=episodes, desc="train ppo", disable=not cfg.progress)
    run.started, batches = time.perf_counter(), iter(collector)
    while len(run.rows) < episodes:
        t0 = time.perf_counter()
        data = next(batches).reshape(n, -1).select(*KEEP)  # collect
        run.frames += data.numel()
        run.clock["collect_s"] += time.perf_counter() - t0
        due = log_batch(run, data["next"], sums, logged)  # log: one row per finished (whole) episode
        bar.update(len(due))
        t1 = time.perf_counter()
        run.last = update(run.loss, run.gae, run.opt, run.buffer, data, cfg.algo)  # advantages, minibatch epochs
        run.updates += run.last.pop("steps")
        run.clock["update_s"] += time.perf_counter() - t1
        if int(cfg.eval_every) and any(e % int(cfg.eval_every) == 0 for e in due):
            evaluate_now(run)
        if any(e % int(cfg.checkpoint_every) == 0 for e in due) or len(run.rows) == episodes:
            save(run)
    bar.close()
    collector.shutdown()
    finish(run, time.perf_counter() - run.started)
    return run.rows


def log_batch(run: PPORun, nxt: TensorDictBase, sums: torch.Tensor, logged: torch.Tensor) -> list[int]:
    """One episodes.csv row per whole episode that ends in the batch (in time order, up to ``episodes``), while the
    per-world reward and tracking sums add up each step; returns the logged episodes' numbers."""
    due = []
    with open(run.out / "episodes.csv", "a", newline="") as f:
        for t in range(nxt.shape[1]):
            sums[0] += nxt["reward"][:, t, 0]
            sums[1] += nxt["target_visible"][:, t, 0].float()
            done = nxt["done"][:, t, 0]
            for w in (done & logged).nonzero().squeeze(1).tolist():
                if len(run.rows) == int(run.cfg.episodes):
                    break
                collided = float(nxt["terminated"][w, t, 0])
                row = {"episode": len(run.rows) + 1, "frames": run.frames, "reward": float(sums[0, w]),
                       "collision": collided, "tracking_steps": float(sums[1, w]),
                       "coverage": float(nxt["coverage"][w, t, 0]),
                       "length": math.nan if collided else float(run.env_config.max_steps), **run.last,
                       "frames_per_s": run.frames / max(time.perf_counter() - run.started, 1e-9)}  # fmt: skip
                run.rows.append(row)
                csv.writer(f).writerow([row[k] for k in PPO_LOG_FIELDS])
                due.append(len(run.rows))
            sums[:, done] = 0.0
            logged |= done
    return due


def evaluate_now(run: PPORun) -> None:
    """The deterministic policy on the fixed suite (``eval_episodes`` worlds): a row of eval.csv."""
    t0, cfg = time.perf_counter(), run.cfg
    agent = agent_of(run, deterministic_actor(run.policy))
    summary, _ = evaluate_policy(
        "trained", run.env_config, int(cfg.eval_episodes), suite_seed=int(cfg.eval_suite_seed), agent=agent
    )
    run.evals.append({"episode": len(run.rows), "frames": run.frames, **{k: summary[k]["mean"] for k in EVAL_FIELDS}})
    with open(run.out / "eval.csv", "a", newline="") as f:
        csv.writer(f).writerow(run.evals[-1].values())
    run.clock["eval_s"] += time.perf_counter() - t0


def update(loss: ClipPPOLoss, gae: GAE, opt: torch.optim.Optimizer, buffer, data: TensorDictBase, algo) -> dict:
    """``algo.epochs`` passes of minibatch ``ClipPPOLoss`` steps over one batch ``[worlds, time]``."""
    data.set(("next", "reward"), data.get(("next", "reward")) * float(algo.reward_scale))
    with torch.no_grad():
        gae(data)
    flat, sums, steps = data.reshape(-1), {"loss_objective": 0.0, "loss_critic": 0.0, "entropy": 0.0}, 0
    params = list(loss.parameters())
    for _ in range(int(algo.epochs)):
        buffer.empty()
        buffer.extend(flat)
        for mb in buffer:
            out = loss(mb)
            total = out["loss_objective"] + out["loss_critic"] + out.get("loss_entropy", torch.zeros(()))
            opt.zero_grad(set_to_none=True)
            total.backward()
            torch.nn.utils.clip_grad_norm_(params, float(algo.max_grad_norm))
            opt.step()
            for k in ("loss_objective", "loss_critic"):
                sums[k] += float(out[k].detach())
            sums["entropy"] += float(out["entropy"].detach()) if "entropy" in out.keys() else math.nan
            steps += 1
    std = float(loss.actor_network.module[0].module.log_std.detach().exp())
    return {**{k: v / max(steps, 1) for k, v in sums.items()}, "std": std, "steps": steps}


def gp_state(fill) -> dict[str, Any] | None:
    return fill.predictor.state_dict() if fill is not None else None


def agent_of(run: PPORun, actor) -> TrainedAgent:
    """``actor`` behind the run's state extraction and its GP (as fitted now)."""
    return TrainedAgent(actor, run.config["state"], run.config["predict"], gp_state(run.fill))


def save(run: PPORun) -> None:
    """checkpoint.pt: the agent a PPO run hands on (policy-only: evaluate, explain and the figures read it)."""
    state = {
        "format": CHECKPOINT_FORMAT,
        "algo": "ppo",
        "config": run.config,
        "rows": run.rows,
        "evals": run.evals,
        "frames": run.frames,
        "updates": run.updates,
        "actor": deterministic_actor(run.policy).state_dict(),
        "predictor": gp_state(run.fill),
        "policy_only": True,
    }
    save_checkpoint(run.out / "checkpoint.pt", state)


def finish(run: PPORun, wall: float) -> None:
    """timing.json (collection and update frames/s apart), training.png and the start-vs-trained comparison."""
    clock, frames, cfg = run.clock, run.frames, run.cfg
    write_json(run.out / "timing.json", {
        "wall_s": wall, "collect_s": clock["collect_s"], "update_s": clock["update_s"], "eval_s": clock["eval_s"],
        "frames": frames, "updates": run.updates, "collect_frames_per_s": frames / max(clock["collect_s"], 1e-9),
        "update_frames_per_s": frames / max(clock["update_s"], 1e-9), "frames_per_s": frames / max(wall, 1e-9),
        "torch_threads": torch.get_num_threads(), "mkl_cbwr": os.environ.get("MKL_CBWR"),
    })  # fmt: skip
    plot_training(run.rows, run.out / "training.png", "ppo")
    if int(cfg.final_eval_episodes):
        agents = [agent_of(run, a) for a in (run.start, deterministic_actor(run.policy))]
        result = compare_to_start(*agents, run.env_config, int(cfg.final_eval_episodes), int(cfg.eval_suite_seed))
        write_json(run.out / "before_after.json", result)
