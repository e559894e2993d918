"""Train a DDPG-family agent (Algorithm 1): ``python -m uav_torchrl.train algo=kbddpg env.size=200``.

One readable loop: collect ``frames_per_batch`` steps with the exploring actor (TorchRL ``Collector``),
store them in a uniform replay buffer, do one DDPG update per collected step (critic, then actor, then
the soft target update), and log one CSV row per finished episode. Writes ``episodes.csv``, the final
``actor.pt`` / ``critic.pt`` and a Figure 11/12-style ``training.png`` to the Hydra output folder.
"""

from __future__ import annotations

import csv
import math
import os
import time
from pathlib import Path
from typing import Any

import hydra
import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase
from torchrl.collectors import Collector
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from uav_torchrl.algos import check_algo, make_actor, make_critic, make_env, make_exploration, make_loss
from uav_torchrl.algos.factory import OBS
from uav_torchrl.baselines import PriorPolicy
from uav_torchrl.envs import EnvConfig
from uav_torchrl.validation import integer_at_least, positive_number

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
)


def validate(cfg: DictConfig) -> None:
    """One ValueError naming the first bad training key."""
    check_algo(str(cfg.algo.name))
    integer_at_least("episodes", cfg.episodes)
    integer_at_least("num_envs", cfg.num_envs)
    integer_at_least("frames_per_batch", cfg.frames_per_batch)
    integer_at_least("batch_size", cfg.batch_size)
    integer_at_least("buffer_size", cfg.buffer_size)
    integer_at_least("warmup_frames", cfg.warmup_frames, minimum=0)
    integer_at_least("updates_per_frame", cfg.updates_per_frame, minimum=0)
    integer_at_least("checkpoint_every", cfg.checkpoint_every)
    if cfg.batch_size > cfg.buffer_size:
        raise ValueError(f"batch_size={cfg.batch_size}: larger than buffer_size={cfg.buffer_size}")
    for key in ("lr_actor", "lr_critic", "tau", "gamma"):
        positive_number(f"algo.{key}", cfg.algo[key])


def collect_demonstrations(env, episodes: int, max_frames: int) -> TensorDictBase:
    """Transitions of the prior policy (the demonstrator of DDPGfD here), ``episodes`` per world."""
    prior = PriorPolicy(omega_max=env.base_env.config.omega_max)
    data = env.rollout(env.base_env.config.max_steps * episodes, prior, break_when_any_done=False)
    return data.reshape(-1)[:max_frames]


CHECKPOINT_FORMAT = 1


def save_checkpoint(path: Path, state: dict[str, Any]) -> None:
    """Write atomically (temp file + rename): an interrupted run never leaves a half-written checkpoint."""
    tmp = path.with_name(path.name + ".tmp")
    torch.save(state, tmp)
    os.replace(tmp, path)


def load_checkpoint(path: str | Path, algo_name: str | None, key: str = "resume") -> dict[str, Any]:
    """A checkpoint written by :func:`train`; one ValueError naming ``key`` if it is unreadable,
    truncated or (``algo_name`` given) from another algorithm."""
    try:
        state = torch.load(path, weights_only=False)
    except Exception as err:  # truncated, not a torch file, missing
        raise ValueError(f"{key}={str(path)!r}: corrupt or unreadable checkpoint ({err})") from err
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
        raise ValueError(f"{key}={str(path)!r}: not a uav_torchrl training checkpoint")
    if algo_name is not None and state["algo"] != algo_name:
        raise ValueError(f"{key}={str(path)!r}: checkpoint of algo {state['algo']!r}, not {algo_name!r}")
    return state


