"""Short rollout of the batched env under a simple policy: prints episode metrics, saves a picture.

Run ``python -m uav_torchrl.rollout`` (Hydra: ``env.size=200 num_envs=64 policy=straight``).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import hydra
from omegaconf import DictConfig, OmegaConf
from tensordict.nn import TensorDictModuleBase

from uav_torchrl.config import RolloutConfig, run_keys
from uav_torchrl.envs import UAVSearchTrackEnv
from uav_torchrl.episodes import run_batch
from uav_torchrl.files import write_json
from uav_torchrl.policies import make_policy
from uav_torchrl.schema import validate_config

CONF_DIR = str(Path(__file__).resolve().parent.parent / "conf")


def run_episodes(
    env: UAVSearchTrackEnv, policy: TensorDictModuleBase, picture_dir: Path | None = None
) -> dict[str, Any]:
    """One episode per world; returns mean metrics (and world 0's picture ``picture_dir/episode_0.png``)."""
    start = time.perf_counter()
    m = run_batch(env, policy, picture_dir=picture_dir, pictures=1)
    elapsed = time.perf_counter() - start
    return {
        "episodes": env.num_envs,
        "mean_reward": m["reward"].mean().item(),
        "collision_rate": m["collision"].mean().item(),
        "search_success": m["search_success"].mean().item(),
        "tracking_steps": m["tracking_steps"].mean().item(),
        "coverage": m["coverage"].mean().item(),
        "episode_length": m["length"].mean().item(),
        "env_steps_per_s": float(m["length"].sum().item() / max(elapsed, 1e-9)),
    }


#: the run keys of the rollout and their checks (uav_torchrl.config.RolloutConfig; env.* keys are EnvConfig's)
ROLLOUT_KEYS = run_keys(RolloutConfig)


def validate(cfg: DictConfig) -> None:
    """One ValueError naming the first bad key (run keys, then the env group)."""
    validate_config(cfg, ROLLOUT_KEYS)


@hydra.main(version_base=None, config_path=CONF_DIR, config_name="rollout")
def main(cfg: DictConfig) -> dict[str, Any]:
    """Hydra entry point: build env and policy from ``cfg``, run, print and save ``metrics.json``."""
    out = Path(hydra.core.hydra_config.HydraConfig.get().runtime.output_dir)
    validate(cfg)  # one named error before any work
    env = UAVSearchTrackEnv(cfg.env, num_envs=int(cfg.num_envs), seed=int(cfg.seed))
    policy = make_policy(str(cfg.policy), env.config, k_p=float(cfg.k_p), seed=int(cfg.seed))
    metrics = run_episodes(env, policy, out if cfg.picture else None)
    print(f"policy={cfg.policy} size={env.config.size} worlds={cfg.num_envs}")
    for key, val in metrics.items():
        print(f"  {key:16s} {val:12.3f}")
    write_json(out / "metrics.json", {"config": OmegaConf.to_container(cfg), "metrics": metrics})
    print(f"wrote {out}/metrics.json" + (" and episode_0.png" if cfg.picture else ""))
    return metrics


if __name__ == "__main__":
    main()
