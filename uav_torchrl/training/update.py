"""The DDPG-family update (Algorithm 1's critic, actor and target steps) and what the replay buffer stores."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import torch
from tensordict import TensorDictBase

from uav_torchrl.algos.factory import OBS, bound_stats, capture_actions, loss_parts
from uav_torchrl.baselines import PriorPolicy

if TYPE_CHECKING:
    from uav_torchrl.training.run import Run


#: per-update diagnostics, logged per episode as their mean over the updates since the previous row
UPDATE_DIAGNOSTICS = ("q_pred", "q_target", "actor_grad_norm", "zero_grad_share")
#: what the replay buffer keeps of a transition: all DDPGLoss reads (the raw env keys, e.g. the 100-point
#: UAV history, would make a 100k buffer and its checkpoint ~15x larger)
BUFFER_KEYS = (OBS, "action", ("next", OBS), ("next", "reward"), ("next", "done"), ("next", "terminated"))
#: KbDDPG's prior anchor pi0(s), computed once per stored transition rather than once per update
ANCHOR_KEY = "anchor_action"


def make_adam(params, lr: float, betas: tuple[float, ...], impl: str = "fused") -> torch.optim.Adam:
    """Adam (Table 1 l and beta) with the chosen implementation; same update rule, different kernels."""
    kw = {"fused": {"fused": True}, "foreach": {"foreach": True}, "for_loop": {"foreach": False}}[impl]
    return torch.optim.Adam(params, lr=lr, betas=betas, **kw)


def to_transitions(data: TensorDictBase) -> TensorDictBase:
    """A ``[worlds, time]`` batch as the flat transitions the replay buffer stores (``BUFFER_KEYS`` only)."""
    return data.reshape(-1).select(*BUFFER_KEYS)


def collect_demonstrations(env, episodes: int, max_frames: int) -> TensorDictBase:
    """Transitions of the prior policy (the demonstrator of DDPGfD here), ``episodes`` per world."""
    prior = PriorPolicy(omega_max=env.base_env.config.omega_max)
    data = env.rollout(env.base_env.config.max_steps * episodes, prior, break_when_any_done=False)
    return to_transitions(data)[:max_frames]


def update(
    loss,
    updater,
    opt_actor,
    opt_critic,
    batch: TensorDictBase,
    demo: TensorDictBase | None,
    bc_weight: float,
    train_actor: bool = True,
    reward_scale: float = 1.0,
    anchor: torch.nn.Module | None = None,
    anchor_weight: float = 0.0,
) -> dict[str, float]:
    """One DDPG update (critic and actor, then the soft target update); DDPGfD adds a behaviour-cloning
    term on the demonstration part of the batch. The actor loss sees the critic detached (DDPGLoss) and
    the critic loss uses the target actor, so the summed backward gives each its own gradient.
    ``train_actor=False`` updates the critic only (the actor-delay warm-up). ``reward_scale`` multiplies
    the rewards the critic learns from (the logged episode rewards are not scaled). With ``anchor_weight``
    > 0 the actor loss becomes -Q / mean|Q| + anchor_weight * mean (pi(s) - anchor(s))^2 (TD3+BC's
    normalisation): the actor stays near ``anchor`` (KbDDPG's starting actor, i.e. the prior) where the
    critic's gradient is weak.

    Returns the losses and the diagnostics of this batch: mean predicted and target Q, the actor's
    gradient norm and the share of the batch whose actor gradient the action bound zeroed."""
    if demo is not None:  # collector data carry extra keys (trajectory ids): keep the shared ones
        keys = sorted(set(batch.keys(True, True)) & set(demo.keys(True, True)), key=str)
        batch = torch.cat((batch.select(*keys), demo.select(*keys)), dim=0)
    if reward_scale != 1.0:
        batch.set(("next", "reward"), batch.get(("next", "reward")) * reward_scale)
    value_loss, meta = loss_parts(loss).value(batch)
    opt_critic.zero_grad()
    opt_actor.zero_grad()
    grad_norm = math.nan
    if train_actor:
        with capture_actions(loss.actor_network) as pred:  # pi(s) as the actor loss computed it
            actor_loss, _ = loss_parts(loss).actor(batch)
        if demo is not None:
            demo_pred = loss.actor_network(demo.select(OBS).clone())["action"]
            actor_loss = actor_loss + bc_weight * ((demo_pred - demo["action"]) ** 2).mean()
        if anchor is not None and anchor_weight > 0:
            if ANCHOR_KEY in batch.keys():  # stored with the transition (train())
                target = batch.get(ANCHOR_KEY)
            else:
                with torch.no_grad():
                    target = anchor(batch.select(OBS).clone())["action"]
            q_scale = meta["pred_value"].detach().abs().mean().clamp(min=1e-6)
            actor_loss = actor_loss / q_scale + anchor_weight * ((pred[0] - target) ** 2).mean()
        # one backward before either step: the actor loss reads the critic's weights (detached, same
        # storage), so an in-place critic step first would invalidate its graph
        (value_loss + actor_loss).backward()
        grads = [p.grad for g in opt_actor.param_groups for p in g["params"] if p.grad is not None]
        grad_norm = float(torch.linalg.vector_norm(torch.stack([g.norm() for g in grads]))) if grads else 0.0
        opt_critic.step()
        opt_actor.step()
    else:  # critic only (the actor delay, TD3's policy delay): no actor loss is computed
        actor_loss = torch.full((), math.nan)
        value_loss.backward()
        opt_critic.step()
    updater.step()
    stats = bound_stats(loss.actor_network)
    return {
        "loss_value": float(value_loss.detach()),
        "loss_actor": float(actor_loss.detach()),
        "q_pred": float(meta["pred_value"].detach().mean()),
        "q_target": float(meta["target_value"].detach().mean()),
        "actor_grad_norm": grad_norm,
        "zero_grad_share": stats["blocked"] if stats is not None and train_actor else math.nan,
    }


def store(run: Run, data: TensorDictBase) -> None:
    """The batch's transitions into the replay buffer (with KbDDPG's prior anchor pi0(s) where it is used)."""
    stored = to_transitions(data)
    if run.store_anchor:
        with torch.no_grad():
            stored.set(ANCHOR_KEY, run.start_actor(stored.select(OBS).clone())["action"])
    run.buffer.extend(stored)
    run.frames += data.numel()
    run.explore[1].step(data.numel())


def update_round(run: Run, new_frames: int) -> None:
    """``updates_per_frame`` updates per new frame (fractions carry over) once the warm-up is collected."""
    cfg, algo = run.cfg, run.algo
    if len(run.buffer) < max(int(cfg.warmup_frames), int(cfg.batch_size)):
        return
    actor_from = int(cfg.warmup_frames) + int(algo.actor_delay_frames)
    policy_delay = int(algo.policy_delay)
    run.update_carry += new_frames * float(cfg.updates_per_frame)
    for _ in range(int(run.update_carry)):
        demo = run.demos.sample(run.n_demo) if run.demos is not None else None  # before the batch: RNG order
        result = update(
            run.loss,
            run.updater,
            run.opt_actor,
            run.opt_critic,
            run.buffer.sample(),
            demo,
            float(algo.bc_weight) if demo is not None else 0.0,
            train_actor=run.frames >= actor_from and run.updates % policy_delay == 0,
            reward_scale=float(algo.reward_scale),
            anchor=run.start_actor,
            anchor_weight=float(algo.prior_weight),
        )
        run.losses = {k: result[k] for k in ("loss_value", "loss_actor")}
        for k in UPDATE_DIAGNOSTICS:
            run.diag_sum[k] += result[k]
        run.diag_n += 1
        run.updates += 1
    run.update_carry -= int(run.update_carry)
