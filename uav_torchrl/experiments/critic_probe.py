"""Can a critic learn the action slope? ``python -m uav_torchrl.experiments.critic_probe checkpoint=PATH``.

Offline policy evaluation in minutes instead of a training run: a checkpoint's starting actor (for
KbDDPG the prior behind the run's GP; ``actor=trained`` for the trained one) flies ``worlds`` x ``episodes``
episodes with Gaussian exploration noise ``sigma``; a fresh critic of the checkpoint's shape fits Q by 1-step
TD toward the same actor's deterministic action at s' (Eq. 15 with the actor held fixed: what DDPG's critic
does while the anchored actor stays at its start); then the action-gradient check
(:func:`uav_torchrl.algos.diagnostics.action_gradient_check`, ``grad_repeats`` futures per pair) says whether
its dQ/da follows the Monte-Carlo slope. Writes ``critic_probe.json``.
"""

from __future__ import annotations

import copy
import json
import time
from pathlib import Path
from typing import Any

import torch
from omegaconf import DictConfig, OmegaConf

from uav_torchrl.experiments.common import CONF
from uav_torchrl.files import atomic_write, strict_json


def collect(
    agent: Any, env_config: Any, worlds: int, episodes: int, sigma: float, seed: int, reward_scale: float
) -> dict[str, torch.Tensor]:
    """Transitions (s, a, r * reward_scale, s', pi(s'), terminated) of ``agent``'s actor plus N(0, sigma^2)
    noise; truncated last steps are dropped (no next state), steps after an episode's end are not stored."""
    from uav_torchrl.algos.diagnostics import _agent_env
    from uav_torchrl.algos.factory import OBS

    env_config, env, policy = _agent_env(agent, env_config, worlds, seed, "cpu")
    lo, hi = -float(env_config.omega_max), float(env_config.omega_max)
    noise = torch.Generator().manual_seed(seed)
    cols: dict[str, list[torch.Tensor]] = {k: [] for k in ("obs", "action", "reward", "next_obs", "next_pi", "term")}
    with torch.no_grad():
        for _ in range(episodes):
            td, prev = env.reset(), None
            alive = torch.ones(worlds, dtype=torch.bool)
            for _ in range(env_config.max_steps):
                td = policy(td)
                pi = td["action"].clone()
                if prev is not None:  # the previous step's transition, now that its next state is known
                    keep = prev["alive"]
                    for k in ("obs", "action", "reward", "term"):
                        cols[k].append(prev[k][keep])
                    cols["next_obs"].append(td[OBS][keep].clone())
                    cols["next_pi"].append(pi[keep])
                a = (pi + sigma * torch.randn(pi.shape, generator=noise)).clamp(lo, hi)
                td.set("action", a)
                nxt = env.step(td)["next"]
                prev = {"obs": td[OBS].clone(), "action": a, "alive": alive.clone()}
                prev |= {"reward": nxt["reward"][:, 0] * reward_scale, "term": nxt["terminated"][:, 0].float()}
                alive = alive & ~nxt["done"][:, 0]
                td = nxt
    return {k: torch.cat(v) for k, v in cols.items()}


