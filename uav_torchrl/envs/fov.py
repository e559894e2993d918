"""The per-step FOV kernel: density update (Sec 3.2), coverage and nearest obstacle in one window pass.

Each world reads and writes only the (2 floor(R + 1/2) + 1)^2 cells of its FOV window, through flat
indices into padded grids. Eagerly, worlds are processed in chunks so the window-sized temporaries
stay in cache (about 2x faster than one batch-wide pass on a 2-core CPU). ``torch.compile`` of the
kernel fuses the element-wise chain into one pass over all worlds (the per-step update only; resets
stay eager) and is opt-in: ``env.compile_fov=true``, ~20 s of compilation on the first step.
"""

from __future__ import annotations

from collections.abc import Callable

import torch

CHUNK = 256  # worlds per eager kernel call (the compiled kernel fuses the chain: one call for all)

OBSTACLE, COVERED = 1, 2  # bit flags of the uint8 cell grid (one gather reads both)


def _rows(grid: torch.Tensor, starts: torch.Tensor, k1: int) -> torch.Tensor:
    """The ``k1`` contiguous cells from each flat index in ``starts`` of the flat ``grid``, [len(starts), k1]:
    one row gather through an overlapping unfold view (~4-10x faster than a per-cell ``take`` on this CPU)."""
    return grid.unfold(0, k1, 1).index_select(0, starts)


def _write_rows(grid: torch.Tensor, starts: torch.Tensor, flat: torch.Tensor, values: torch.Tensor) -> None:
    """Write ``values`` [len(starts), k1] back to the rows :func:`_rows` read (in place on the flat ``grid``).
    The rows never share a cell (distinct windows and rows), so copying into the overlapping unfold view
    writes each cell once: ~11% of a step faster than a per-cell ``scatter_`` to the flat indices
    ``flat`` at 1024 worlds on two threads (~3% on one), the same values bit for bit. torch.compile refuses mutation
    through an overlapping view, so the compiled kernel scatters."""
    if torch.compiler.is_compiling():
        grid.scatter_(0, flat.reshape(-1), values.reshape(-1))  # indices are distinct: a plain scatter
    else:
        grid.unfold(0, values.shape[1], 1).index_copy_(0, starts, values)


def window_chunk(
    q: torch.Tensor,
    cells: torch.Tensor,
    flat: torch.Tensor,
    dx: torch.Tensor,
    dy: torch.Tensor,
    in_map: torch.Tensor,
    decay_coef: torch.Tensor,
    r2: float,
    update_density: bool,
    bearing_power: float = 0.0,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """FOV window step for a chunk of ``n`` worlds (in place on ``q`` and ``cells``).

    ``flat`` [n, K1*K1] flat window indices; ``dx``/``dy`` [n, K1] cell-minus-UAV offsets per axis;
    ``in_map`` [n, K1*K1]; ``decay_coef`` [n] = alpha / s_t (the density scale after decay).
    Returns the increments of S1 = sum Q and S2 = sum Q log Q, the newly covered cell count, and the
    squared distance and window index of the nearest obstacle cell in the FOV (inf if none), and, when
    ``bearing_power`` p > 0, the offset sum_c d_c^-p (dx_c, dy_c) over the obstacle cells c in the FOV [n, 2]
    (zeros when p = 0): its direction is the d^-p weighted mean direction of the obstacles around the UAV.
    """
    n, k1 = flat.shape[0], dx.shape[1]
    d2 = ((dx * dx)[:, :, None] + (dy * dy)[:, None, :]).reshape(n, -1)
    in_disc = d2 <= r2
    starts = flat[:, ::k1].reshape(-1)  # each window row is k1 contiguous cells: gather rows, not cells
    if update_density:
        in_fov = in_disc & in_map  # J_r
        area_r = in_fov.sum(dim=1).clamp(min=1).to(torch.float64)  # A_r
        old = _rows(q, starts, k1).reshape(n, -1)
        add = in_fov * (decay_coef / area_r)[:, None]
        new = old + add
        _write_rows(q, starts, flat, new.reshape(-1, k1))
        s1 = add.sum(dim=1)
        # every window value is > 0 (Q starts at 1/A and only grows; padding holds 1): x log x is safe
        s2 = (new * new.log() - old * old.log()).sum(dim=1)
    else:
        s1 = s2 = torch.zeros(n, dtype=q.dtype, device=q.device)
    flags = _rows(cells, starts, k1).reshape(n, -1)
    fresh = (in_disc & ((flags & COVERED) == 0)).sum(dim=1)
    _write_rows(cells, starts, flat, (flags | (in_disc.to(torch.uint8) * COVERED)).reshape(-1, k1))
    od2 = torch.where(((flags & OBSTACLE) != 0) & in_disc, d2, torch.full_like(d2, float("inf")))
    best_d2, best = od2.min(dim=1)
    if bearing_power > 0:  # weights d^-p = (d^2)^(-p/2); cells outside the disc or free weigh 0 (inf^-p)
        d2c = od2.clamp(min=1e-6)
        w = (d2c.reciprocal() if bearing_power == 2 else d2c.pow(-0.5 * bearing_power)).reshape(n, k1, k1)
        pull = torch.stack(((w.sum(dim=2) * dx).sum(dim=1), (w.sum(dim=1) * dy).sum(dim=1)), dim=1)
    else:
        pull = torch.zeros((n, 2), dtype=dx.dtype, device=dx.device)
    return s1, s2, fresh, best_d2, best, pull


class FovKernel:
    """Runs :func:`window_chunk` over all worlds chunk by chunk, eagerly or compiled."""

    def __init__(self, compile: bool = False) -> None:
        self._fn: Callable[..., tuple[torch.Tensor, ...]] = window_chunk
        self.compiled = compile
        if compile:
            self._fn = torch.compile(window_chunk, dynamic=False)

    def __call__(
        self,
        q: torch.Tensor,
        cells: torch.Tensor,
        flat: torch.Tensor,
        dx: torch.Tensor,
        dy: torch.Tensor,
        in_map: torch.Tensor,
        decay_coef: torch.Tensor,
        r2: float,
        update_density: bool,
        bearing_power: float = 0.0,
    ) -> tuple[torch.Tensor, ...]:
        n = flat.shape[0]
        if self.compiled and update_density:  # the per-step update: one call, one shape, compiled
            return self._fn(q, cells, flat, dx, dy, in_map, decay_coef, r2, update_density, bearing_power)
        parts = []
        for i in range(0, n, CHUNK):
            sl = slice(i, i + CHUNK)
            fn = window_chunk
            args = (q, cells, flat[sl], dx[sl], dy[sl], in_map[sl], decay_coef[sl], r2, update_density, bearing_power)
            parts.append(fn(*args))
        if len(parts) == 1:
            return parts[0]
        return tuple(torch.cat(p) for p in zip(*parts, strict=True))
