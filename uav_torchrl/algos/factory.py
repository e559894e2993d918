"""``make_*`` factories of the DDPG family (Sec 3.5, 4.4): env with state transforms, actors, critic, loss.

Algorithms (``algo.name``): ``ddpg`` (MLP actor), ``kan_ddpg`` (the KbDDPG KAN structure, randomly
initialised, no prior), ``kbddpg`` (KAN with the compiled prior), ``ddpgfd`` (MLP actor trained from
a replay buffer seeded with demonstrations of the prior policy, with a behaviour-cloning term).
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any

import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.envs import TransformedEnv
from torchrl.envs.transforms import Compose, Transform
from torchrl.modules import MLP, AdditiveGaussianModule, ValueOperator

from uav_torchrl.config import CRITIC_ACTIVATION_NAMES, GATE_NAMES, KAN_IMPLS, algo_config
from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv
from uav_torchrl.models import LeanKAN, build_prior_kan
from uav_torchrl.transforms import PolicyObservation, feature_names_for, make_state_transforms

from .losses import LOSSES, capture_actions, critic_params, loss_parts, make_algo_loss, make_loss, sync_critic  # noqa: F401

ALGOS = ("ddpg", "kan_ddpg", "kbddpg", "ddpgfd", "ppo")
OBS = "policy_observation"
#: hidden activation of the critic (algo.critic_activation); tanh is torchrl MLP's default, which the
#: paper-literal set-up has always used; leaky_relu (slope 0.01 below 0) keeps a gradient in units a ReLU loses
CRITIC_ACTIVATIONS = dict(zip(CRITIC_ACTIVATION_NAMES, (nn.Tanh, nn.ReLU, nn.LeakyReLU), strict=True))


def check_algo(name: str) -> str:
    if name not in ALGOS:
        raise ValueError(f"algo.name={name!r}: unknown algorithm, expected one of {ALGOS}")
    return name


def make_env(
    env_config: EnvConfig,
    state: Mapping[str, Any] | None,
    num_envs: int,
    seed: int,
    predictor_fill: Transform | None = None,
    device: str | torch.device = "cpu",
) -> TransformedEnv:
    """The batched env with the Sec 3.1 state extraction (after the Sec 3.3 GP fill, if given) appended."""
    base = UAVSearchTrackEnv(env_config, num_envs=num_envs, seed=seed, device=device)
    return TransformedEnv(base, make_state_transforms(env_config, state, predictor_fill))


#: where KbDDPG's learned correction pi - pi0 is switched off (algo.correction_gate; beyond the paper): the
#: policy-state flag columns that, when on, make the actor output the prior pi0(s) exactly; search holds the
#: prior until the episode's first sighting (needs state.search_flag), after it the correction acts everywhere
GATES = dict(zip(GATE_NAMES, ((), ("searching",)), strict=True))


class _BoundGradient(torch.autograd.Function):
    """Clip to [low, high] forward; backward passes the gradient inside the range only. Records the share of
    samples whose gradient it blocks in ``stats["blocked"]`` (the diagnostics read it)."""

    @staticmethod
    def forward(ctx, raw, low, high, stats):  # noqa: D102
        ctx.save_for_backward(raw, low, high)
        ctx.stats = stats
        return torch.maximum(torch.minimum(raw, high), low)

    @staticmethod
    def backward(ctx, grad):  # noqa: D102
        raw, low, high = ctx.saved_tensors
        blocked = (raw < low) | (raw > high)
        ctx.stats["blocked"] = float(blocked.float().mean())
        return grad * ~blocked, None, None, None


class ActionBound(nn.Module):
    """The KAN actor's output clipped to the action bounds (the prior policy is defined clipped).

    The gradient is zero wherever the raw output is out of range; ``stats["blocked"]`` is the share of the last
    backward's batch whose gradient was zeroed.
    With ``gate_columns`` (``algo.correction_gate``, beyond the paper) the output is ``start``'s (default:
    a frozen copy of ``net`` as built, i.e. KbDDPG's prior) wherever one of those 0/1 state columns is on.
    """

    def __init__(
        self,
        net: nn.Module,
        low: torch.Tensor,
        high: torch.Tensor,
        gate_columns: Sequence[int] = (),
        start: nn.Module | None = None,
    ) -> None:
        super().__init__()
        self.net = net
        self.register_buffer("low", low.clone())
        self.register_buffer("high", high.clone())
        self.stats: dict[str, float] = {"blocked": float("nan")}
        self.gate_columns = tuple(int(c) for c in gate_columns)
        # the correction gate's reference: a frozen copy of the starting network (KbDDPG: the prior), kept
        # out of the module's parameters and state dict (no optimiser, target net or checkpoint sees it;
        # a rebuilt actor rebuilds it from the prior before loading trained weights)
        self._start: tuple[nn.Module, ...] = ()
        if self.gate_columns:
            self._start = (start if start is not None else copy.deepcopy(net).requires_grad_(False),)

    def _apply(self, fn: Callable[[torch.Tensor], torch.Tensor], recurse: bool = True) -> ActionBound:
        """nn.Module's hook behind ``.to()`` / ``.double()``: the gate's unregistered reference moves with it."""
        super()._apply(fn, recurse)
        for start in self._start:
            start._apply(fn, recurse)
        return self

    @property
    def start(self) -> nn.Module | None:
        """The gate's frozen reference network (None without a gate)."""
        return self._start[0] if self._start else None

    def raw(self, obs: torch.Tensor) -> torch.Tensor:
        """The network output before the bound; with a correction gate, start(s) + (1 - flags) (net(s) -
        start(s)): the starting network's output exactly wherever one of the gate's flag columns is on."""
        out = self.net(obs)
        if not self._start:
            return out
        with torch.no_grad():
            ref = self._start[0](obs)
            open_ = self.gate_open(obs).unsqueeze(-1)
        return torch.where(open_, out, ref)

    def gate_open(self, obs: torch.Tensor) -> torch.Tensor:
        """True where every gate flag column of ``obs`` is off: the states on which ``net`` decides the action."""
        return (obs[..., list(self.gate_columns)] < 0.5).all(dim=-1)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return _BoundGradient.apply(self.raw(obs), self.low, self.high, self.stats)


