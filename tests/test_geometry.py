"""Random star-shaped polygons: inside test and rasterisation against matplotlib's Path."""

from __future__ import annotations

import numpy as np
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.path import Path

from uav_torchrl.envs.geometry import (
    place_separated_centres,
    points_in_star_polygons,
    random_star_polygons,
    rasterise_polygons,
)


def mpl_inside(centre, angles, radii, pts):
    verts = np.stack([centre[0] + radii * np.cos(angles), centre[1] + radii * np.sin(angles)], 1)
    return Path(verts).contains_points(pts)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31), vertices=st.integers(3, 10))
def test_inside_matches_matplotlib(seed, vertices):
    g = torch.Generator().manual_seed(seed)
    centre = torch.tensor([[20.0, 20.0]])
    ang, rad = random_star_polygons(centre, (3.0, 9.0), vertices, g)
    assert bool((ang[0, 1:] > ang[0, :-1]).all())
    gaps = torch.diff(torch.cat([ang[0], ang[0, :1] + 2 * np.pi]))
    assert float(gaps.max()) < np.pi  # star-convex sectors
    pts = torch.rand((1, 2000, 2), generator=g, dtype=torch.float32) * 24 + 8
    ours = points_in_star_polygons(pts, centre, ang, rad)[0].numpy()
    ref = mpl_inside(centre[0].numpy(), ang[0].numpy(), rad[0].numpy(), pts[0].numpy())
    assert (ours == ref).mean() > 0.999  # only points within float error of an edge may differ


def test_rasterise_matches_brute_force_matplotlib():
    g = torch.Generator().manual_seed(1)
    centres = torch.tensor([[[15.0, 15.0], [40.0, 30.0]], [[5.0, 45.0], [30.0, 10.0]]])
    ang, rad = random_star_polygons(centres, (4.0, 10.0), 7, g)
    grid = rasterise_polygons(centres, ang, rad, 50).numpy()
    xs, ys = np.meshgrid(np.arange(50), np.arange(50), indexing="ij")
    pts = np.stack([xs.ravel(), ys.ravel()], 1).astype(float)
    for w in range(2):
        ref = np.zeros(2500, bool)
        for k in range(2):
            ref |= mpl_inside(centres[w, k].numpy(), ang[w, k].numpy(), rad[w, k].numpy(), pts)
        assert (grid[w].ravel() == ref).mean() > 0.998
        assert grid[w].sum() > 50


def test_separated_centres_keep_the_gap():
    g = torch.Generator().manual_seed(0)
    c, failed = place_separated_centres(8, 4, 125, 12.0, 6.0, 200, g, torch.device("cpu"))
    assert not failed.any()
    d = torch.cdist(c, c) + torch.eye(4) * 1e9
    assert float(d.min()) >= 30.0
    assert float(c.min()) >= 12.0 and float(c.max()) <= 124 - 12.0
