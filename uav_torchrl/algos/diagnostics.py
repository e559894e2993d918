"""Why does (or doesn't) a DDPG update help? Held-out diagnostics of an actor-critic pair.

:func:`held_out_diagnostics` runs the deterministic actor on held-out worlds and reports, on the
states it visits: the critic's accuracy against the discounted Monte-Carlo return of those episodes
(correlation and bias; bias > 0 is over-estimation), how far the actor has moved from its start pi0 (the
actor training began from, KbDDPG: its compiled prior, whatever ``algo.prior`` is; without one the paper's
clip(phi_g - k_p phi_o)) (mean |pi - pi0|, overall and in free flight), and the share of
states where the action bound zeroes the actor's gradient. The per-update counterparts (actor
gradient norm, blocked share, mean Q) are logged by ``uav_torchrl.training.update.update``.
"""

from __future__ import annotations

import math
from typing import Any

import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torch import nn

from uav_torchrl.algos.checkpoint import TrainedAgent
from uav_torchrl.algos.factory import OBS, action_bound_of
from uav_torchrl.baselines.prior import _PriorHeadingRate
from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv
from uav_torchrl.transforms import state_feature_names

#: the Monte-Carlo return of a step is compared with Q only when it is exact (the episode terminated)
#: or at least TAIL_STEPS steps of the episode follow it, so the truncated tail weighs at most
#: gamma ** TAIL_STEPS (0.99 ** 250 = 0.08) of an infinite-horizon return (T // 2 for shorter episodes)
TAIL_STEPS = 250
DIAGNOSTIC_FIELDS = (
    "critic_corr",
    "critic_bias",
    "critic_rel_bias",
    "policy_shift",
    "policy_shift_free",
    "correction_mean_free",
    "correction_compass_r",
    "correction_cue_r",
    "prior_saturated_share",
    "bound_blocked_share",
    "critic_dead_units",
)


def discounted_returns(rewards: torch.Tensor, alive: torch.Tensor, gamma: float) -> torch.Tensor:
    """G_t = sum_k gamma^k r_{t+k} over each world's own steps ([T, n] tensors, ``alive`` masks the
    steps that belong to the episode); the sum stops where the episode ends (Sec 2.3, Eq. 13)."""
    g = torch.zeros_like(rewards)
    acc = torch.zeros_like(rewards[0])
    for t in range(rewards.shape[0] - 1, -1, -1):
        acc = torch.where(alive[t], rewards[t] + gamma * acc, torch.zeros_like(acc))
        g[t] = acc
    return g


def prior_raw(obs: torch.Tensor, num_windows: int, k_p: float) -> torch.Tensor:
    """phi_g - k_p phi_o [..., 1] from the policy state, unclipped: the baselines' prior formula
    (:class:`uav_torchrl.baselines.PriorPolicy`) on the state's (rho, phi) pairs."""
    names = state_feature_names(num_windows)
    ig, io = names.index("rho_g"), names.index("rho_o")
    return _PriorHeadingRate(k_p, math.inf, 1)(obs[..., ig : ig + 2], obs[..., io : io + 2])


def prior_action(obs: torch.Tensor, num_windows: int, k_p: float, omega_max: float) -> torch.Tensor:
    """pi0(s) = clip(phi_g - k_p phi_o) read from the policy state (the prior compiled into KbDDPG)."""
    return prior_raw(obs, num_windows, k_p).clamp(-omega_max, omega_max)


def _agent_env(
    agent: TrainedAgent,
    env_config: EnvConfig,
    worlds: int,
    seed: int,
    device: str | torch.device,
    world_seeds: list[int] | None = None,
) -> tuple[EnvConfig, Any, Any]:
    """The agent's env config, its env (with the GP fill it was trained with) and its policy."""
    env_config = agent.env_config(env_config)
    base = UAVSearchTrackEnv(env_config, num_envs=worlds, seed=seed, world_seeds=world_seeds, device=device)
    return env_config, agent.wrap(base), agent.policy(env_config)


