"""Per-update cost at batch 256, side by side in one run, against the machine's own GEMM floor.

Prints, in one run: the GEMM rate measured on the spot (256x512 @ 512x512), each variant's matmul FLOPs
per update (counted by a dispatch mode on the real update), the resulting floor (FLOPs / GEMM rate), and
each variant's time as a multiple of that floor and of a minimal hand-written pure-PyTorch DDPG update of
the same shapes (MLP actor 256-256, ReLU critic 512-512, Adam, soft update; no TorchRL, no TensorDict).
Variants use the shipped ``conf/algo/*.yaml`` (KbDDPG with its prior anchor stored per transition, as
train() does) and train.yaml's ``adam: fused``; the "loop Adam" rows show torch's default CPU Adam.
Targets: KbDDPG no slower than the hand-written update; goal <= 1.5x the floor.

Run: ``python benchmarks/train_step.py [--updates 30] [--threads N] [--pykan]``.
"""

from __future__ import annotations

import argparse
import copy
import time
from collections.abc import Callable
from pathlib import Path

import torch
from omegaconf import OmegaConf
from tensordict import TensorDictBase
from torch import nn
from torch.utils._python_dispatch import TorchDispatchMode

from uav_torchrl.algos import make_actor, make_critic, make_env
from uav_torchrl.algos.factory import make_algo_loss
from uav_torchrl.baselines import PriorPolicy
from uav_torchrl.envs import EnvConfig
from uav_torchrl.training.update import ANCHOR_KEY, make_adam, update

CONF = Path(__file__).resolve().parent.parent / "conf" / "algo"
BATCH = 256
aten = torch.ops.aten


def algo_config(name: str, **overrides) -> dict:
    """A shipped algo config (``conf/algo/NAME.yaml``) with ``seed`` resolved to 0."""
    cfg = OmegaConf.merge(OmegaConf.load(CONF / f"{name}.yaml"), {"seed": 0}, overrides)
    return OmegaConf.to_container(cfg, resolve=True)


class MatmulFlops(TorchDispatchMode):
    """Counts 2 m k n FLOPs per mm / addmm / bmm that runs under it (forward and backward alike)."""

    def __init__(self) -> None:
        super().__init__()
        self.flops = 0

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        out = func(*args, **(kwargs or {}))
        if func is aten.mm.default:
            (m, k), n = args[0].shape, args[1].shape[1]
            self.flops += 2 * m * k * n
        elif func is aten.addmm.default:
            (m, k), n = args[1].shape, args[2].shape[1]
            self.flops += 2 * m * k * n
        elif func is aten.bmm.default:
            b, m, k = args[0].shape
            self.flops += 2 * b * m * k * args[1].shape[2]
        return out


def best_time(fn: Callable[[], object], n: int, repeats: int = 5) -> float:
    """Best mean seconds per call over ``repeats`` runs of ``n`` calls (after 3 warm-up calls)."""
    for _ in range(3):
        fn()
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - start) / n)
    return best


def gemm_gflops() -> float:
    a, w = torch.randn(BATCH, 512), torch.randn(512, 512)
    return 2 * BATCH * 512 * 512 / best_time(lambda: a @ w, 300) / 1e9


def ours(algo: dict, batch: TensorDictBase, adam: str = "fused") -> Callable[[], object]:
    """Our training update (uav_torchrl.training.update.update) as train() calls it with this algo config."""
    env = make_env(EnvConfig(max_steps=60), None, num_envs=1, seed=0)
    actor, critic = make_actor(algo, env), make_critic(algo, env)
    anchor = copy.deepcopy(actor)
    if algo["prior_weight"] > 0:  # train() stores pi0(s) with each transition
        with torch.no_grad():
            batch = batch.clone().set(ANCHOR_KEY, anchor(batch.select("policy_observation").clone())["action"])
    loss, updater = make_algo_loss(actor, critic, algo)
    betas = tuple(algo["betas"])
    opt_a = make_adam(loss.actor_network_params.flatten_keys().values(), algo["lr_actor"], betas, adam)
    opt_c = make_adam(loss.value_network_params.flatten_keys().values(), algo["lr_critic"], betas, adam)
    kw = dict(reward_scale=algo["reward_scale"], anchor=anchor, anchor_weight=algo["prior_weight"])
    return lambda: update(loss, updater, opt_a, opt_c, batch.clone(), None, 0.0, **kw)