class _Pykan(nn.Module):
    """pykan's MultKAN as an actor network: it wants 2-D input."""

    def __init__(self, kan: nn.Module) -> None:
        super().__init__()
        self.kan = kan

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        out = self.kan(obs.reshape(-1, obs.shape[-1]))
        return out.reshape(*obs.shape[:-1], out.shape[-1])


class _TanhScale(nn.Module):
    """tanh squashing to the action bounds for the MLP actors (standard DDPG)."""

    def __init__(self, net: nn.Module, low: torch.Tensor, high: torch.Tensor) -> None:
        super().__init__()
        self.net = net
        self.register_buffer("centre", (high + low) / 2)
        self.register_buffer("radius", (high - low) / 2)
        self.stats: dict[str, float] = {"blocked": float("nan")}

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        pre = self.net(obs)
        if torch.is_grad_enabled():  # |pre| > 3.8: tanh' < 0.002, an effectively zero actor gradient
            self.stats["blocked"] = float((pre.detach().abs() > 3.8).float().mean())
        return self.centre + self.radius * torch.tanh(pre)


def make_actor(algo: Mapping[str, Any], env: TransformedEnv) -> TensorDictModule:
    """Actor network reading ``policy_observation`` and writing ``action`` (``algo`` keys left out: the schema's
    defaults, :mod:`uav_torchrl.config`)."""
    name = check_algo(str(algo["name"]))
    algo = algo_config(algo)
    if name == "ppo":  # the Gaussian policy flown at its mean (uav_torchrl.algos.ppo)
        from uav_torchrl.algos.ppo import deterministic_actor, make_ppo_policy

        return deterministic_actor(make_ppo_policy(algo, env))
    spec = env.action_spec
    low, high = spec.space.low[0], spec.space.high[0]
    n_obs = env.observation_spec[OBS].shape[-1]
    n_act = low.shape[-1]
    if name in ("ddpg", "ddpgfd"):
        cells = [int(c) for c in algo["actor_cells"]]
        net: nn.Module = _TanhScale(MLP(in_features=n_obs, out_features=n_act, num_cells=cells), low, high)
    else:
        base_config = getattr(getattr(env, "base_env", None), "config", None)
        names = _state_names(env, n_obs, base_config)
        if name == "kbddpg":
            kan = build_prior_kan(
                str(algo["prior"]), names, extra_nodes=int(algo["extra_nodes"]), seed=int(algo["seed"])
            )
        else:  # kan_ddpg: the same widths, random spline edges, no prior
            from kan import KAN

            torch.manual_seed(int(algo["seed"]))
            width = [n_obs, 1 + int(algo["extra_nodes"]), 1]
            kan = KAN(width=width, grid=5, k=3, auto_save=False, save_act=False)
        if n_act != 1:
            raise ValueError(f"algo.name={name!r}: KAN actors drive the heading rate only (env.action_accel=false)")
        impl = str(algo["kan_impl"])
        if impl not in KAN_IMPLS:
            raise ValueError(f"algo.kan_impl={impl!r}: expected one of {KAN_IMPLS}")
        gate = str(algo["correction_gate"])
        if gate not in GATES:
            raise ValueError(f"algo.correction_gate={gate!r}: expected one of {tuple(GATES)}")
        if gate != "none" and name != "kbddpg":
            raise ValueError(f"algo.correction_gate={gate!r}: only KbDDPG has a prior to fall back on (algo {name!r})")
        missing = [c for c in GATES[gate] if c not in names]
        if missing:
            raise ValueError(
                f"algo.correction_gate={gate!r}: the state has no {missing} column (needs state.search_flag=true)"
            )
        columns = [names.index(c) for c in GATES[gate]]
        net = ActionBound(LeanKAN(kan) if impl == "lean" else _Pykan(kan), low, high, columns)
    return TensorDictModule(net, in_keys=[OBS], out_keys=["action"])