def update(
    loss, updater, opt_actor, opt_critic, batch: TensorDictBase, demo: TensorDictBase | None, bc_weight: float
) -> dict[str, float]:
    """One DDPG update (critic and actor, then the soft target update); DDPGfD adds a behaviour-cloning
    term on the demonstration part of the batch. The actor loss sees the critic detached (DDPGLoss) and
    the critic loss uses the target actor, so the summed backward gives each its own gradient."""
    if demo is not None:  # collector data carry extra keys (trajectory ids): keep the shared ones
        keys = sorted(set(batch.keys(True, True)) & set(demo.keys(True, True)), key=str)
        batch = torch.cat((batch.select(*keys), demo.select(*keys)), dim=0)
    out = loss(batch)
    actor_loss = out["loss_actor"]
    if demo is not None:
        pred = loss.actor_network(demo.select(OBS).clone())["action"]
        actor_loss = actor_loss + bc_weight * ((pred - demo["action"]) ** 2).mean()
    # both backward passes before either step: the actor loss reads the critic's weights (detached,
    # same storage), so an in-place critic step first would invalidate its graph
    opt_critic.zero_grad()
    opt_actor.zero_grad()
    (out["loss_value"] + actor_loss).backward()
    opt_critic.step()
    opt_actor.step()
    updater.step()
    return {"loss_value": float(out["loss_value"].detach()), "loss_actor": float(actor_loss.detach())}