def hand_written(batch: TensorDictBase, fused: bool = True) -> Callable[[], object]:
    """A minimal pure-PyTorch DDPG update of the MLP-DDPG shapes: the reference for framework overhead
    (with the same Adam kernel as ours, so the difference is the framework, not the optimiser)."""
    obs, act = batch["policy_observation"], batch["action"]
    nobs, rew = batch["next", "policy_observation"], batch["next", "reward"]
    alive = 1.0 - batch["next", "terminated"].float()
    n = obs.shape[-1]
    actor = nn.Sequential(nn.Linear(n, 256), nn.Tanh(), nn.Linear(256, 256), nn.Tanh(), nn.Linear(256, 1), nn.Tanh())
    critic = nn.Sequential(nn.Linear(n + 1, 512), nn.ReLU(), nn.Linear(512, 512), nn.ReLU(), nn.Linear(512, 1))
    actor_t, critic_t = copy.deepcopy(actor).requires_grad_(False), copy.deepcopy(critic).requires_grad_(False)
    opt_a = torch.optim.Adam(actor.parameters(), 5e-4, fused=fused or None)
    opt_c = torch.optim.Adam(critic.parameters(), 2e-3, fused=fused or None)
    online = [*actor.parameters(), *critic.parameters()]
    target = [*actor_t.parameters(), *critic_t.parameters()]

    def step() -> None:
        with torch.no_grad():
            y = rew + 0.99 * alive * critic_t(torch.cat((nobs, actor_t(nobs)), -1))
        loss_c = ((critic(torch.cat((obs, act), -1)) - y) ** 2).mean()
        opt_c.zero_grad()
        loss_c.backward()
        opt_c.step()
        critic.requires_grad_(False)
        loss_a = -critic(torch.cat((obs, actor(obs)), -1)).mean()
        opt_a.zero_grad()
        loss_a.backward()
        opt_a.step()
        critic.requires_grad_(True)
        with torch.no_grad():
            torch._foreach_lerp_(target, online, 0.005)

    return step


def count_flops(fn: Callable[[], object]) -> int:
    with MatmulFlops() as counter:
        fn()
    return counter.flops


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--updates", type=int, default=30)
    parser.add_argument("--threads", type=int, default=torch.get_num_threads())
    parser.add_argument("--pykan", action="store_true", help="also time KbDDPG with pykan's MultKAN (slow)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    env = make_env(EnvConfig(max_steps=60), None, num_envs=8, seed=0)
    batch = env.rollout(40, PriorPolicy(), break_when_any_done=False).reshape(-1)[:BATCH]
    variants = {
        "hand-written DDPG (MLP)": hand_written(batch),
        "hand-written, loop Adam": hand_written(batch, fused=False),
        "ddpg (MLP)": ours(algo_config("ddpg"), batch),
        "kbddpg, loop Adam": ours(algo_config("kbddpg"), batch, adam="for_loop"),
        "kbddpg (LeanKAN)": ours(algo_config("kbddpg"), batch),
        "kbddpg_paper (LeanKAN)": ours(algo_config("kbddpg_paper"), batch),
    }
    if args.pykan:
        variants["kbddpg (pykan)"] = ours(algo_config("kbddpg", kan_impl="pykan"), batch)
    rate = gemm_gflops()
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads; one update at batch {BATCH}")
    print(f"GEMM 256x512 @ 512x512: {rate:.0f} GFLOP/s (measured now)\n")
    print(f"  {'variant':26s} {'ms':>7s} {'GFLOP':>7s} {'floor ms':>9s} {'x floor':>8s} {'x hand':>7s}")
    times: dict[str, float] = {}
    for name, fn in variants.items():
        n = max(3, args.updates // 5) if "pykan" in name else args.updates
        times[name] = best_time(fn, n)
        flops = count_flops(fn)
        floor = flops / (rate * 1e9)
        ref = times["hand-written DDPG (MLP)"]
        print(
            f"  {name:26s} {times[name] * 1e3:7.2f} {flops / 1e9:7.3f} {floor * 1e3:9.2f} "
            f"{times[name] / floor:8.2f} {times[name] / ref:7.2f}"
        )
    lean, mlp = times["kbddpg (LeanKAN)"], times["ddpg (MLP)"]
    print(f"\nKbDDPG / hand-written: {lean / times['hand-written DDPG (MLP)']:.2f}x (target <= 1.0)")
    print(f"LeanKAN / MLP update:  {lean / mlp:.2f}x (target <= 1.5)")
    if args.pykan:
        print(f"pykan / LeanKAN:       {times['kbddpg (pykan)'] / lean:.2f}x (>= 10 expected)")


if __name__ == "__main__":
    main()
