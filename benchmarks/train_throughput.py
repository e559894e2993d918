"""Training throughput: frames per second of the whole training loop (collection plus updates, the GP included),
PPO over many worlds (``preset=learned_search``) beside the single-world KbDDPG loop (the default), in one run.

Each trains in-process into a temporary folder for a fixed number of episodes (no evaluations) and reads its
``timing.json``: PPO's collection and update frames/s apart and their shares of the loop, KbDDPG's whole loop.
Target: PPO at least 300x the KbDDPG loop's frames/s. Run: ``python benchmarks/train_throughput.py``
(``--worlds 1024`` for the 1,024-world run; ``--ppo-episodes``, ``--kbddpg-episodes`` set the lengths). Peak
resident memory of the process is printed after each run (``ru_maxrss``, so the PPO figure is an upper bound).
"""

from __future__ import annotations

import argparse
import json
import resource
import tempfile
import time
from pathlib import Path

import torch


def train_for(overrides: list[str]) -> dict:
    """timing.json of an in-process training with these Hydra overrides."""
    from uav_torchrl.experiments.common import compose_config
    from uav_torchrl.train import train

    cfg = compose_config("train", [*overrides, "progress=false", "logger=none", "eval_every=0",
                                   "final_eval_episodes=0"])  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        train(cfg, Path(tmp))
        timing = json.loads((Path(tmp) / "timing.json").read_text())
    timing["measured_wall_s"] = time.perf_counter() - start
    return timing


def peak_gb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6  # kilobytes on Linux


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--worlds", type=int, default=256)
    parser.add_argument("--ppo-episodes", type=int, default=768, help="PPO episodes (3 per world at 256 worlds)")
    parser.add_argument("--kbddpg-episodes", type=int, default=2, help="single-world KbDDPG episodes (updates on)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    kb = train_for([f"episodes={args.kbddpg_episodes}", "warmup_frames=500", "algo.actor_delay_frames=0"])
    kb_fps = kb["frames"] / kb["wall_s"]
    print(f"KbDDPG, 1 world: {kb['frames']} frames in {kb['wall_s']:.1f} s = {kb_fps:.1f} frames/s"
          f" (updates {kb['update_s']:.1f} s); peak RSS so far {peak_gb():.2f} GB")  # fmt: skip
    ppo = train_for(["preset=learned_search", f"num_envs={args.worlds}", f"episodes={args.ppo_episodes}"])
    loop = ppo["collect_s"] + ppo["update_s"]
    ppo_fps = ppo["frames"] / ppo["wall_s"]
    print(f"PPO, {args.worlds} worlds: {ppo['frames']} frames in {ppo['wall_s']:.1f} s = {ppo_fps:.0f} frames/s;"
          f" collection {ppo['collect_frames_per_s']:.0f} frames/s ({100 * ppo['collect_s'] / loop:.0f}% of the loop),"
          f" updates {ppo['update_frames_per_s']:.0f} frames/s ({100 * ppo['update_s'] / loop:.0f}%);"
          f" peak RSS {peak_gb():.2f} GB")  # fmt: skip
    print(f"PPO / KbDDPG whole-loop frames/s: {ppo_fps / kb_fps:.0f}x (target >= 300x)")


if __name__ == "__main__":
    main()
