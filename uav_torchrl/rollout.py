"""Short rollout of the batched env under a simple policy: prints episode metrics, saves a picture.

Run ``python -m uav_torchrl.rollout`` (Hydra: ``env.size=200 num_envs=64 policy=straight``).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import hydra
import torch
from omegaconf import DictConfig, OmegaConf
from tensordict.nn import TensorDictModule

from uav_torchrl.baselines import PriorPolicy
from uav_torchrl.envs import UAVSearchTrackEnv
from uav_torchrl.viz import save_episode_picture

CONF_DIR = str(Path(__file__).resolve().parent.parent / "conf")
POLICIES = ("prior", "straight")


def make_policy(name: str, k_p: float, env: UAVSearchTrackEnv) -> TensorDictModule:
    """The rollout policy named ``name`` (``prior`` or ``straight``)."""
    cfg = env.config
    dim = env.action_spec.shape[-1]
    if name == "prior":
        return PriorPolicy(k_p=k_p, omega_max=cfg.omega_max, action_dim=dim)
    if name == "straight":
        return PriorPolicy(k_p=0.0, omega_max=0.0, action_dim=dim)  # omega clipped to 0
    raise ValueError(f"policy={name!r}: unknown policy, expected one of {POLICIES}")


@torch.no_grad()
def run_episodes(env: UAVSearchTrackEnv, policy: TensorDictModule, picture: Path | None = None) -> dict[str, Any]:
    """One episode per world (worlds that finish early are masked out); returns mean metrics."""
    n, t_max = env.num_envs, env.config.max_steps
    td = env.reset()
    alive = torch.ones(n, dtype=torch.bool)
    ret = torch.zeros(n)
    tracking = torch.zeros(n)
    seen = torch.zeros(n, dtype=torch.bool) | td["target_visible"].squeeze(1)
    collided = torch.zeros(n, dtype=torch.bool)
    coverage = torch.zeros(n)
    length = torch.zeros(n)
    start = time.perf_counter()
    for _ in range(t_max):
        nxt = env.step(policy(td))["next"]
        a = alive.float()
        ret += a * nxt["reward"].squeeze(1)
        vis = nxt["target_visible"].squeeze(1)
        tracking += a * vis.float()
        seen |= alive & vis
        collided |= alive & nxt["terminated"].squeeze(1)
        coverage = torch.where(alive, nxt["coverage"].squeeze(1), coverage)
        length += a
        done = nxt["done"].squeeze(1)
        if picture is not None and bool(alive[0] & done[0]):
            save_episode_picture(env, picture, 0)
        alive &= ~done
        td = nxt
        if not alive.any():
            break
    elapsed = time.perf_counter() - start
    return {
        "episodes": n,
        "mean_reward": ret.mean().item(),
        "collision_rate": collided.float().mean().item(),
        "search_success": seen.float().mean().item(),
        "tracking_steps": tracking.mean().item(),
        "coverage": coverage.mean().item(),
        "episode_length": length.mean().item(),
        "env_steps_per_s": float(length.sum().item() / max(elapsed, 1e-9)),
    }


@hydra.main(version_base=None, config_path=CONF_DIR, config_name="rollout")
def main(cfg: DictConfig) -> dict[str, Any]:
    """Hydra entry point: build env and policy from ``cfg``, run, print and save ``metrics.json``."""
    out = Path(hydra.core.hydra_config.HydraConfig.get().runtime.output_dir)
    env = UAVSearchTrackEnv(cfg.env, num_envs=int(cfg.num_envs), seed=int(cfg.seed))
    policy = make_policy(str(cfg.policy), float(cfg.k_p), env)
    metrics = run_episodes(env, policy, out / "episode.png" if cfg.picture else None)
    print(f"policy={cfg.policy} size={env.config.size} worlds={cfg.num_envs}")
    for key, val in metrics.items():
        print(f"  {key:16s} {val:12.3f}")
    (out / "metrics.json").write_text(json.dumps({"config": OmegaConf.to_container(cfg), "metrics": metrics}, indent=2))
    print(f"wrote {out}/metrics.json" + (" and episode.png" if cfg.picture else ""))
    return metrics


if __name__ == "__main__":
    main()
