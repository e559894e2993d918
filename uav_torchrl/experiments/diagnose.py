"""Why training does or does not help: ``python -m uav_torchrl.experiments.diagnose checkpoint=PATH``.

Rebuilds the checkpoint's actor and critic, flies the deterministic actor on held-out worlds and
prints :func:`uav_torchrl.algos.diagnostics.held_out_diagnostics` (critic accuracy against Monte-Carlo
returns, over-estimation, |pi - pi0|, the bound's blocked share), plus the per-update diagnostics of
the training log (first and last 10 episodes). Writes ``diagnostics.json`` to the run folder.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from uav_torchrl.experiments.common import CONF
from uav_torchrl.files import atomic_write, strict_json


def diagnose(
    checkpoint: str,
    env: Any,
    episodes: int = 16,
    seed: int = 90_000,
    k_p: float = 10.0,
    grad_pairs: int = 0,
    grad_step: int = 100,
    grad_deltas: tuple[float, ...] = (0.05, 0.2, 0.5),
    grad_repeats: int = 1,
) -> dict[str, Any]:
    """Held-out and training-log diagnostics of the agent in ``checkpoint`` (see the module docstring), and
    with ``grad_pairs`` > 0 the action-gradient check for each perturbation size in ``grad_deltas``
    (``grad_repeats`` futures per pair: > 1 also measures how much of the Monte-Carlo slope is signal)."""
    from uav_torchrl.algos import load_checkpoint, make_actor, make_critic, make_env
    from uav_torchrl.algos.checkpoint import agent_from_state, refuse_policy_only
    from uav_torchrl.algos.diagnostics import action_gradient_check, held_out_diagnostics
    from uav_torchrl.algos.factory import make_algo_loss, sync_critic
    from uav_torchrl.envs import EnvConfig
    from uav_torchrl.training.update import UPDATE_DIAGNOSTICS

    state = load_checkpoint(checkpoint, None, key="checkpoint")
    refuse_policy_only(state, checkpoint, "checkpoint", "critic to diagnose")
    env_config = EnvConfig.from_any(env)
    agent = agent_from_state(state, checkpoint, env_config)  # the file is read once
    cfg = state["config"]
    shell = make_env(agent.env_config(env_config), agent.state_config, num_envs=1, seed=0)  # its observed keys
    actor, critic = make_actor(cfg["algo"], shell), make_critic(cfg["algo"], shell)
    loss, _ = make_algo_loss(actor, critic, cfg["algo"])
    try:
        loss.load_state_dict(state["loss"])
    except (RuntimeError, KeyError) as err:
        raise ValueError(f"checkpoint={checkpoint!r}: the critic does not fit this env ({err})") from err
    sync_critic(loss, critic)
    agent.actor = actor  # the same weights, now beside the critic they were trained with
    windows = int(cfg["state"]["num_windows"])
    held_out = held_out_diagnostics(
        actor,
        critic,
        agent,
        env_config,
        episodes,
        seed,
        float(cfg["algo"]["gamma"]),
        k_p,
        windows,
        float(cfg["algo"]["reward_scale"]),
        start=make_actor(cfg["algo"], shell) if cfg["algo"]["name"] == "kbddpg" else None,  # a fresh actor: the prior
    )
    scale = float(cfg["algo"]["reward_scale"])
    gradient = {
        f"delta={d:g}": action_gradient_check(
            critic,
            agent,
            env_config,
            grad_pairs,
            seed + 1000,
            grad_step,
            d,
            float(cfg["algo"]["gamma"]),
            scale,
            grad_repeats,
        )
        for d in (grad_deltas if grad_pairs > 0 else ())
    }
    rows = list(state["rows"])

    def mean(rs: list[dict[str, float]], k: str) -> float:
        vals = [float(r[k]) for r in rs if k in r and not math.isnan(float(r[k]))]
        return sum(vals) / len(vals) if vals else math.nan

    log = {
        k: {"first10": mean(rows[:10], k), "last10": mean(rows[-10:], k)}
        for k in (*UPDATE_DIAGNOSTICS, "tracking_steps", "collision", "coverage")
    }
    return {
        "checkpoint": checkpoint,
        "episodes_trained": len(rows),
        "held_out": held_out,
        "action_gradient": gradient,
        "training_log": log,
    }


def _main(cfg: DictConfig, out: Path) -> dict[str, Any]:
    result = diagnose(
        str(cfg.checkpoint),
        cfg.env,
        int(cfg.episodes),
        int(cfg.seed),
        float(cfg.k_p),
        int(cfg.grad_pairs),
        int(cfg.grad_step),
        tuple(float(d) for d in cfg.grad_deltas),
        int(cfg.grad_repeats),
    )
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(out / "diagnostics.json", json.dumps(strict_json(result), indent=2, allow_nan=False))
    print(f"{result['checkpoint']} ({result['episodes_trained']} training episodes)")
    for k, v in result["held_out"].items():
        print(f"  {k:24s} {v:10.4f}")
    for name, g in result["action_gradient"].items():  # critic's dQ/da against paired Monte-Carlo returns
        print(f"  action gradient {name:10s} " + "  ".join(f"{k} {v:.3f}" for k, v in g.items()))
    for k, v in result["training_log"].items():
        print(f"  {k:24s} first 10 {v['first10']:10.4f}   last 10 {v['last10']:10.4f}")
    print(f"wrote {out}/diagnostics.json")
    return result


def main() -> None:
    import hydra
    from hydra.core.hydra_config import HydraConfig

    @hydra.main(version_base=None, config_path=str(CONF), config_name="experiments/diagnose")
    def entry(cfg: DictConfig) -> None:
        from uav_torchrl.experiments.common import validate_experiment

        validate_experiment(cfg)
        _main(cfg, Path(HydraConfig.get().runtime.output_dir))

    entry()


if __name__ == "__main__":
    main()
