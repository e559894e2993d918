"""The actor-critic objectives (TorchRL ``DDPGLoss`` or ``TD3Loss``, ``algo.loss``) around one actor and critic, their
soft target update, and access to their parts for the training update."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Mapping
from typing import Any, NamedTuple

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.modules import ValueOperator
from torchrl.objectives import DDPGLoss, SoftUpdate

from uav_torchrl.config import LOSSES, algo_config


def make_loss(
    actor: TensorDictModule,
    critic: ValueOperator,
    gamma: float,
    tau: float,
    kind: str = "ddpg",
    policy_noise: float = 0.2,
    noise_clip: float = 0.5,
):  # -> tuple[DDPGLoss | TD3Loss, SoftUpdate]
    """TorchRL's DDPGLoss (Eq. 14-19) with target networks and a soft update (tau, Table 1), or with
    ``kind="td3"`` TorchRL's TD3Loss (beyond the paper: two critics, the smaller target, target
    policy smoothing with ``policy_noise`` clipped at ``noise_clip``) around the same actor."""
    if kind not in LOSSES:
        raise ValueError(f"algo.loss={kind!r}: expected one of {LOSSES}")
    if kind == "td3":
        from torchrl.objectives import TD3Loss

        from uav_torchrl.algos.factory import ActionBound, _TanhScale  # the actor's bound (factory imports us)

        bound = next(m for m in actor.modules() if isinstance(m, ActionBound | _TanhScale))
        low, high = (
            (bound.low, bound.high)
            if isinstance(bound, ActionBound)
            else (
                bound.centre - bound.radius,
                bound.centre + bound.radius,
            )
        )
        loss = TD3Loss(
            actor,
            critic,
            bounds=(float(low.min()), float(high.max())),
            num_qvalue_nets=2,
            policy_noise=policy_noise,
            noise_clip=noise_clip,
            loss_function="l2",
        )
    else:
        loss = DDPGLoss(actor, critic, delay_actor=True, delay_value=True, loss_function="l2")
    loss.make_value_estimator(gamma=gamma)
    return loss, FusedSoftUpdate(loss, tau=tau)


class FusedSoftUpdate(SoftUpdate):
    """TorchRL's SoftUpdate (theta' <- (1 - tau) theta' + tau theta, Table 1's tau) as one ``_foreach_lerp_``
    over every (target, source) pair: the same arithmetic as TorchRL's per-network TensorDict lerp, without
    its per-call TensorDict lookups (0.26 -> 0.06 ms per step here). The pairs are collected once; optimiser
    steps and ``load_state_dict`` write the parameters in place, and a replaced storage (e.g. ``.to()``)
    is noticed and the pairs collected again."""

    def _collect(self) -> None:
        keys = list(self._sources.keys(True, True))  # (network params name, ...): the leaves are nested
        src = [self._sources.get(k) for k in keys]
        tgt = [self._targets.get(("target_" + k[0], *k[1:])) for k in keys]
        self._pairs = ([t.data for t in tgt], [s.data for s in src])
        self._ptrs = [t.data_ptr() for t in tgt] + [s.data_ptr() for s in src]
        self._tensors = tgt + src

    def step(self) -> None:
        if not self.initialized:
            raise RuntimeError("FusedSoftUpdate must be initialised (init_()) before step()")
        if getattr(self, "_pairs", None) is None or [t.data_ptr() for t in self._tensors] != self._ptrs:
            self._collect()
        with torch.no_grad():
            torch._foreach_lerp_(self._pairs[0], self._pairs[1], 1 - self.eps)


class LossParts(NamedTuple):
    """The value and actor halves of a TorchRL loss module, each ``batch -> (loss, metadata)``."""

    value: Callable[[TensorDictBase], tuple[torch.Tensor, dict]]
    actor: Callable[[TensorDictBase], tuple[torch.Tensor, dict]]


def loss_parts(loss) -> LossParts:
    """DDPGLoss.loss_value / loss_actor or TD3Loss.value_loss / actor_loss: computed apart, the actor half can
    be skipped while the actor is not trained (its forward and backward cost as much as the critic's)."""
    from torchrl.objectives import TD3Loss

    if isinstance(loss, TD3Loss):
        return LossParts(loss.value_loss, loss.actor_loss)
    return LossParts(loss.loss_value, loss.loss_actor)


@contextlib.contextmanager
def capture_actions(actor: TensorDictModule) -> Iterator[list[torch.Tensor]]:
    """Collects the ``action`` each forward of ``actor`` writes (with its graph) while the block runs, so the
    actor loss's own pi(s) can be reused (KbDDPG's prior anchor) instead of a second actor pass."""
    seen: list[torch.Tensor] = []
    handle = actor.register_forward_hook(lambda _m, _args, out: seen.append(out.get("action")))
    try:
        yield seen
    finally:
        handle.remove()


def make_algo_loss(actor: TensorDictModule, critic: ValueOperator, algo: Mapping[str, Any]):
    """:func:`make_loss` with the ``algo.*`` keys (gamma, tau, loss, policy_noise, noise_clip; keys left out: the
    schema's defaults)."""
    algo = algo_config(algo)
    return make_loss(
        actor,
        critic,
        float(algo["gamma"]),
        float(algo["tau"]),
        str(algo["loss"]),
        float(algo["policy_noise"]),
        float(algo["noise_clip"]),
    )


def critic_params(loss):  # -> TensorDictParams
    """The trainable critic parameters of a DDPGLoss or TD3Loss (both critics for TD3)."""
    return loss.qvalue_network_params if hasattr(loss, "qvalue_network_params") else loss.value_network_params


def sync_critic(loss, critic: nn.Module) -> None:
    """Make the ``critic`` module hold the loss's (first) critic weights: DDPGLoss shares them already;
    TD3Loss keeps its two critics stacked apart from the module."""
    if hasattr(loss, "qvalue_network_params"):
        from tensordict import TensorDict

        with torch.no_grad():
            TensorDict.from_module(critic).data.update_(loss.qvalue_network_params[0].data)
