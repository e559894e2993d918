"""The paper's prior policy omega = phi_g - k_p * phi_o (Sec 4.1), as a TensorDict policy and a formula."""

from __future__ import annotations

import sympy
import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictModuleBase
from torch import nn

from uav_torchrl.envs import wrap_angle

#: Names of the observation entries a symbolic prior may use (the env's ``observation`` columns).
OBSERVATION_SYMBOLS = ("rho_g", "phi_g", "rho_o", "phi_o", "target_visible", "obstacle_visible")


def prior_expression(k_p: float = 10.0) -> sympy.Expr:
    """omega = phi_g - k_p * phi_o over the named observation entries (consumed by the KAN compiler)."""
    phi_g, phi_o = sympy.symbols("phi_g phi_o")
    return phi_g - sympy.Float(k_p) * phi_o


class _PriorHeadingRate(nn.Module):
    def __init__(self, k_p: float, omega_max: float, action_dim: int) -> None:
        super().__init__()
        self.k_p, self.omega_max, self.action_dim = float(k_p), float(omega_max), int(action_dim)

    def forward(self, target_obs: torch.Tensor, obstacle_obs: torch.Tensor) -> torch.Tensor:
        omega = (target_obs[..., 1:2] - self.k_p * obstacle_obs[..., 1:2]).clamp(-self.omega_max, self.omega_max)
        if self.action_dim == 1:
            return omega
        zeros = omega.new_zeros((*omega.shape[:-1], self.action_dim - 1))
        return torch.cat((omega, zeros), dim=-1)


class PriorPolicy(TensorDictModule):
    """Heading rate towards the target bearing, pushed away from the nearest obstacle's bearing.

    When the target is not visible its bearing is the env's sentinel 0, so the UAV flies straight
    (modulo obstacle avoidance); when no obstacle is within R, phi_o = 0 and only the target term acts.
    The result is clipped to [-omega_max, omega_max] and written to ``action``; with an acceleration
    action (``action_dim=2``) the acceleration is 0.
    """

    def __init__(self, k_p: float = 10.0, omega_max: float = 1.0, action_dim: int = 1) -> None:
        super().__init__(
            _PriorHeadingRate(k_p, omega_max, action_dim), in_keys=["target_obs", "obstacle_obs"], out_keys=["action"]
        )


class _OracleHeadingRate(_PriorHeadingRate):
    def forward(  # type: ignore[override]
        self,
        uav_position: torch.Tensor,
        uav_heading: torch.Tensor,
        target_position: torch.Tensor,
        obstacle_obs: torch.Tensor,
    ) -> torch.Tensor:
        d = target_position - uav_position
        phi_true = wrap_angle(torch.atan2(d[..., 1:2], d[..., 0:1]) - uav_heading)
        return super().forward(torch.cat((d.norm(dim=-1, keepdim=True), phi_true), dim=-1), obstacle_obs)


class OraclePrior(TensorDictModule):
    """The prior's control law on the TRUE target bearing at every step (ground truth the UAV cannot sense:
    no search, no loss, no prediction): omega = clip(wrap(atan2(target - uav) - heading) - k_p phi_o).
    A ceiling for the tracking metric under the paper's control law, FOV, occlusions and obstacles, not a
    deployable policy (``policy=oracle``)."""

    def __init__(self, k_p: float = 10.0, omega_max: float = 1.0, action_dim: int = 1) -> None:
        super().__init__(
            _OracleHeadingRate(k_p, omega_max, action_dim),
            in_keys=["uav_position", "uav_heading", "target_position", "obstacle_obs"],
            out_keys=["action"],
        )


class OracleAfterSighting(TensorDictModuleBase):
    """``policy`` until the target is first in view this episode, the ``oracle`` from then on (``evaluate
    after_sighting=oracle``): a ceiling that keeps a policy's own search and gives it the oracle's hold, so a
    policy's distance to the oracle splits into what its search and what its tracking cost. Not deployable:
    the oracle reads the true target position."""

    def __init__(self, policy: TensorDictModuleBase, oracle: TensorDictModuleBase) -> None:
        super().__init__()
        self.policy, self.oracle = policy, oracle
        self.in_keys = sorted({*policy.in_keys, *oracle.in_keys, "step_count", "target_visible"}, key=str)
        self.out_keys = ["action"]
        self._seen: torch.Tensor | None = None

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        visible = td["target_visible"][:, 0]
        start = td["step_count"][:, 0] == 0
        if self._seen is None or self._seen.shape != visible.shape:
            self._seen = torch.zeros_like(visible)
        self._seen = (self._seen & ~start) | visible
        td = self.policy(td)  # every step, so a stateful policy (the planner's cursor) stays in step
        oracle = self.oracle(td.select(*self.oracle.in_keys).clone())["action"]
        td.set("action", torch.where(self._seen[:, None], oracle, td["action"]))
        return td
