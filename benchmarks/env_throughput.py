"""Env throughput: env-steps/s for num_envs in {1, 16, 256, 1024} and sizes {125, 300}.

Fixed-action policy (omega = 0.1). Two columns: ``step`` times ``env.step`` alone (worlds that finished
keep stepping: the cost of the step itself), ``step+reset`` steps through TorchRL's
``step_and_maybe_reset`` so finished worlds get a new random map as a collector would (this fixed
action collides often, so resets are frequent). Prints the per-step cost ratio size 300 / 125
(target <= 1.3: the per-step update is O(R^2), independent of M). Run: ``python benchmarks/env_throughput.py``.

``--reference`` also times ``reference_env.LiteralEnv`` (one world in numpy, the paper's formulas literally:
full-map density update and entropy sum every step) on default maps in the same run and prints the batched
env's throughput at 1024 worlds as a multiple of it (targets: >= 20x step only, >= 15x with resets),
with resets also for ``env.map_bank`` (``--map-bank``, default 256: maps drawn once, reused on resets).
``--bearing-power P`` times ``env.obstacle_bearing_power=P`` beside the nearest-cell bearing (1024 worlds).
``--shield H`` times the safety filter ``env.shield_horizon=H`` beside no filter (1024 worlds, step only).
``--reference-only`` skips the size/num_envs table.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import torch

from uav_torchrl.envs import UAVSearchTrackEnv

sys.path.insert(0, str(Path(__file__).resolve().parent))
from reference_env import LiteralEnv  # noqa: E402


def reference_steps_per_second(steps: int, size: int = 125, seed: int = 0) -> float:
    """LiteralEnv on the batched env's own default maps (a new map after each collision or episode end)."""
    env = UAVSearchTrackEnv(num_envs=1, size=size, seed=seed)
    elapsed, done = 0.0, 0
    while done < steps:
        td = env.reset()
        maps = env.world_maps(0)
        ref = LiteralEnv(env.config, maps["obstacle"], maps["occlusion"], seed=seed + done)
        ref.reset(td["uav_position"][0].numpy(), float(td["uav_heading"][0, 0]), td["target_position"][0].numpy(), 0.0)
        start = time.perf_counter()
        for _ in range(min(env.config.max_steps, steps - done)):
            done += 1
            if ref.step(0.1)[1]:  # collided: a new world
                break
        elapsed += time.perf_counter() - start
    return done / elapsed


def steps_per_second(num_envs: int, size: int, steps: int, reset: bool = True, **env_keys: Any) -> float:
    """env-steps/s of the batched env (``env_keys``: further EnvConfig keys, e.g. compile_fov, map_bank)."""
    env = UAVSearchTrackEnv(num_envs=num_envs, size=size, seed=0, **env_keys)
    td = env.reset()
    td["action"] = torch.full((num_envs, 1), 0.1)
    action = td["action"].clone()
    for _ in range(5):  # warm-up
        _, td = env.step_and_maybe_reset(td) if reset else (None, env.step(td)["next"])
        td["action"] = action
    start = time.perf_counter()
    for _ in range(steps):
        if reset:
            _, td = env.step_and_maybe_reset(td)
        else:
            td = env.step(td)["next"]
        td["action"] = action
    return num_envs * steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=200, help="timed steps per configuration")
    parser.add_argument("--threads", type=int, default=0, help="torch threads (0: torch default)")
    parser.add_argument("--compile", action="store_true", help="also time env.compile_fov=true at 1024 worlds")
    parser.add_argument("--reference", action="store_true", help="also time the literal numpy single-world env")
    parser.add_argument("--reference-only", action="store_true", help="only the reference comparison")
    parser.add_argument("--map-bank", type=int, default=256, help="env.map_bank of the reference comparison's bank row")
    parser.add_argument(
        "--bearing-power",
        type=float,
        default=0.0,
        help="also time env.obstacle_bearing_power=P (1024 worlds, step only)",
    )
    parser.add_argument("--shield", type=int, default=0, help="also time env.shield_horizon=H (1024 worlds, step only)")
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, {args.steps} steps each")
    rates: dict[tuple[int, int], float] = {}
    if not args.reference_only:
        print(f"{'num_envs':>9} {'size':>5} {'step':>12} {'step+reset':>12}   (env-steps/s)")
        for n in (1, 16, 256, 1024):
            for size in (125, 300):
                steps = args.steps if n >= 16 else args.steps * 4
                rates[n, size] = r = steps_per_second(n, size, steps, reset=False)
                with_reset = steps_per_second(n, size, steps)
                print(f"{n:>9} {size:>5} {r:>12,.0f} {with_reset:>12,.0f}")
        print("\nper-step cost ratio size 300 / size 125, env.step only (target <= 1.3):")
        for n in (1, 16, 256, 1024):
            print(f"  num_envs={n:<5} {rates[n, 125] / rates[n, 300]:.3f}")
        print(f"\nnum_envs=1024 size=125: {rates[1024, 125]:,.0f} env-steps/s (target >= 100,000)")
    if args.reference or args.reference_only:
        ref = reference_steps_per_second(args.steps * 10)
        step_only = rates.get((1024, 125)) or steps_per_second(1024, 125, args.steps, reset=False)
        with_reset = steps_per_second(1024, 125, args.steps)
        banked = steps_per_second(1024, 125, args.steps, map_bank=args.map_bank)
        print(f"\nliteral numpy single-world env (reference_env.py), size 125: {ref:,.0f} env-steps/s")
        print(f"  batched, 1024 worlds, step only:  {step_only / ref:6.1f}x the reference (target >= 20)")
        print(f"  batched, 1024 worlds, with reset: {with_reset / ref:6.1f}x the reference (target >= 15)")
        print(f"  same, env.map_bank={args.map_bank}:     {banked / ref:6.1f}x the reference")
    if args.bearing_power > 0:  # the weighted obstacle bearing (beyond the paper) against the nearest cell
        plain = steps_per_second(1024, 125, args.steps, reset=False)
        weighted = steps_per_second(1024, 125, args.steps, reset=False, obstacle_bearing_power=args.bearing_power)
        print(f"\nenv.obstacle_bearing_power={args.bearing_power:g}, num_envs=1024 size=125, step only:")
        print(f"  nearest cell {plain:,.0f}  weighted {weighted:,.0f} env-steps/s  ratio {weighted / plain:.2f}")
    if args.shield > 0:  # the safety filter on the heading rate (beyond the paper) against none
        plain = steps_per_second(1024, 125, args.steps, reset=False)
        shielded = steps_per_second(1024, 125, args.steps, reset=False, shield_horizon=args.shield)
        print(f"\nenv.shield_horizon={args.shield}, num_envs=1024 size=125, step only:")
        print(f"  no filter {plain:,.0f}  filter {shielded:,.0f} env-steps/s  ratio {shielded / plain:.2f}")
    if args.compile:
        print("\ncompile_fov=true (torch.compile of the FOV kernel), num_envs=1024:")
        for size in (125, 300):
            eager = steps_per_second(1024, size, args.steps, reset=False)
            comp = steps_per_second(1024, size, args.steps, reset=False, compile_fov=True)
            print(f"  size={size}: eager {eager:,.0f}  compiled {comp:,.0f} env-steps/s  ratio {comp / eager:.2f}")


if __name__ == "__main__":
    main()