@torch.no_grad()
def _rollout(
    agent: TrainedAgent, env_config: EnvConfig, episodes: int, seed: int, device: str | torch.device = "cpu"
) -> dict[str, torch.Tensor]:
    """One episode per world of the deterministic actor: states, actions, rewards, masks ([T, n, ...], on the CPU)."""
    env_config, env, policy = _agent_env(agent, env_config, episodes, seed, device)
    td = env.reset()
    alive = torch.ones(episodes, dtype=torch.bool, device=env.device)
    keys = ("obs", "action", "reward", "alive", "terminated", "free", "heading")
    rec: dict[str, list[torch.Tensor]] = {k: [] for k in keys}
    names = agent.state_names(env_config)
    flag_columns = [names.index("obstacle_visible"), names.index("target_visible")]  # flags as the actor sees them
    for _ in range(env_config.max_steps):
        td = policy(td)
        nxt = env.step(td)["next"]
        rec["obs"].append(td[OBS].clone())
        rec["action"].append(td["action"].clone())
        rec["reward"].append(nxt["reward"][:, 0])
        rec["alive"].append(alive.clone())
        rec["terminated"].append(nxt["terminated"][:, 0] & alive)
        rec["free"].append((td[OBS][:, flag_columns] == 0).all(dim=1))
        rec["heading"].append(td["uav_heading"][:, 0].clone())
        alive = alive & ~nxt["done"][:, 0]
        td = nxt
        if not alive.any():
            break
    return {k: torch.stack(v).cpu() for k, v in rec.items()}


