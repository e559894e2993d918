"""PPO's policy and value networks (``algo.name=ppo``; beyond the paper, which trains DDPG-family agents only).

The policy is a Gaussian over the heading rate, ``N(mean(s), std)`` with a state-independent learned std
(CleanRL's ``ppo_continuous_action``); the env clips the sample to ``[-omega_max, omega_max]``. Its mean is either a
tanh MLP (``algo.actor=mlp``) or the paper's KAN with the prior compiled in (``algo.actor=kan_prior``: KbDDPG's actor,
Sec 3.5, whose extra nodes start at 0, so the mean starts as the prior exactly and training learns a correction).
Flown deterministically (evaluation, checkpoints), the policy outputs its mean, clipped as the env clips it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import torch
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.envs import TransformedEnv
from torchrl.modules import MLP, ProbabilisticActor, ValueOperator
from torchrl.modules.distributions import IndependentNormal

from uav_torchrl.algos.factory import OBS
from uav_torchrl.models import LeanKAN, build_prior_kan


class GaussianPolicy(nn.Module):
    """mean(s) and a state-independent std; ``forward`` returns (loc, scale), ``act`` the clipped mean."""

    def __init__(self, mean: nn.Module, bound: float, init_std: float, squash: bool) -> None:
        super().__init__()
        self.net, self.bound, self.squash = mean, float(bound), bool(squash)
        self.log_std = nn.Parameter(torch.full((1,), math.log(init_std)))

    def mean(self, obs: torch.Tensor) -> torch.Tensor:
        out = self.net(obs)
        return self.bound * torch.tanh(out) if self.squash else out

    def forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        loc = self.mean(obs)
        return loc, self.log_std.exp().expand_as(loc)

    def act(self, obs: torch.Tensor) -> torch.Tensor:
        """The deterministic action: the mean, clipped to the bound."""
        return self.mean(obs).clamp(-self.bound, self.bound)


class _Deterministic(nn.Module):
    def __init__(self, policy: GaussianPolicy) -> None:
        super().__init__()
        self.policy = policy

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.policy.act(obs)


def make_ppo_policy(algo: Mapping[str, Any], env: TransformedEnv) -> GaussianPolicy:
    """The Gaussian policy of ``algo`` for ``env``'s policy state."""
    from uav_torchrl.algos.factory import _state_names

    n_obs = env.observation_spec[OBS].shape[-1]
    bound = float(env.action_spec.space.high.flatten()[0])
    if algo["actor"] == "kan_prior":
        names = _state_names(env, n_obs, getattr(getattr(env, "base_env", None), "config", None))
        kan = build_prior_kan(str(algo["prior"]), names, extra_nodes=int(algo["extra_nodes"]), seed=int(algo["seed"]))
        return GaussianPolicy(LeanKAN(kan), bound, float(algo["init_std"]), squash=False)
    torch.manual_seed(int(algo["seed"]))
    net = MLP(in_features=n_obs, out_features=1, num_cells=list(algo["actor_cells"]), activation_class=nn.Tanh)
    last = [m for m in net.modules() if isinstance(m, nn.Linear)][-1]
    with torch.no_grad():  # a near-zero first mean (CleanRL scales the last layer by 0.01)
        last.weight.mul_(0.01)
        last.bias.zero_()
    return GaussianPolicy(net, bound, float(algo["init_std"]), squash=True)


def deterministic_actor(policy: GaussianPolicy) -> TensorDictModule:
    """The policy flown without noise (evaluation, checkpoints): ``policy_observation`` -> ``action``."""
    return TensorDictModule(_Deterministic(policy), in_keys=[OBS], out_keys=["action"])


def stochastic_actor(policy: GaussianPolicy) -> ProbabilisticActor:
    """The policy as TorchRL's ProbabilisticActor (collection and ``ClipPPOLoss``), writing its log-probability."""
    module = TensorDictModule(policy, in_keys=[OBS], out_keys=["loc", "scale"])
    return ProbabilisticActor(
        module,
        in_keys=["loc", "scale"],
        distribution_class=IndependentNormal,
        return_log_prob=True,
    )


def make_value(algo: Mapping[str, Any], env: TransformedEnv) -> ValueOperator:
    """V(s): a tanh MLP on the policy state."""
    n_obs = env.observation_spec[OBS].shape[-1]
    net = MLP(in_features=n_obs, out_features=1, num_cells=list(algo["critic_cells"]), activation_class=nn.Tanh)
    return ValueOperator(net, in_keys=[OBS])