def _state_names(env: TransformedEnv, n_obs: int, base_config: Any) -> list[str]:
    """The policy state's column names: its PolicyObservation's, else read from the width (a bare obs spec)."""
    states = [t for t in _flat(getattr(env, "transform", Compose())) if isinstance(t, PolicyObservation)]
    if states:
        return states[-1].feature_names
    return feature_names_for(n_obs, base_config.density_cells if base_config is not None else 0)


def _flat(transform: Transform) -> Iterator[Transform]:
    """A transform and, inside any Compose, every transform it holds, in order."""
    if isinstance(transform, Compose):
        for t in transform:
            yield from _flat(t)
    else:
        yield transform


def make_critic(algo: Mapping[str, Any], env: TransformedEnv) -> ValueOperator:
    """Q(s, a): an MLP with 512 hidden units (Sec 4.1) on the state and the action."""
    algo = algo_config(algo)
    n_in = env.observation_spec[OBS].shape[-1] + env.action_spec.shape[-1]
    cells = [int(c) for c in algo["critic_cells"]]
    act = str(algo["critic_activation"])
    if act not in CRITIC_ACTIVATIONS:
        raise ValueError(f"algo.critic_activation={act!r}: expected one of {tuple(CRITIC_ACTIVATIONS)}")
    net = MLP(in_features=n_in, out_features=1, num_cells=cells, activation_class=CRITIC_ACTIVATIONS[act])

    class _Q(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.net = net

        def forward(self, *inputs: torch.Tensor) -> torch.Tensor:  # the state, then the action
            return self.net(torch.cat(inputs, dim=-1))

    return ValueOperator(_Q(), in_keys=[OBS, "action"])


def action_bound_of(actor: nn.Module | None) -> ActionBound | None:
    """The :class:`ActionBound` inside an actor (its KAN or MLP and gate), or None (no actor, or a tanh head)."""
    return None if actor is None else next((m for m in actor.modules() if isinstance(m, ActionBound)), None)


def bound_stats(actor: nn.Module) -> dict[str, float] | None:
    """The action bound's statistics dict of an actor (``blocked``: share of the last batch whose
    actor gradient the bound zeroed), or None if it has no bound."""
    for m in actor.modules():
        if isinstance(m, ActionBound | _TanhScale):
            return m.stats
    return None


def make_exploration(actor: TensorDictModule, env: TransformedEnv, algo: Mapping[str, Any]) -> TensorDictSequential:
    """Gaussian exploration noise annealed from ``sigma_init`` to ``sigma_end`` (torchrl.modules)."""
    noise = AdditiveGaussianModule(
        env.action_spec,
        sigma_init=float(algo["sigma_init"]),
        sigma_end=float(algo["sigma_end"]),
        annealing_num_steps=int(algo["annealing_steps"]),
        safe=True,
    )
    return TensorDictSequential(actor, noise)
