"""Search baselines of Sec 4.3 as TensorDict policies: coverage path planning and random walk [34].

Both read the env's own keys (``uav_position``, ``uav_heading``, ``step_count`` and the sensed
``obstacle_obs``/``target_obs``), keep per-world state (re-initialised where ``step_count == 0``) and
write ``action`` (heading rate, plus a zero acceleration when the env has one).
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase

from uav_torchrl.envs import EnvConfig
from uav_torchrl.envs.sweep import CoverageSweep
from uav_torchrl.validation import integer_at_least


def _obstacle_ahead(td: TensorDictBase, avoid_range: float) -> tuple[torch.Tensor, torch.Tensor]:
    """(ahead [n], bearing [n]): an obstacle within ``avoid_range`` in the front half-plane."""
    rho, phi = td["obstacle_obs"][:, 0], td["obstacle_obs"][:, 1]
    ahead = td["obstacle_visible"][:, 0] & (rho < avoid_range) & (phi.abs() < math.pi / 2)
    return ahead, phi


class _SearchPolicy(TensorDictModuleBase):
    in_keys = [
        "uav_position",
        "uav_heading",
        "step_count",
        "obstacle_obs",
        "obstacle_visible",
        "target_obs",
        "target_visible",
    ]
    out_keys = ["action"]

    def __init__(
        self, env_config: EnvConfig, avoid_range: float | None = None, heading_gain: float = 2.0, k_p: float = 10.0
    ) -> None:
        super().__init__()
        self.cfg = env_config
        self.omega_max = float(env_config.omega_max)
        self.avoid_range = float(avoid_range if avoid_range is not None else env_config.fov_radius)
        self.heading_gain, self.k_p = float(heading_gain), float(k_p)
        self.action_dim = 2 if env_config.action_accel else 1

    def _steer(self, err: torch.Tensor) -> torch.Tensor:
        return (self.heading_gain * err).clamp(-self.omega_max, self.omega_max)

    def _steer_around(self, td: TensorDictBase, goal_err: torch.Tensor) -> torch.Tensor:
        """Heading rate towards a goal bearing (relative to the heading); within ``avoid_range`` of an
        obstacle it is blended with the prior policy's repulsion -k_p phi_o (Sec 4.1)."""
        rho, phi = td["obstacle_obs"][:, 0], td["obstacle_obs"][:, 1]
        near = td["obstacle_visible"][:, 0] & (rho < self.avoid_range)
        avoid = (self.heading_gain * goal_err - self.k_p * phi).clamp(-self.omega_max, self.omega_max)
        return torch.where(near, avoid, self._steer(goal_err))

    def _write(self, td: TensorDictBase, omega: torch.Tensor) -> TensorDictBase:
        action = omega[:, None]
        if self.action_dim == 2:
            action = torch.cat((action, torch.zeros_like(action)), dim=1)
        td.set("action", action)
        return td


class CoveragePathPlanner(_SearchPolicy):
    """Coverage path planning (Sec 4.3, [6]): back-and-forth sweeps of sub-regions with reactive
    obstacle avoidance; follows the target while it is seen (``track_target``) and resumes the sweep
    at the current waypoint when it is lost. A waypoint not reached in time, or lying just behind a
    near obstacle (probably inside it), is skipped; after the last waypoint the sweep starts over."""

    def __init__(
        self, env_config: EnvConfig, regions_per_side: int = 2, track_target: bool = True, **kw: float
    ) -> None:
        super().__init__(env_config, **kw)
        integer_at_least("regions_per_side", regions_per_side)
        self.track_target = track_target
        self.sweep = CoverageSweep(env_config, regions_per_side)
        self._wp: torch.Tensor | None = None
        self._deadline: torch.Tensor | None = None

    @property
    def waypoints(self) -> torch.Tensor:
        return self.sweep.waypoints

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        pos, heading = td["uav_position"], td["uav_heading"][:, 0]
        n = pos.shape[0]
        self.sweep.to(pos.device)
        start = td["step_count"][:, 0] == 0
        if self._wp is None or self._wp.shape[0] != n:
            self._wp = torch.zeros(n, dtype=torch.long, device=pos.device)
            self._deadline = torch.zeros(n, dtype=torch.long, device=pos.device)
            start = torch.ones(n, dtype=torch.bool, device=pos.device)
        assert self._deadline is not None
        if start.any():  # begin at the nearest waypoint, then go round the cycle
            self._wp[start], self._deadline[start] = self.sweep.start(pos[start])
        tracking = td["target_visible"][:, 0] & self.track_target
        self._wp, self._deadline = self.sweep.step(
            self._wp, self._deadline, pos, heading, td["obstacle_obs"], td["obstacle_visible"][:, 0], tracking
        )
        goal = self.sweep.bearing(self._wp, pos, heading)
        goal = torch.where(tracking, td["target_obs"][:, 1], goal)
        return self._write(td, self._steer_around(td, goal))


class RandomWalk(_SearchPolicy):
    """Random walk [34]: straight flight; when an obstacle is detected ahead, a random heading change
    (|delta| ~ U(pi/2, pi), away from the obstacle's side) is flown at the maximum turn rate, then
    straight flight again (a new change is drawn if an obstacle is still ahead).
    Pure search by default; ``track_target=True`` follows a visible target like the planner."""

    def __init__(
        self,
        env_config: EnvConfig,
        seed: int = 0,
        track_target: bool = False,
        avoid_range: float | None = None,
        world_seeds: list[int] | None = None,
        **kw: float,
    ) -> None:
        # reacts late by default (2.5 v ahead), as a blind straight-flight walker would
        super().__init__(env_config, avoid_range=avoid_range or 2.5 * env_config.uav_speed, **kw)
        self.track_target = track_target
        self._generator = torch.Generator().manual_seed(int(seed))
        # one generator per world (evaluation suites): a world's turns do not depend on its batch
        self._world_gens = [torch.Generator().manual_seed(int(x)) for x in world_seeds] if world_seeds else None
        self._turn: torch.Tensor | None = None

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        n, dev = td.shape[0], td.device
        start = td["step_count"][:, 0] == 0
        if self._turn is None or self._turn.shape[0] != n:
            self._turn = torch.zeros(n, device=dev)
        self._turn[start] = 0.0
        ahead, phi_o = _obstacle_ahead(td, self.avoid_range)
        new_turn = ahead & (self._turn == 0)
        if self._world_gens is not None and len(self._world_gens) == n:
            u = torch.cat([torch.rand(1, generator=g) for g in self._world_gens])
        else:
            u = torch.rand(n, generator=self._generator)
        mag = (math.pi / 2 + u * (math.pi / 2)).to(dev)
        away = torch.where(phi_o >= 0, -1.0, 1.0)  # turn away from the side the obstacle is on
        self._turn = torch.where(new_turn, mag * away, self._turn)
        omega = self._turn.clamp(-self.omega_max, self.omega_max)
        self._turn = self._turn - omega
        self._turn = torch.where(self._turn.abs() < 1e-6, torch.zeros_like(self._turn), self._turn)
        if self.track_target:
            follow = self._steer_around(td, td["target_obs"][:, 1])
            omega = torch.where(td["target_visible"][:, 0], follow, omega)
        return self._write(td, omega)