def fit_critic(
    critic: Any,
    data: dict[str, torch.Tensor],
    gamma: float,
    updates: int,
    batch_size: int,
    lr: float,
    tau: float,
    seed: int,
) -> dict[str, float]:
    """Q(s, a) <- r + gamma (1 - terminated) Q'(s', pi(s')) by Adam on uniform minibatches, Q' the soft-updated
    target copy (Table 1's tau); returns the TD loss on the first and the last 100 updates."""
    net = critic.module
    target = copy.deepcopy(net)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    g = torch.Generator().manual_seed(seed)
    n, losses = len(data["reward"]), []
    for _ in range(updates):
        i = torch.randint(0, n, (batch_size,), generator=g)
        with torch.no_grad():
            q_next = target(data["next_obs"][i], data["next_pi"][i]).squeeze(-1)
            y = data["reward"][i] + gamma * (1 - data["term"][i]) * q_next
        loss = ((net(data["obs"][i], data["action"][i]).squeeze(-1) - y) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        with torch.no_grad():
            for p, tp in zip(net.parameters(), target.parameters(), strict=True):
                tp.lerp_(p, tau)
        losses.append(loss.item())
    head, tail = losses[:100], losses[-100:]
    return {"td_loss_first": sum(head) / max(len(head), 1), "td_loss_last": sum(tail) / max(len(tail), 1)}


def critic_probe(cfg: DictConfig | dict[str, Any]) -> dict[str, Any]:
    """Collect, fit and check (module docstring); the result dict holds the settings, the transition count,
    the fit's TD losses and the action-gradient check's numbers."""
    from uav_torchrl.algos import agent_from_checkpoint, load_checkpoint, make_critic, make_env
    from uav_torchrl.algos.diagnostics import action_gradient_check
    from uav_torchrl.envs import EnvConfig
    from uav_torchrl.evaluate import start_agent_from_checkpoint

    t0 = time.perf_counter()
    torch.manual_seed(int(cfg["seed"]))
    env_config = EnvConfig.from_any(cfg["env"])
    algo = dict(load_checkpoint(str(cfg["checkpoint"]), None, key="checkpoint")["config"]["algo"])
    agent = agent_from_checkpoint(str(cfg["checkpoint"]), env_config)
    if cfg["actor"] == "start":
        agent = start_agent_from_checkpoint(str(cfg["checkpoint"]), env_config, agent, algo)
    gamma = float(algo["gamma"]) if cfg["gamma"] is None else float(cfg["gamma"])
    scale = float(algo["reward_scale"])
    data = collect(
        agent, env_config, int(cfg["worlds"]), int(cfg["episodes"]), float(cfg["sigma"]), int(cfg["seed"]), scale
    )
    shell = make_env(agent.env_config(env_config), agent.state_config, num_envs=1, seed=0)
    critic = make_critic(algo, shell)
    fit = fit_critic(
        critic,
        data,
        gamma,
        int(cfg["updates"]),
        int(cfg["batch_size"]),
        float(cfg["lr"]),
        float(cfg["tau"]),
        int(cfg["seed"]),
    )
    check = action_gradient_check(
        critic,
        agent,
        env_config,
        int(cfg["grad_pairs"]),
        int(cfg["seed"]) + 91_000,
        int(cfg["grad_step"]),
        float(cfg["grad_delta"]),
        gamma,
        scale,
        int(cfg["grad_repeats"]),
    )
    settings = {
        k: cfg[k] for k in ("actor", "sigma", "worlds", "episodes", "updates", "batch_size", "lr", "tau", "seed")
    }
    return {
        "checkpoint": str(cfg["checkpoint"]),
        **settings,
        "gamma": gamma,
        "transitions": len(data["reward"]),
        **fit,
        **check,
        "seconds": time.perf_counter() - t0,
    }


def main() -> None:
    import hydra
    from hydra.core.hydra_config import HydraConfig

    @hydra.main(version_base=None, config_path=str(CONF), config_name="experiments/critic_probe")
    def entry(cfg: DictConfig) -> None:
        from uav_torchrl.experiments.common import validate_experiment

        validate_experiment(cfg)
        out = Path(HydraConfig.get().runtime.output_dir)
        result = critic_probe(OmegaConf.to_container(cfg, resolve=True))  # type: ignore[arg-type]
        out.mkdir(parents=True, exist_ok=True)
        atomic_write(out / "critic_probe.json", json.dumps(strict_json(result), indent=2, allow_nan=False))
        for k, v in result.items():
            print(f"  {k:20s} {v}")
        print(f"wrote {out}/critic_probe.json")

    entry()


if __name__ == "__main__":
    main()
