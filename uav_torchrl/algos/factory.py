"""``make_*`` factories of the DDPG family (Sec 3.5, 4.4): env with state transforms, actors, critic, loss.

Algorithms (``algo.name``): ``ddpg`` (MLP actor), ``kan_ddpg`` (the KbDDPG KAN structure, randomly
initialised, no prior), ``kbddpg`` (KAN with the compiled prior), ``ddpgfd`` (MLP actor trained from
a replay buffer seeded with demonstrations of the prior policy, with a behaviour-cloning term).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.envs import TransformedEnv
from torchrl.envs.transforms import Transform
from torchrl.modules import MLP, AdditiveGaussianModule, ValueOperator
from torchrl.objectives import DDPGLoss, SoftUpdate

from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv
from uav_torchrl.models import LeanKAN, build_prior_kan
from uav_torchrl.transforms import PolicyObservation, make_state_transforms

ALGOS = ("ddpg", "kan_ddpg", "kbddpg", "ddpgfd")
KAN_IMPLS = ("lean", "pykan")  # LeanKAN (vectorised) or pykan's MultKAN itself (the reference)
OBS = "policy_observation"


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
) -> TransformedEnv:
    """The batched env with the Sec 3.1 state extraction (after the Sec 3.3 GP fill, if given) appended."""
    base = UAVSearchTrackEnv(env_config, num_envs=num_envs, seed=seed)
    return TransformedEnv(base, make_state_transforms(env_config, state, predictor_fill))


class _Clamp(nn.Module):
    """Clips the network output to the action bounds (the prior policy is defined clipped)."""

    def __init__(self, net: nn.Module, low: torch.Tensor, high: torch.Tensor) -> None:
        super().__init__()
        self.net = net
        self.register_buffer("low", low.clone())
        self.register_buffer("high", high.clone())

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.maximum(torch.minimum(self.net(obs), self.high), self.low)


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

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.centre + self.radius * torch.tanh(self.net(obs))


def make_actor(algo: Mapping[str, Any], env: TransformedEnv) -> TensorDictModule:
    """Actor network reading ``policy_observation`` and writing ``action``."""
    name = check_algo(str(algo["name"]))
    spec = env.action_spec
    low, high = spec.space.low[0], spec.space.high[0]
    n_obs = env.observation_spec[OBS].shape[-1]
    n_act = low.shape[-1]
    if name in ("ddpg", "ddpgfd"):
        cells = [int(c) for c in algo.get("actor_cells", [256, 256])]
        net: nn.Module = _TanhScale(MLP(in_features=n_obs, out_features=n_act, num_cells=cells), low, high)
    else:
        names = PolicyObservation(n_obs // 2 - 3).feature_names
        if name == "kbddpg":
            kan = build_prior_kan(
                str(algo["prior"]), names, extra_nodes=int(algo["extra_nodes"]), seed=int(algo.get("seed", 0))
            )
        else:  # kan_ddpg: the same widths, random spline edges, no prior
            from kan import KAN

            torch.manual_seed(int(algo.get("seed", 0)))
            width = [n_obs, 1 + int(algo["extra_nodes"]), 1]
            kan = KAN(width=width, grid=5, k=3, auto_save=False, save_act=False)
        if n_act != 1:
            raise ValueError(f"algo.name={name!r}: KAN actors drive the heading rate only (env.action_accel=false)")
        impl = str(algo.get("kan_impl", "lean"))
        if impl not in KAN_IMPLS:
            raise ValueError(f"algo.kan_impl={impl!r}: expected one of {KAN_IMPLS}")
        net = _Clamp(LeanKAN(kan) if impl == "lean" else _Pykan(kan), low, high)
    return TensorDictModule(net, in_keys=[OBS], out_keys=["action"])


def make_critic(algo: Mapping[str, Any], env: TransformedEnv) -> ValueOperator:
    """Q(s, a): an MLP with 512 hidden units (Sec 4.1) on the state and the action."""
    n_in = env.observation_spec[OBS].shape[-1] + env.action_spec.shape[-1]
    cells = [int(c) for c in algo.get("critic_cells", [512, 512])]
    net = MLP(in_features=n_in, out_features=1, num_cells=cells)

    class _Q(nn.Module):
        def __init__(self) -> None:
            super().__init__()
            self.net = net

        def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
            return self.net(torch.cat((obs, action), dim=-1))

    return ValueOperator(_Q(), in_keys=[OBS, "action"])


def make_loss(actor: TensorDictModule, critic: ValueOperator, gamma: float, tau: float) -> tuple[DDPGLoss, SoftUpdate]:
    """TorchRL's DDPGLoss with target networks and a soft update (tau, Table 1)."""
    loss = DDPGLoss(actor, critic, delay_actor=True, delay_value=True, loss_function="l2")
    loss.make_value_estimator(gamma=gamma)
    return loss, SoftUpdate(loss, tau=tau)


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
