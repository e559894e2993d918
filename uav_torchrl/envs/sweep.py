"""The boustrophedon coverage sweep (Sec 4.3's coverage path planning, [6]) as a stateless waypoint cursor.

One home for the sweep's rules, used by the coverage-planner baseline (``CoveragePathPlanner``) and by the
env's sweep cue (``env.sweep_cue``, beyond the paper): the per-world cursor (waypoint index, deadline) lives
with the caller, these functions only advance it.
"""

from __future__ import annotations

import math

import torch

from .config import EnvConfig
from .geometry import wrap_angle


def coverage_waypoints(size: int, fov_radius: float, regions_per_side: int = 2, overlap: float = 0.1) -> torch.Tensor:
    """Boustrophedon waypoints [K, 2]: the map is split into ``regions_per_side`` x ``regions_per_side``
    sub-regions visited in a serpentine; each is swept by back-and-forth lanes along y spaced
    2R (1 - overlap) apart and R (1 - 2 overlap) from the region border, so an empty map is covered."""
    edges = torch.linspace(0.0, size - 1.0, regions_per_side + 1)
    margin = fov_radius * (1 - 2 * overlap)
    spacing = 2 * fov_radius * (1 - overlap)
    points: list[tuple[float, float]] = []
    for row in range(regions_per_side):
        cols = range(regions_per_side) if row % 2 == 0 else reversed(range(regions_per_side))
        for col in cols:
            x0, x1 = float(edges[col]) + margin, float(edges[col + 1]) - margin
            y0, y1 = float(edges[row]) + margin, float(edges[row + 1]) - margin
            lanes = max(2, math.ceil((x1 - x0) / spacing) + 1)
            xs = torch.linspace(x0, x1, lanes).tolist()
            if col % 2 == 1 and row % 2 == 0 or col % 2 == 0 and row % 2 == 1:
                xs = xs[::-1]  # continue from the side nearest to the previous region
            for k, x in enumerate(xs):
                ys = (y0, y1) if k % 2 == 0 else (y1, y0)
                points += [(x, ys[0]), (x, ys[1])]
    return torch.tensor(points)


class CoverageSweep:
    """Waypoint cursor rules of the sweep: start at the nearest waypoint, then go round the cycle; a waypoint
    not reached in time (deadline 1.5 x the straight flight + 15 steps, counted while the target is not in
    view), or lying just behind a near obstacle (probably inside it), is skipped."""

    def __init__(self, env_config: EnvConfig, regions_per_side: int = 2, device: torch.device | str = "cpu") -> None:
        self.cfg = env_config
        self.waypoints = coverage_waypoints(env_config.size, env_config.fov_radius, regions_per_side).to(device)

    def to(self, device: torch.device | str) -> CoverageSweep:
        self.waypoints = self.waypoints.to(device)
        return self

    def deadline(self, pos: torch.Tensor, wp: torch.Tensor) -> torch.Tensor:
        """Steps allowed to reach waypoint ``wp`` [n] from ``pos`` [n, 2]."""
        dist = (self.waypoints[wp] - pos).norm(dim=1)
        return (1.5 * dist / self.cfg.uav_speed).ceil().long() + 15

    def start(self, pos: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(waypoint, deadline) [n] of a sweep starting at ``pos`` [n, 2]: the nearest waypoint."""
        wp = torch.cdist(pos, self.waypoints).argmin(dim=1)
        return wp, self.deadline(pos, wp)

    def step(
        self,
        wp: torch.Tensor,
        deadline: torch.Tensor,
        pos: torch.Tensor,
        heading: torch.Tensor,
        obstacle_obs: torch.Tensor,
        obstacle_visible: torch.Tensor,
        tracking: torch.Tensor,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """The cursor after one decision step (new tensors): the deadline counts down unless ``tracking``,
        then the waypoint advances if reached, overdue or blocked (not while tracking)."""
        cfg = self.cfg
        rel = self.waypoints[wp] - pos
        reached = rel.norm(dim=1) < cfg.uav_speed
        deadline = deadline - (~tracking).long()
        rho, phi = obstacle_obs[:, 0], obstacle_obs[:, 1]
        bearing = wrap_angle(torch.atan2(rel[:, 1], rel[:, 0]) - heading)
        blocked = (
            obstacle_visible
            & (rho < 0.75 * cfg.fov_radius)
            & (wrap_angle(bearing - phi).abs() < math.pi / 4)
            & (rel.norm(dim=1) < rho + 2 * cfg.obstacle_radius[1])
        )
        advance = reached | (deadline <= 0) | (blocked & ~tracking)
        if advance.any():
            wp = torch.where(advance, (wp + 1) % len(self.waypoints), wp)
            deadline = torch.where(advance, self.deadline(pos, wp), deadline)
        return wp, deadline

    def bearing(self, wp: torch.Tensor, pos: torch.Tensor, heading: torch.Tensor) -> torch.Tensor:
        """Bearing [n] of waypoint ``wp`` relative to the heading."""
        rel = self.waypoints[wp] - pos
        return wrap_angle(torch.atan2(rel[:, 1], rel[:, 0]) - heading)
