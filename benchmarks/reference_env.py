"""A straightforward single-world numpy implementation of the paper's environment, formulas taken literally.

The yardstick for ``env_throughput.py --reference``: what a researcher would write first. Every step it
updates the information density over the whole M x M map, Phi_t = (1 - alpha) Phi_{t-1} + alpha / A_r J_r,
and sums H_t = -sum Phi log Phi over it (Sec 3.2), finds the nearest obstacle within R by a distance over all
cells, and moves the target with the Markov-chain controls and velocity-obstacle avoidance (Sec 2.2). Same
dynamics and formulas as :class:`uav_torchrl.envs.UAVSearchTrackEnv`, none of its O(R^2) bookkeeping.
"""

from __future__ import annotations

import math

import numpy as np

from uav_torchrl.envs import EnvConfig


class LiteralEnv:
    """One world on the maps ``obstacle`` / ``occlusion`` ([M, M] bool, indexed [x, y])."""

    def __init__(self, config: EnvConfig, obstacle: np.ndarray, occlusion: np.ndarray, seed: int = 0) -> None:
        self.cfg, self.obstacle, self.occlusion = config, obstacle, occlusion
        m = config.size
        self.rng = np.random.default_rng(seed)
        self.xs, self.ys = np.meshgrid(np.arange(m), np.arange(m), indexing="ij")
        self.controls = np.asarray(config.target_controls, dtype=float)
        d = 2 * math.pi / 24
        self.vo = np.array([0.0] + [s * k * d for k in range(1, 12) for s in (1, -1)] + [math.pi])
        self.look = np.linspace(config.target_lookahead / 4, config.target_lookahead, 4)

    def reset(self, uav: np.ndarray, heading: float, target: np.ndarray, target_heading: float) -> None:
        m = self.cfg.size
        self.pos, self.theta = np.asarray(uav, dtype=float), float(heading)
        self.tgt, self.tgt_theta, self.tgt_v, self.ctrl = np.asarray(target, dtype=float), target_heading, 0.0, 0
        self.tgt_v = self.cfg.target_speed
        self.phi = np.full((m, m), 1.0 / (m * m))  # Phi_0 = 1 / A
        self.covered = np.zeros((m, m), dtype=bool)
        self.visible = self._target_visible()
        self.entropy = self._entropy()

    def _blocked(self, p: np.ndarray) -> bool:
        c = np.round(p).astype(int)
        m = self.cfg.size
        return bool(c[0] < 0 or c[1] < 0 or c[0] >= m or c[1] >= m or self.obstacle[c[0], c[1]])

    def _entropy(self) -> float:
        p = self.phi[self.phi > 0]
        return float(-(p * np.log(p)).sum())

    def _target_visible(self) -> bool:
        c = np.round(self.tgt).astype(int)
        near = float(((self.tgt - self.pos) ** 2).sum()) <= self.cfg.fov_radius**2
        return near and not bool(self.occlusion[c[0], c[1]])

    def step(self, omega: float) -> tuple[float, bool]:
        """One step; returns (reward r1 + r2 + r3 + r4, collided)."""
        cfg = self.cfg
        omega = float(np.clip(omega, -cfg.omega_max, cfg.omega_max))
        self.theta = math.remainder(self.theta + omega * cfg.dt, 2 * math.pi)
        old = self.pos
        self.pos = old + cfg.uav_speed * cfg.dt * np.array([math.cos(self.theta), math.sin(self.theta)])
        k = max(1, math.ceil(cfg.uav_speed * cfg.dt / 0.5))
        collided = any(self._blocked(old + f / k * (self.pos - old)) for f in range(1, k + 1))
        self._move_target()
        # Sec 3.2 literally: the FOV indicator over the whole map, the density update, the entropy sum
        fov = (self.xs - self.pos[0]) ** 2 + (self.ys - self.pos[1]) ** 2 <= cfg.fov_radius**2
        area_r = max(1, int(fov.sum()))
        self.phi = (1 - cfg.alpha) * self.phi + cfg.alpha / area_r * fov
        self.covered |= fov & ~self.obstacle
        entropy = self._entropy()
        near = fov & self.obstacle  # nearest obstacle within R (observation; computed as the env does)
        if near.any():
            d2 = (self.xs[near] - self.pos[0]) ** 2 + (self.ys[near] - self.pos[1]) ** 2
            self.nearest_obstacle = float(np.sqrt(d2.min()))
        visible = self._target_visible()
        reward = (
            cfg.k1 * (entropy - self.entropy)
            + cfg.k2 * visible
            - cfg.k3 * (self.visible and not visible)
            - cfg.k4 * collided
        )
        self.entropy, self.visible = entropy, visible
        self.noisy = self.rng.normal(size=4)  # the observation noise draws of Sec 2.1
        return reward, collided

    def _move_target(self) -> None:
        cfg = self.cfg
        if len(self.controls) > 1 and self.rng.random() >= cfg.target_p_l:
            self.ctrl = (self.ctrl + self.rng.integers(1, len(self.controls))) % len(self.controls)
        a_g, w_g = self.controls[self.ctrl]
        self.tgt_v = float(np.clip(self.tgt_v + a_g * cfg.dt, 0.0, 2 * cfg.target_speed))
        for off in self.vo:
            heading = self.tgt_theta + w_g * cfg.dt + off
            d = np.array([math.cos(heading), math.sin(heading)])
            if not any(self._blocked(self.tgt + s * d) for s in self.look):
                self.tgt_theta, self.tgt = heading, self.tgt + self.tgt_v * cfg.dt * d
                return
        self.tgt_theta = self.rng.uniform(-math.pi, math.pi)  # no free heading: stay, redraw
