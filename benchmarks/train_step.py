"""Per-update cost at batch 256, side by side in one run: MLP-DDPG, KbDDPG with LeanKAN, KbDDPG with
pykan's MultKAN. Targets: KbDDPG-lean <= 1.5x the MLP update; >= 10x faster than KbDDPG-pykan.

Run: ``python benchmarks/train_step.py [--updates 30]``.
"""

from __future__ import annotations

import argparse
import time

import torch

from uav_torchrl.algos import make_actor, make_critic, make_env, make_loss
from uav_torchrl.baselines import PriorPolicy
from uav_torchrl.envs import EnvConfig
from uav_torchrl.train import update

BASE = {
    "prior": "phi_g - 10*phi_o",
    "extra_nodes": 2,
    "betas": [0.9, 0.999],
    "critic_cells": [512, 512],
    "actor_cells": [256, 256],
    "seed": 0,
}


def time_update(algo: dict, batch, updates: int) -> float:
    env = make_env(EnvConfig(max_steps=60), None, num_envs=1, seed=0)
    actor, critic = make_actor(algo, env), make_critic(algo, env)
    loss, updater = make_loss(actor, critic, 0.99, 0.005)
    opt_a = torch.optim.Adam(loss.actor_network_params.flatten_keys().values(), lr=5e-4)
    opt_c = torch.optim.Adam(loss.value_network_params.flatten_keys().values(), lr=2e-3)
    for _ in range(3):  # warm-up
        update(loss, updater, opt_a, opt_c, batch.clone(), None, 0.0)
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        for _ in range(updates):
            update(loss, updater, opt_a, opt_c, batch.clone(), None, 0.0)
        best = min(best, (time.perf_counter() - start) / updates)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--updates", type=int, default=30)
    args = parser.parse_args()
    env = make_env(EnvConfig(max_steps=60), None, num_envs=8, seed=0)
    batch = env.rollout(40, PriorPolicy(), break_when_any_done=False).reshape(-1)[:256]
    t = {
        "ddpg (MLP)": time_update({**BASE, "name": "ddpg"}, batch, args.updates),
        "kbddpg (LeanKAN)": time_update({**BASE, "name": "kbddpg", "kan_impl": "lean"}, batch, args.updates),
        "kbddpg (pykan)": time_update(
            {**BASE, "name": "kbddpg", "kan_impl": "pykan"}, batch, max(3, args.updates // 5)
        ),
    }
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads; one DDPG update at batch 256")
    for k, v in t.items():
        print(f"  {k:20s} {v * 1e3:8.2f} ms")
    lean, mlp, pyk = t["kbddpg (LeanKAN)"], t["ddpg (MLP)"], t["kbddpg (pykan)"]
    print(f"\nLeanKAN / MLP update:   {lean / mlp:.2f}x (target <= 1.5)")
    print(f"pykan / LeanKAN update: {pyk / lean:.2f}x (target >= 10)")


if __name__ == "__main__":
    main()
