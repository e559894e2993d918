"""Spatial information entropy (Sec 3.2), updated in O(R^2) per step.

The paper's density update Phi_t = (1 - alpha) Phi_{t-1} + alpha / A_r * J_r (eq. for Phi_t) scales the
whole map, an O(M^2) operation. We store ``Phi = s * Q`` with a per-world scale ``s``: the global decay
is ``s <- (1 - alpha) s`` and only the A_r cells inside the FOV change in ``Q``. With
``S1 = sum Q`` and ``S2 = sum Q log Q`` kept incrementally, the entropy of the scaled map is

    H = -sum s Q log(s Q) = -s log(s) S1 - s S2,

exact in closed form. When ``s`` gets small we fold it back into ``Q`` (O(M^2), once every
log(1e-6)/log(1 - alpha) steps, about 900 steps at alpha = 0.015) to keep float64 well conditioned.
"""

from __future__ import annotations

import math

import torch

_RENORMALISE_BELOW = 1e-6


def _xlogx(x: torch.Tensor) -> torch.Tensor:
    return torch.special.xlogy(x, x)


class InformationDensityMap:
    """Per-world information correlation density on a padded grid [n, M + 2p, M + 2p] (float64).

    Padding cells (outside the map) are never counted: FOV windows are read and written through
    flat indices into the padded grid, with a mask selecting the in-map cells of the FOV. Padding
    holds 1.0 so that every window value is positive (x log x without the 0 log 0 case).
    """

    def __init__(self, num_envs: int, size: int, pad: int, alpha: float, device: torch.device) -> None:
        self.size, self.pad, self.alpha = size, pad, float(alpha)
        self.area = size * size  # A: number of grid points (Sec 3.2)
        side = size + 2 * pad
        self.q = torch.zeros((num_envs, side, side), dtype=torch.float64, device=device)
        self.scale = torch.ones(num_envs, dtype=torch.float64, device=device)
        self.s1 = torch.zeros(num_envs, dtype=torch.float64, device=device)
        self.s2 = torch.zeros(num_envs, dtype=torch.float64, device=device)

    def inner(self) -> torch.Tensor:
        """View of the unscaled map without padding, [n, M, M]."""
        p = self.pad
        return self.q[:, p : p + self.size, p : p + self.size]

    def reset(self, idx: torch.Tensor) -> None:
        """Phi_0 = 1 / A on the map, for the worlds ``idx``."""
        p, m = self.pad, self.size
        self.q[idx] = 1.0
        self.q[idx, p : p + m, p : p + m] = 1.0 / self.area
        self.scale[idx] = 1.0
        # uniform map: the sums in closed form (H_0 = log A) rather than an O(M^2) pass
        self.s1[idx] = 1.0
        self.s2[idx] = -math.log(self.area)

    def _resum(self, idx: torch.Tensor) -> None:
        inner = self.inner()[idx]
        self.s1[idx] = inner.sum(dim=(1, 2))
        self.s2[idx] = _xlogx(inner).sum(dim=(1, 2))

    def density(self) -> torch.Tensor:
        """Phi_t on the map, [n, M, M] (O(M^2): for tests, plots and checks)."""
        return self.scale[:, None, None] * self.inner()

    def entropy(self) -> torch.Tensor:
        """H_t = -sum Phi log Phi in closed form from the running sums, [n]."""
        s = self.scale
        return -torch.special.xlogy(s, s) * self.s1 - s * self.s2

    def decay(self) -> torch.Tensor:
        """Apply the global (1 - alpha) decay to the scale; returns alpha / s_t per world, the factor
        by which J_r / A_r enters ``Q`` (see :func:`uav_torchrl.envs.fov.window_chunk`)."""
        self.scale.mul_(1.0 - self.alpha)
        return self.alpha / self.scale

    def apply(self, s1_increment: torch.Tensor, s2_increment: torch.Tensor) -> torch.Tensor:
        """Add the window increments of S1 and S2, fold small scales back; returns the entropy [n]."""
        self.s1 += s1_increment
        self.s2 += s2_increment
        small = self.scale < _RENORMALISE_BELOW
        if bool(small.any()):
            idx = small.nonzero().squeeze(1)
            self.q[idx] *= self.scale[idx, None, None]
            self.scale[idx] = 1.0
            self._resum(idx)
        return self.entropy()

    def replace(self, flat_idx: torch.Tensor, in_fov: torch.Tensor) -> torch.Tensor:
        """alpha = 1: Phi_t = J_r / A_r exactly, the old map is forgotten (O(M^2), degenerate case)."""
        area_r = in_fov.sum(dim=1).clamp(min=1).to(torch.float64)
        self.inner().zero_()
        self.scale.fill_(1.0)
        window = torch.take(self.q, flat_idx)
        new = torch.where(in_fov, 1.0 / area_r[:, None], window)  # padding keeps its 1.0
        self.q.view(-1).index_put_((flat_idx.reshape(-1),), new.reshape(-1))
        self._resum(torch.arange(self.q.shape[0], device=self.q.device))
        return self.entropy()
