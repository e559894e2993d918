"""Random irregular polygons (obstacle set Z, occlusion set B of Sec 2.2) and their rasterisation.

Each polygon is star-shaped around its centre: ``V`` vertices at jittered angles with random radii, so
consecutive vertices are less than pi apart and a cell lies inside iff it is on the inner side of the
edge of the angular sector that contains it. Rasterisation touches only each polygon's bounding box.
"""

from __future__ import annotations

import math

import torch


def wrap_angle(a: torch.Tensor) -> torch.Tensor:
    """Wrap angles to [-pi, pi)."""
    return torch.remainder(a + math.pi, 2 * math.pi) - math.pi


def random_star_polygons(
    centres: torch.Tensor, radius_range: tuple[float, float], vertices: int, generator: torch.Generator
) -> tuple[torch.Tensor, torch.Tensor]:
    """Vertex angles (sorted in [0, 2pi)) and radii for polygons at ``centres`` [..., 2].

    Returns ``(angles, radii)``, both [..., vertices].
    """
    shape = (*centres.shape[:-1], vertices)
    dev = centres.device
    jitter = 0.35 if vertices >= 4 else 0.2  # keeps every angular gap below pi
    step = 2 * math.pi / vertices
    base = torch.arange(vertices, device=dev, dtype=torch.float32) * step
    noise = (torch.rand(shape, generator=generator, device=dev) * 2 - 1) * jitter * step
    rotation = torch.rand((*centres.shape[:-1], 1), generator=generator, device=dev) * 2 * math.pi
    angles = torch.remainder(base + noise + rotation, 2 * math.pi).sort(dim=-1).values
    lo, hi = radius_range
    radii = lo + (hi - lo) * torch.rand(shape, generator=generator, device=dev)
    return angles, radii


def points_in_star_polygons(
    points: torch.Tensor, centres: torch.Tensor, angles: torch.Tensor, radii: torch.Tensor
) -> torch.Tensor:
    """Whether ``points`` [P, K, 2] lie inside polygons (``centres`` [P, 2], ``angles``/``radii`` [P, V])."""
    rel = points - centres[:, None, :]
    psi = torch.remainder(torch.atan2(rel[..., 1], rel[..., 0]), 2 * math.pi)
    vertices = angles.shape[-1]
    k0 = torch.searchsorted(angles.contiguous(), psi.contiguous(), right=True) - 1
    k0 = torch.remainder(k0, vertices)  # a point before the first vertex lies in the last sector
    k1 = torch.remainder(k0 + 1, vertices)
    vx, vy = radii * torch.cos(angles), radii * torch.sin(angles)
    x0, y0 = vx.gather(1, k0), vy.gather(1, k0)
    x1, y1 = vx.gather(1, k1), vy.gather(1, k1)
    cross = (x1 - x0) * (rel[..., 1] - y0) - (y1 - y0) * (rel[..., 0] - x0)
    return cross >= 0


def rasterise_polygons(centres: torch.Tensor, angles: torch.Tensor, radii: torch.Tensor, size: int) -> torch.Tensor:
    """Boolean occupancy [n, size, size] (indexed ``[world, x, y]``) of ``count`` polygons per world.

    ``centres`` is [n, count, 2]; ``angles``/``radii`` are [n, count, V]. Cell (x, y) has its centre at
    the integer coordinates and is occupied when that centre lies inside a polygon.
    """
    n, count = centres.shape[:2]
    dev = centres.device
    grid = torch.zeros((n, size, size), dtype=torch.bool, device=dev)
    if count == 0 or n == 0:
        return grid
    half = int(math.ceil(float(radii.max()))) + 1
    offs = torch.arange(-half, half + 1, device=dev)
    ox, oy = torch.meshgrid(offs, offs, indexing="ij")
    flat_c = centres.reshape(n * count, 2)
    base = flat_c.round().long()
    cx = base[:, None, 0] + ox.reshape(1, -1)
    cy = base[:, None, 1] + oy.reshape(1, -1)
    pts = torch.stack((cx, cy), dim=-1).to(centres.dtype)
    inside = points_in_star_polygons(pts, flat_c, angles.reshape(n * count, -1), radii.reshape(n * count, -1))
    inside &= (cx >= 0) & (cx < size) & (cy >= 0) & (cy < size)
    world = torch.arange(n, device=dev).repeat_interleave(count)[:, None].expand_as(cx)
    grid[world[inside], cx[inside], cy[inside]] = True
    return grid


def place_separated_centres(
    n: int,
    count: int,
    size: int,
    r_max: float,
    gap: float,
    tries: int,
    generator: torch.Generator,
    device: torch.device,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Greedy rejection sampling of ``count`` polygon centres per world, inside the map and separated.

    Bounding circles (radius ``r_max``) stay inside the map and at least ``gap`` cells apart, so a
    free corridor always separates obstacles. Returns ``(centres [n, count, 2], failed [n])``.
    """
    lo, hi = r_max, size - 1 - r_max
    sep = 2 * r_max + gap
    centres = torch.zeros((n, count, 2), device=device)
    failed = torch.zeros(n, dtype=torch.bool, device=device)
    for j in range(count):
        cand = lo + (hi - lo) * torch.rand((n, tries, 2), generator=generator, device=device)
        if j == 0:
            ok = torch.ones((n, tries), dtype=torch.bool, device=device)
        else:
            dist = torch.cdist(cand, centres[:, :j])
            ok = (dist >= sep).all(dim=-1)
        first = ok.to(torch.int8).argmax(dim=1)
        failed |= ~ok.any(dim=1)
        centres[:, j] = cand[torch.arange(n, device=device), first]
    return centres, failed