def train(cfg: DictConfig, out: Path) -> list[dict[str, float]]:
    """Run the configured training; returns the per-episode log rows."""
    validate(cfg)
    algo = cfg.algo
    torch.manual_seed(int(cfg.seed))
    env_config = EnvConfig.from_any(cfg.env)
    env = make_env(env_config, OmegaConf.to_container(cfg.state), int(cfg.num_envs), int(cfg.seed))
    actor, critic = make_actor(algo, env), make_critic(algo, env)
    loss, updater = make_loss(actor, critic, float(algo.gamma), float(algo.tau))
    explore = make_exploration(actor, env, algo)
    betas = tuple(float(b) for b in algo.betas)
    opt_actor = torch.optim.Adam(loss.actor_network_params.flatten_keys().values(), lr=algo.lr_actor, betas=betas)
    opt_critic = torch.optim.Adam(loss.value_network_params.flatten_keys().values(), lr=algo.lr_critic, betas=betas)
    buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(int(cfg.buffer_size)), batch_size=int(cfg.batch_size))
    demos, n_demo = None, 0
    if algo.name == "ddpgfd":
        demos = TensorDictReplayBuffer(storage=LazyTensorStorage(int(cfg.buffer_size)))
        demos.extend(collect_demonstrations(env, int(algo.demo_episodes), int(cfg.buffer_size)))
        n_demo = max(1, round(float(algo.demo_ratio) * int(cfg.batch_size)))
        buffer = TensorDictReplayBuffer(
            storage=LazyTensorStorage(int(cfg.buffer_size)), batch_size=int(cfg.batch_size) - n_demo
        )
    n = int(cfg.num_envs)
    rows: list[dict[str, float]] = []
    frames = 0
    if cfg.get("resume"):  # networks, targets, optimisers, buffers, noise, RNG states, episode log
        state = load_checkpoint(cfg.resume, str(algo.name))
        try:
            loss.load_state_dict(state["loss"])
            opt_actor.load_state_dict(state["opt_actor"])
            opt_critic.load_state_dict(state["opt_critic"])
            buffer.load_state_dict(state["buffer"])
            if demos is not None:
                demos.load_state_dict(state["demos"])
            explore[1].load_state_dict(state["noise"])
        except (RuntimeError, KeyError, ValueError, TypeError) as err:
            raise ValueError(f"resume={str(cfg.resume)!r}: checkpoint does not fit this config ({err})") from err
        rows, frames = list(state["rows"]), int(state["frames"])
        torch.set_rng_state(state["rng"])
        env.base_env._generator.set_state(state["env_rng"])
        env.reset()  # resume at an episode boundary: unfinished episodes of the killed run are dropped
    collector = Collector(env, explore, frames_per_batch=int(cfg.frames_per_batch), total_frames=-1)
    ret, track = torch.zeros(n), torch.zeros(n)
    out.mkdir(parents=True, exist_ok=True)
    log_path = out / "episodes.csv"
    with open(log_path, "w", newline="") as f:  # rewritten from the (resumed) log: never half a row
        writer = csv.writer(f)
        writer.writerow(LOG_FIELDS)
        writer.writerows([r[k] for k in LOG_FIELDS] for r in rows)
    start, losses = time.perf_counter(), {"loss_value": math.nan, "loss_actor": math.nan}

    def checkpoint() -> None:
        save_checkpoint(
            out / "checkpoint.pt",
            {
                "format": CHECKPOINT_FORMAT,
                "algo": str(algo.name),
                "rows": rows,
                "frames": frames,
                "algo_config": OmegaConf.to_container(algo, resolve=True),
                "state_config": OmegaConf.to_container(cfg.state, resolve=True),
                "env_config": OmegaConf.to_container(cfg.env, resolve=True),
                "actor": actor.state_dict(),
                "loss": loss.state_dict(),
                "opt_actor": opt_actor.state_dict(),
                "opt_critic": opt_critic.state_dict(),
                "buffer": buffer.state_dict(),
                "demos": demos.state_dict() if demos is not None else None,
                "noise": explore[1].state_dict(),
                "rng": torch.get_rng_state(),
                "env_rng": env.base_env._generator.get_state(),
            },
        )

    for data in collector:
        data = data.reshape(n, -1)
        buffer.extend(data.reshape(-1))
        frames += data.numel()
        explore[1].step(data.numel())
        if len(buffer) >= max(int(cfg.warmup_frames), int(cfg.batch_size)):
            for _ in range(data.numel() * int(cfg.updates_per_frame)):
                demo = demos.sample(n_demo) if demos is not None else None
                losses = update(
                    loss, updater, opt_actor, opt_critic, buffer.sample(), demo, float(algo.get("bc_weight", 0.0))
                )
        nxt = data["next"]
        for t in range(data.shape[1]):  # episode bookkeeping, one column of steps at a time
            ret += nxt["reward"][:, t, 0]
            track += nxt["target_visible"][:, t, 0].float()
            for w in nxt["done"][:, t, 0].nonzero().squeeze(1).tolist():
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
                }
                rows.append(row)
                ret[w], track[w] = 0.0, 0.0
                with open(log_path, "a", newline="") as f:
                    csv.writer(f).writerow([row[k] for k in LOG_FIELDS])
                if len(rows) % int(cfg.checkpoint_every) == 0:
                    checkpoint()
        if len(rows) >= int(cfg.episodes):
            break
    collector.shutdown()
    checkpoint()
    for name, module in (("actor.pt", actor), ("critic.pt", critic)):
        tmp = out / (name + ".tmp")
        torch.save(module.state_dict(), tmp)
        tmp.replace(out / name)  # atomic: never a half-written network
    plot_training(rows, out / "training.png", str(algo.name))
    return rows


def plot_training(rows: list[dict[str, float]], path: Path, label: str) -> None:
    """Figure 11/12 style: episode reward, collision and tracking duration per training episode."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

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
    tmp = path.with_name(path.name + ".tmp.png")
    fig.savefig(tmp)
    plt.close(fig)
    tmp.replace(path)


@hydra.main(version_base=None, config_path=CONF_DIR, config_name="train")
def main(cfg: DictConfig) -> None:
    out = Path(hydra.core.hydra_config.HydraConfig.get().runtime.output_dir)
    rows = train(cfg, out)
    first, last = rows[: max(1, len(rows) // 10)], rows[-max(1, len(rows) // 10) :]

    def mean(rs: list[dict[str, float]], k: str) -> float:
        return sum(r[k] for r in rs) / len(rs)

    print(f"algo={cfg.algo.name} episodes={len(rows)}")
    for k in ("reward", "collision", "tracking_steps"):
        print(f"  {k:15s} first {mean(first, k):9.2f}   last {mean(last, k):9.2f}")
    print(f"wrote {out}/episodes.csv, actor.pt, critic.pt, training.png")


if __name__ == "__main__":
    main()
