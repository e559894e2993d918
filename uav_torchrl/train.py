"""Train a DDPG-family agent (Algorithm 1): ``python -m uav_torchrl.train algo=kbddpg env.size=200``.

One readable loop: collect ``frames_per_batch`` steps with the exploring actor (TorchRL ``Collector``),
store them in a uniform replay buffer, do one DDPG update per collected step (critic, then actor, then
the soft target update), and log one CSV row per finished episode. Writes ``episodes.csv``, the final
``actor.pt`` / ``critic.pt`` and a Figure 11/12-style
``training.png`` to the Hydra output folder.
"""

from __future__ import annotations

import contextlib
import json
import math
import time
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import hydra
import torch
from omegaconf import DictConfig
from torchrl.collectors import Collector
from tqdm import tqdm

from uav_torchrl.config import TrainConfig, run_keys
from uav_torchrl.evaluate import COMPARE_FIELDS
from uav_torchrl.schema import plain_config, validate_config
from uav_torchrl.training.logs import finish, finished_episodes, log_episode, start_logs
from uav_torchrl.training.resume import restore, resume_collection, save_run
from uav_torchrl.training.run import Stopwatch, build_run
from uav_torchrl.training.update import ANCHOR_KEY, store, update_round
from uav_torchrl.validation import Check

CONF_DIR = str(Path(__file__).resolve().parent.parent / "conf")


#: every run key of the training and its check (tests/test_bad_inputs.py holds a bad value for each)
TRAIN_KEYS: dict[str, Check] = run_keys(TrainConfig)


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


def validate(cfg: Mapping[str, Any] | DictConfig) -> None:
    """One ValueError naming the first bad training key (run keys, then env/state/predict/algo)."""
    c = plain_config(cfg)
    validate_config(c, TRAIN_KEYS)
    if c["batch_size"] > c["buffer_size"]:
        raise ValueError(f"batch_size={c['batch_size']}: larger than buffer_size={c['buffer_size']}")


def train(cfg: DictConfig, out: Path) -> list[dict[str, float]]:
    """Run the configured training (Algorithm 1): collect, store, update, log; returns the per-episode rows.
    With ``flush_denormal`` (default) float32 denormals are flushed to zero while it runs (:func:`flush_denormals`)."""
    with flush_denormals(bool(cfg.flush_denormal)):
        return _train(cfg, out)


def _train(cfg: DictConfig, out: Path) -> list[dict[str, float]]:
    validate(cfg)
    if cfg.algo.name == "ppo":  # on-policy over many worlds: its own loop (uav_torchrl.training.ppo)
        from uav_torchrl.training.ppo import train_ppo

        return train_ppo(cfg, out)
    run = build_run(cfg, out)
    state = restore(run, str(cfg.resume)) if cfg.resume else None
    anchored = float(cfg.algo.prior_weight) > 0
    run.store_anchor = anchored and (len(run.buffer) == 0 or ANCHOR_KEY in run.buffer[:1].keys())
    run.collector = collector = Collector(
        run.env, run.explore, frames_per_batch=int(cfg.frames_per_batch), total_frames=-1,
        auto_register_policy_transforms=False,
    )  # fmt: skip
    n, episodes = int(cfg.num_envs), int(cfg.episodes)
    device = next(run.actor.parameters()).device
    run.ret, run.track = torch.zeros(n, device=device), torch.zeros(n, device=device)
    if state is not None:
        resume_collection(run, state)
    run.policy_clock = Stopwatch(run.explore, run.policy_before)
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
        for w, t in finished_episodes(run, data["next"]):  # log: one row per finished episode
            log_episode(run, data["next"], w, t)
            bar.update(1)
        if run.checkpoint_due and len(run.rows) < episodes:
            save_run(run)
            run.checkpoint_due = False
    bar.close()
    save_run(run)  # the final checkpoint, while the collector still holds its state
    collector.shutdown()
    finish(run)
    return run.rows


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
    if "env_share_of_training" in timing:
        print(
            f"  wall {timing['wall_s']:.0f} s; env + transforms + GP {100 * timing['env_share_of_training']:.1f}% of"
            f" the training time (updates {timing['update_s']:.0f} s, evaluation {timing['eval_s']:.0f} s)"
        )
    else:  # PPO: collection and updates apart
        print(
            f"  wall {timing['wall_s']:.0f} s, {timing['frames']} frames: collection"
            f" {timing['collect_frames_per_s']:.0f} frames/s, updates {timing['update_frames_per_s']:.0f} frames/s"
            f" (evaluation {timing['eval_s']:.0f} s)"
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
    nets = ["actor.pt", "critic.pt"] if cfg.algo.name != "ppo" else []  # (a PPO run's agent: its checkpoint.pt)
    written = ["episodes.csv", "eval.csv", "timing.json", "checkpoint.pt", *nets, "training.png"]
    print(f"wrote {out}/" + ", ".join(written + (["before_after.json"] if objective is not None else [])))
    return objective


if __name__ == "__main__":
    main()