def held_out_diagnostics(
    actor: TensorDictModule,
    critic: TensorDictModule,
    agent: TrainedAgent,
    env_config: EnvConfig,
    episodes: int = 8,
    seed: int = 90_000,
    gamma: float = 0.99,
    k_p: float = 10.0,
    num_windows: int = 12,
    reward_scale: float = 1.0,
    start: TensorDictModule | None = None,
) -> dict[str, float]:
    """The diagnostics of ``DIAGNOSTIC_FIELDS`` on ``episodes`` held-out worlds seeded ``seed``.

    ``actor`` and ``critic`` are the training modules (they hold the current weights). Q is compared
    with the return of the rewards times ``reward_scale`` (what the critic was trained on); the bias
    is reported back in reward units. ``start``: the actor training began from (pi0 of ``policy_shift`` and of
    ``prior_saturated_share``); None reads pi0 = clip(phi_g - k_p phi_o) off the state (the paper's prior, e.g. for
    a baseline with no prior).
    """
    dev = next(critic.parameters()).device  # the rollout runs there; the records come back to the CPU
    rec = _rollout(agent, env_config, episodes, seed, dev)
    steps = rec["alive"].shape[0]
    g = discounted_returns(rec["reward"] * reward_scale, rec["alive"], gamma)
    ended = rec["terminated"].any(0)  # worlds whose episode terminated: their returns are exact
    left = torch.arange(steps, 0, -1)[:, None].expand_as(rec["alive"])  # steps left in the rollout
    tail = min(TAIL_STEPS, env_config.max_steps // 2)  # short test episodes: half the episode
    valid = rec["alive"] & (ended[None, :] | (left >= tail))
    out = dict.fromkeys(DIAGNOSTIC_FIELDS, math.nan)
    if int(valid.sum()) >= 2:
        with torch.no_grad():
            q = _q(critic, rec["obs"][valid].to(dev), rec["action"][valid].to(dev)).cpu()
        ret = g[valid]
        out["critic_corr"] = float(torch.corrcoef(torch.stack((q, ret)))[0, 1])
        out["critic_bias"] = float((q - ret).mean()) / reward_scale
        out["critic_rel_bias"] = float((q - ret).mean() / ret.std().clamp(min=1e-9))
    alive = rec["alive"]
    obs, act = rec["obs"][alive], rec["action"][alive]
    omega_max = float(env_config.omega_max)
    start_bound = action_bound_of(start)
    if start_bound is not None:  # the start's own raw output (a prior with a cue term saturates where it steers)
        with torch.no_grad():
            raw0 = start_bound.raw(obs.to(dev))[..., :1].cpu()
    else:
        raw0 = prior_raw(obs, num_windows, k_p)
    if start is not None:  # the start's own action on the same states (a prior with other terms, e.g. phi_s)
        with torch.no_grad():
            td = TensorDict({start.in_keys[0]: obs.to(dev)}, batch_size=obs.shape[:1])
            pi0 = start(td)["action"][..., :1].cpu()
    else:
        pi0 = raw0.clamp(-omega_max, omega_max)
    correction = (act[..., :1] - pi0).squeeze(-1)
    out["policy_shift"] = float(correction.abs().mean())
    free = rec["free"][alive]
    if free.any():
        out["policy_shift_free"] = float(correction[free].abs().mean())
        out["correction_mean_free"] = float(correction[free].mean())
        out["correction_compass_r"] = compass_r(correction[free], rec["heading"][alive][free])
        names = agent.state_names(env_config)
        if "phi_s" in names:  # a search cue in the state: does the learned correction steer by it?
            out["correction_cue_r"] = pearson_r(correction[free], obs[free, names.index("phi_s")])
    out["prior_saturated_share"] = float((raw0.abs() > omega_max).float().mean())
    out["critic_dead_units"] = dead_unit_share(critic, obs.to(dev), act.to(dev))
    bound = action_bound_of(actor)
    if bound is not None:  # where the actor's gradient dQ/da * da/draw is zeroed by the bound
        obs = obs.to(dev)
        with torch.no_grad():
            raw = bound.raw(obs)
        out["bound_blocked_share"] = float(((raw < bound.low) | (raw > bound.high)).float().mean())
    return out


def dead_unit_share(critic: TensorDictModule, obs: torch.Tensor, action: torch.Tensor) -> float:
    """Share of the critic's ReLU hidden units (all layers together) that output 0 on every one of the given
    (state, action) pairs: dead units, which no longer learn (their Adam moments decay into float32
    denormals, see ``flush_denormal``). For a leaky ReLU, the units below 0 on every pair (they learn
    through the 0.01 slope only). NaN for a critic without either (the paper's tanh)."""
    outputs: list[torch.Tensor] = []
    relus = [m for m in critic.modules() if isinstance(m, nn.ReLU | nn.LeakyReLU)]
    hooks = [m.register_forward_hook(lambda _m, _i, out: outputs.append(out.detach())) for m in relus]
    try:
        with torch.no_grad():
            _q(critic, obs, action)
    finally:
        for h in hooks:
            h.remove()
    if not outputs:
        return math.nan
    dead = sum(int(((o.reshape(-1, o.shape[-1]) > 0).sum(0) == 0).sum()) for o in outputs)
    return dead / sum(o.shape[-1] for o in outputs)


def compass_r(values: torch.Tensor, heading: torch.Tensor) -> float:
    """Multiple correlation R of ``values`` with (cos, sin) of the world-frame heading (least squares
    with an intercept): 0 when the values do not depend on the compass direction, 1 when they are a
    sinusoid of it. NaN for fewer than 4 points or constant values."""
    if values.numel() < 4 or float(values.std()) == 0.0:
        return math.nan
    x = torch.stack((torch.ones_like(heading), torch.cos(heading), torch.sin(heading)), dim=1).double()
    y = values.double()[:, None]
    fit = x @ torch.linalg.lstsq(x, y).solution
    ss_res, ss_tot = float(((y - fit) ** 2).sum()), float(((y - y.mean()) ** 2).sum())
    return math.sqrt(max(0.0, 1.0 - ss_res / ss_tot))


def pearson_r(x: torch.Tensor, y: torch.Tensor) -> float:
    """Pearson correlation of two 1-D tensors (float64); NaN for fewer than 4 points or a constant one:
    ``correction_cue_r`` reads how far the free-flight correction pi - pi0 follows the search cue phi_s."""
    if x.numel() < 4 or float(x.std()) == 0.0 or float(y.std()) == 0.0:
        return math.nan
    return float(torch.corrcoef(torch.stack((x.double(), y.double())))[0, 1])


def _q(critic: TensorDictModule, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
    td = TensorDict({OBS: obs, "action": action}, batch_size=[obs.shape[0]])
    return critic(td)["state_action_value"].squeeze(-1)


def repeat_reliability(samples: torch.Tensor) -> float:
    """Share of the variance of ``samples`` [n, R] (R >= 2 repetitions of one quantity for each of n items)
    that the items share across repetitions: mean covariance of distinct repetition pairs over their mean
    variance (for R = 2 the split-half correlation). 1: the repetitions agree; 0: pure noise."""
    n, reps = samples.shape
    if reps < 2 or n < 3:
        return math.nan
    c = torch.cov(samples.T.double())
    var = float(c.diagonal().mean())
    between = float((c.sum() - c.diagonal().sum()) / (reps * (reps - 1)))
    return between / var if var > 0 else math.nan


@torch.no_grad()
def action_gradient_check(
    critic: TensorDictModule,
    agent: TrainedAgent,
    env_config: EnvConfig,
    pairs: int = 64,
    seed: int = 91_000,
    at_step: int = 100,
    delta: float = 0.2,
    gamma: float = 0.99,
    reward_scale: float = 1.0,
    repeats: int = 1,
) -> dict[str, float]:
    """Does the critic's action gradient point the way the return does? Each of ``pairs`` worlds
    is flown twice with common random numbers (two copies of one world seed: same map, target and noise
    draws); the agent's deterministic actor flies both until step ``at_step``, where one copy takes
    pi(s) + ``delta`` and the other pi(s) - ``delta`` for one step, then the actor again. The Monte-Carlo
    finite difference (G+ - G-) / (a+ - a-) of the discounted returns from that step estimates dQ^pi/da at
    pi(s), the direction the DDPG actor update follows; it is compared, pair by pair, with the critic's own
    (Q(s, a+) - Q(s, a-)) / (a+ - a-). Returns the sign agreement, the correlation and both mean magnitudes
    (returns scaled by ``reward_scale``, as the critic learnt them), over pairs alive at ``at_step``.

    ``repeats`` > 1 flies each pair that many times from the same state at ``at_step``, each repetition with
    its own common random numbers from that step on (`reseed_worlds`); the Monte-Carlo slope is their mean,
    ``grad_mc_reliability`` (:func:`repeat_reliability`) the share of a single slope's variance that is the
    state's expected slope rather than the noise of one future, and ``grad_corr_ceiling`` the correlation a
    perfect critic's slope would have with the mean of ``repeats`` samples (Spearman-Brown)."""
    dev = next(critic.parameters()).device
    copies = 2 * repeats
    seeds = [seed + k for k in range(pairs) for _ in range(copies)]
    env_config, env, policy = _agent_env(agent, env_config, copies * pairs, seed, dev, seeds)
    base = getattr(env, "base_env", env)
    # fresh common random numbers per (pair, repetition), shared by its +/- copies
    reseeds = [(seed + 1) * 1_000_003 + i // 2 for i in range(copies * pairs)]
    sign = torch.tensor([1.0, -1.0], device=dev).repeat(pairs * repeats)[:, None]
    lo, hi = -float(env_config.omega_max), float(env_config.omega_max)
    td = env.reset()
    alive = torch.ones(copies * pairs, dtype=torch.bool, device=dev)
    ret = torch.zeros(copies * pairs, device=dev)
    start: dict[str, torch.Tensor] = {}
    for t in range(env_config.max_steps):
        td = policy(td)
        if t == at_step:  # the perturbed step: the critic's view of it, then the two actions
            a = td["action"][:, :1]
            taken = (a + sign * delta).clamp(lo, hi)
            start = {"obs": td[OBS].clone(), "taken": taken, "alive": alive.clone()}
            action = td["action"].clone()
            action[:, :1] = taken
            td.set("action", action)
            if repeats > 1:
                base.reseed_worlds(reseeds)
        nxt = env.step(td)["next"]
        if t >= at_step:
            ret += torch.where(alive, gamma ** (t - at_step) * nxt["reward"][:, 0], 0.0)
        alive = alive & ~nxt["done"][:, 0]
        td = nxt
        if not alive.any():
            break
    out = {"grad_pairs": 0.0, "grad_sign_agreement": math.nan, "grad_corr": math.nan}
    out |= {"grad_mc_abs": math.nan, "grad_critic_abs": math.nan}
    out |= {"grad_mc_reliability": math.nan, "grad_corr_ceiling": math.nan}
    if not start:
        return out
    plus, minus = slice(0, None, 2), slice(1, None, 2)
    step = (start["taken"][plus, 0] - start["taken"][minus, 0]).reshape(pairs, repeats)
    # alive at the step, not squeezed by the bound (every repetition shares the state, hence the step)
    ok = start["alive"][plus].reshape(pairs, repeats).all(dim=1) & (step[:, 0] > 0.5 * delta)
    if int(ok.sum()) < 3:
        return out
    first = slice(0, None, copies), slice(1, None, copies)  # the +/- copies of each pair's repetition 0
    q = _q(critic, start["obs"], start["taken"])
    critic_fd = ((q[first[0]] - q[first[1]]) / step[:, 0])[ok]
    mc_all = ((ret[plus] - ret[minus]).reshape(pairs, repeats) * reward_scale / step)[ok]
    mc_fd = mc_all.mean(dim=1)
    moved = mc_fd != 0  # pairs whose returns differ at all (a perturbation can change nothing)
    out["grad_pairs"] = float(ok.sum())
    if moved.any():
        out["grad_sign_agreement"] = float((torch.sign(critic_fd[moved]) == torch.sign(mc_fd[moved])).float().mean())
    if float(critic_fd.std()) > 0 and float(mc_fd.std()) > 0:
        out["grad_corr"] = float(torch.corrcoef(torch.stack((critic_fd, mc_fd)))[0, 1])
    out["grad_mc_abs"] = float(mc_all.abs().mean())
    out["grad_critic_abs"] = float(critic_fd.abs().mean())
    if repeats > 1:
        rho = repeat_reliability(mc_all)
        out["grad_mc_reliability"] = rho
        if not math.isnan(rho):
            out["grad_corr_ceiling"] = math.sqrt(max(repeats * rho / (1 + (repeats - 1) * rho), 0.0))
    return out
