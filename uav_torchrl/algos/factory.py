"""``make_*`` factories of the DDPG family (Sec 3.5, 4.4): env with state transforms, actors, critic, loss.

Algorithms (``algo.name``): ``ddpg`` (MLP actor), ``kan_ddpg`` (the KbDDPG KAN structure, randomly
initialised, no prior), ``kbddpg`` (KAN with the compiled prior), ``ddpgfd`` (MLP actor trained from
a replay buffer seeded with demonstrations of the prior policy, with a behaviour-cloning term).
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any, NamedTuple

import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.envs import TransformedEnv
from torchrl.envs.transforms import Compose, Transform
from torchrl.modules import MLP, AdditiveGaussianModule, ValueOperator

from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv
from uav_torchrl.models import LeanKAN, build_prior_kan, stretch_angle_grids
from uav_torchrl.transforms import PolicyObservation, feature_names_for, make_state_transforms

from .losses import LOSSES, capture_actions, critic_params, loss_parts, make_algo_loss, make_loss, sync_critic  # noqa: F401

ALGOS = ("ddpg", "kan_ddpg", "kbddpg", "ddpgfd")
KAN_IMPLS = ("lean", "pykan")  # LeanKAN (vectorised) or pykan's MultKAN itself (the reference)
OBS = "policy_observation"
PRIVILEGED = "privileged_obs"  # what an asymmetric critic sees beside OBS (env.privileged_blocks > 0)
#: hidden activation of the critic (algo.critic_activation); tanh is torchrl MLP's default, which the
#: paper-literal set-up has always used; leaky_relu (slope 0.01 below 0) keeps a gradient in units a ReLU loses
CRITIC_ACTIVATIONS = {"tanh": nn.Tanh, "relu": nn.ReLU, "leaky_relu": nn.LeakyReLU}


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


BOUNDS = ("clamp", "inward")  # how KAN actors keep the action in range (algo.action_bound)
#: where KbDDPG's learned correction pi - pi0 is switched off (algo.correction_gate; beyond the paper):
#: the policy-state flag columns that, when on, make the actor output the prior pi0(s) exactly
#: (target_obstacle_search also until the episode's first sighting: the search is the prior's, needs state.search_flag;
#: search holds the search only: after the first sighting the correction acts everywhere, the safety filter avoiding)
GATES = {
    "none": (),
    "target": ("target_visible",),
    "target_or_obstacle": ("target_visible", "obstacle_visible"),
    "target_obstacle_search": ("target_visible", "obstacle_visible", "searching"),
    "search": ("searching",),
}


def gate_with_target(gate: str) -> str:
    """The smallest correction gate that holds what ``gate`` holds and the target flag too (``evaluate
    hold_prior``): none -> target, search -> target_obstacle_search; a gate that holds the target is kept."""
    held = {"target_visible", *GATES.get(str(gate), ())}
    return min((name for name, cols in GATES.items() if held <= set(cols)), key=lambda name: len(GATES[name]))


class AvoidFirst(NamedTuple):
    """``algo.avoid_first_range`` (beyond the paper): where the gate holds the prior and an obstacle is in view
    closer than ``threshold`` (the state's rho_o units), the prior reads phi_g = 0, so it steers by the avoidance
    term alone instead of letting the target bearing cancel it."""

    rho_o: int  # state column of the obstacle range
    obstacle_visible: int  # state column of the obstacle flag
    phi_g: int  # state column of the target bearing the prior stops reading
    threshold: float  # rho_o (as the state holds it) below which the avoidance term rules


class _BoundGradient(torch.autograd.Function):
    """Clip to [low, high] forward; backward passes the gradient inside the range and, with
    ``inward``, also outside it where a descent step moves the raw output back towards the range
    (Hausknecht & Stone's "inverting gradients" without the scaling). Records the share of samples
    whose gradient it blocks in ``stats["blocked"]`` (the diagnostics read it)."""

    @staticmethod
    def forward(ctx, raw, low, high, inward, stats):  # noqa: D102
        ctx.save_for_backward(raw, low, high)
        ctx.inward, ctx.stats = inward, stats
        return torch.maximum(torch.minimum(raw, high), low)

    @staticmethod
    def backward(ctx, grad):  # noqa: D102
        raw, low, high = ctx.saved_tensors
        blocked = blocked_mask(raw, low, high, grad, ctx.inward)
        ctx.stats["blocked"] = float(blocked.float().mean())
        return grad * ~blocked, None, None, None, None


def blocked_mask(
    raw: torch.Tensor, low: torch.Tensor, high: torch.Tensor, grad: torch.Tensor, inward: bool
) -> torch.Tensor:
    """Where the action bound zeroes the loss gradient ``grad`` (d loss / d action) of a raw output:
    outside [low, high]; with ``inward``, only where a descent step (raw -= lr * grad) moves raw
    further out (above with grad < 0, below with grad > 0)."""
    outside = (raw < low) | (raw > high)
    if inward:
        outside = ((raw > high) & (grad <= 0)) | ((raw < low) & (grad >= 0))
    return outside


class ActionBound(nn.Module):
    """The KAN actor's output clipped to the action bounds (the prior policy is defined clipped).

    ``mode="clamp"`` (the paper-literal set-up) passes zero gradient wherever the raw output is out
    of range; ``mode="inward"`` keeps the same forward value but lets the gradient through where it
    points back into the range, so states where the prior saturates (near obstacles) still train the
    actor. ``stats["blocked"]`` is the share of the last backward's batch whose gradient was zeroed.
    With ``gate_columns`` (``algo.correction_gate``, beyond the paper) the output is ``start``'s (default:
    a frozen copy of ``net`` as built, i.e. KbDDPG's prior) wherever one of those 0/1 state columns is on.
    """

    def __init__(
        self,
        net: nn.Module,
        low: torch.Tensor,
        high: torch.Tensor,
        mode: str = "clamp",
        gate_columns: Sequence[int] = (),
        start: nn.Module | None = None,
        avoid_first: AvoidFirst | None = None,
    ) -> None:
        super().__init__()
        if mode not in BOUNDS:
            raise ValueError(f"algo.action_bound={mode!r}: expected one of {BOUNDS}")
        self.net, self.mode = net, mode
        self.register_buffer("low", low.clone())
        self.register_buffer("high", high.clone())
        self.stats: dict[str, float] = {"blocked": float("nan")}
        self.gate_columns = tuple(int(c) for c in gate_columns)
        if avoid_first is not None and not self.gate_columns:
            raise ValueError("ActionBound: avoid_first acts on the gate's prior and needs gate_columns")
        self.avoid_first = avoid_first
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
            ref = self._start[0](self._reference_input(obs))
            open_ = self.gate_open(obs).unsqueeze(-1)
        return torch.where(open_, out, ref)

    def gate_open(self, obs: torch.Tensor) -> torch.Tensor:
        """True where every gate flag column of ``obs`` is off: the states on which ``net`` decides the action."""
        return (obs[..., list(self.gate_columns)] < 0.5).all(dim=-1)

    def _reference_input(self, obs: torch.Tensor) -> torch.Tensor:
        """The state the gate's prior reads: ``obs``, with phi_g = 0 where ``avoid_first`` says the obstacle rules."""
        af = self.avoid_first
        if af is None:
            return obs
        near = (obs[..., af.obstacle_visible] >= 0.5) & (obs[..., af.rho_o] < af.threshold)
        ref_obs = obs.clone()
        ref_obs[..., af.phi_g] = obs[..., af.phi_g].masked_fill(near, 0.0)
        return ref_obs

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return _BoundGradient.apply(self.raw(obs), self.low, self.high, self.mode == "inward", self.stats)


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
    """Actor network reading ``policy_observation`` and writing ``action``."""
    name = check_algo(str(algo["name"]))
    spec = env.action_spec
    low, high = spec.space.low[0], spec.space.high[0]
    n_obs = env.observation_spec[OBS].shape[-1]
    n_act = low.shape[-1]
    spline_grid = str(algo.get("spline_grid", "unit"))
    if name in ("ddpg", "ddpgfd"):
        if spline_grid != "unit":
            raise ValueError(f"algo.spline_grid={spline_grid!r}: KAN actors only (algo {name!r} has an MLP actor)")
        cells = [int(c) for c in algo.get("actor_cells", [256, 256])]
        net: nn.Module = _TanhScale(MLP(in_features=n_obs, out_features=n_act, num_cells=cells), low, high)
    else:
        base_config = getattr(getattr(env, "base_env", None), "config", None)
        names = _state_names(env, n_obs, base_config)
        if name == "kbddpg":
            kan = build_prior_kan(
                str(algo["prior"]), names, extra_nodes=int(algo["extra_nodes"]), seed=int(algo.get("seed", 0))
            )
        else:  # kan_ddpg: the same widths, random spline edges, no prior
            from kan import KAN

            torch.manual_seed(int(algo.get("seed", 0)))
            width = [n_obs, 1 + int(algo["extra_nodes"]), 1]
            kan = KAN(width=width, grid=5, k=3, auto_save=False, save_act=False)
        stretch_angle_grids(kan, names, spline_grid)
        if n_act != 1:
            raise ValueError(f"algo.name={name!r}: KAN actors drive the heading rate only (env.action_accel=false)")
        impl = str(algo.get("kan_impl", "lean"))
        if impl not in KAN_IMPLS:
            raise ValueError(f"algo.kan_impl={impl!r}: expected one of {KAN_IMPLS}")
        bound = str(algo.get("action_bound", "clamp"))
        gate = str(algo.get("correction_gate", "none"))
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
        avoid = _avoid_first(algo, env, names, gate, name)
        net = ActionBound(LeanKAN(kan) if impl == "lean" else _Pykan(kan), low, high, bound, columns, avoid_first=avoid)
    return TensorDictModule(net, in_keys=[OBS], out_keys=["action"])


def _avoid_first(
    algo: Mapping[str, Any], env: TransformedEnv, names: list[str], gate: str, name: str
) -> AvoidFirst | None:
    """``algo.avoid_first_range`` (cells; 0 = off, the paper) as the state columns and threshold it acts on."""
    cells = float(algo.get("avoid_first_range", 0.0))
    if cells <= 0:
        return None
    if name != "kbddpg":
        raise ValueError(f"algo.avoid_first_range={cells:g}: KbDDPG only (it changes the prior; algo {name!r})")
    if gate == "none":
        raise ValueError(f"algo.avoid_first_range={cells:g}: needs algo.correction_gate (it changes the gate's prior)")
    states = [t for t in _flat(env.transform) if isinstance(t, PolicyObservation)]
    if not states:
        raise ValueError(f"algo.avoid_first_range={cells:g}: no PolicyObservation in the env to scale rho_o")
    threshold = cells * float(states[-1].rho_scale)
    return AvoidFirst(names.index("rho_o"), names.index("obstacle_visible"), names.index("phi_g"), threshold)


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
    """Q(s, a): an MLP with 512 hidden units (Sec 4.1) on the state and the action; with
    ``algo.critic_privileged`` (beyond the paper) also on the env's ``privileged_obs`` (asymmetric critic)."""
    obs_keys = [OBS] + ([PRIVILEGED] if critic_privileged(algo) else [])
    if PRIVILEGED in obs_keys and PRIVILEGED not in env.observation_spec.keys():
        raise ValueError("algo.critic_privileged=True: the env emits no privileged_obs (set env.privileged_blocks > 0)")
    n_in = sum(env.observation_spec[k].shape[-1] for k in obs_keys) + env.action_spec.shape[-1]
    cells = [int(c) for c in algo.get("critic_cells", [512, 512])]
    act = str(algo.get("critic_activation", "tanh"))
    if act not in CRITIC_ACTIVATIONS:
        raise ValueError(f"algo.critic_activation={act!r}: expected one of {tuple(CRITIC_ACTIVATIONS)}")
    kw: dict[str, Any] = {"activation_class": CRITIC_ACTIVATIONS[act]}
    if bool(algo.get("critic_layer_norm", False)):  # LayerNorm after each hidden linear layer
        kw.update(norm_class=nn.LayerNorm, norm_kwargs=[{"normalized_shape": c} for c in cells])
    net = MLP(in_features=n_in, out_features=1, num_cells=cells, **kw)

    class _Q(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.net = net

        def forward(self, *inputs: torch.Tensor) -> torch.Tensor:  # the obs key(s), then the action
            return self.net(torch.cat(inputs, dim=-1))

    return ValueOperator(_Q(), in_keys=[*obs_keys, "action"])


def critic_privileged(algo: Mapping[str, Any]) -> bool:
    """Whether the critic also reads ``privileged_obs`` (``algo.critic_privileged``, off in the paper)."""
    return bool(algo.get("critic_privileged", False))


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
