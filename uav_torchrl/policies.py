"""Named hand-written policies for the rollout and evaluation entry points (``policy=``)."""

from __future__ import annotations

from tensordict.nn import TensorDictModuleBase

from uav_torchrl.baselines import CoveragePathPlanner, OraclePrior, PriorPolicy, RandomWalk
from uav_torchrl.config import POLICIES
from uav_torchrl.envs import EnvConfig


def make_policy(
    name: str,
    env_config: EnvConfig,
    k_p: float = 10.0,
    seed: int = 0,
    world_seeds: list[int] | None = None,
    planner_k_p: float = 10.0,
) -> TensorDictModuleBase:
    """``prior`` (omega = phi_g - k_p phi_o), ``cpp`` (coverage path planner: its avoidance weight is ``planner_k_p``,
    its sub-regions per side ``env.planner_regions``, or ``env.sweep_regions`` where that is 0), ``random_walk``,
    ``straight`` (omega = 0), ``oracle`` (the prior on the true target bearing: a tracking ceiling that reads ground
    truth, not a deployable policy)."""
    dim = 2 if env_config.action_accel else 1
    if name == "prior":
        return PriorPolicy(k_p=k_p, omega_max=env_config.omega_max, action_dim=dim)
    if name == "oracle":
        return OraclePrior(k_p=k_p, omega_max=env_config.omega_max, action_dim=dim)
    if name == "straight":
        return PriorPolicy(k_p=0.0, omega_max=0.0, action_dim=dim)  # omega clipped to 0
    if name == "cpp":
        regions = env_config.planner_regions or env_config.sweep_regions
        return CoveragePathPlanner(env_config, regions_per_side=regions, k_p=planner_k_p)
    if name == "random_walk":
        return RandomWalk(env_config, seed=seed, world_seeds=world_seeds)
    raise ValueError(f"policy={name!r}: unknown policy, expected one of {POLICIES}")
