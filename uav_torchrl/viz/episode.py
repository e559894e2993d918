"""Labelled episode pictures (PNG); the RGB array of ``env.render()`` is drawn by ``uav_torchrl.envs.raster``."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from uav_torchrl.envs.raster import _COVERED, _FOV, _OBSTACLE, _OCCLUSION, _TARGET, _UAV, render_world
from uav_torchrl.files import pyplot, save_figure

__all__ = ["render_world", "save_episode_picture"]

if TYPE_CHECKING:  # pragma: no cover
    from uav_torchrl.envs import UAVSearchTrackEnv


def save_episode_picture(env: UAVSearchTrackEnv, path: str | Path, world: int = 0, title: str | None = None) -> Path:
    """Save a labelled PNG of the current episode of ``world``: map, tracks, FOV, start/end markers."""
    from matplotlib.patches import Circle, Patch

    plt = pyplot()

    maps = env.world_maps(world)
    uav, tgt = env.tracks(world)
    m = env.config.size
    cells = np.ones((m, m, 3))
    cells[maps["covered"]] = _COVERED / 255
    cells[maps["occlusion"]] = _OCCLUSION / 255
    cells[maps["obstacle"]] = _OBSTACLE / 255
    fig, ax = plt.subplots(figsize=(6, 6), dpi=110)
    ax.imshow(cells.transpose(1, 0, 2), origin="lower", extent=(-0.5, m - 0.5, -0.5, m - 0.5))
    ax.plot(tgt[:, 0], tgt[:, 1], color=_TARGET / 255, lw=1.2, label="target")
    ax.plot(uav[:, 0], uav[:, 1], color=_UAV / 255, lw=1.2, label="UAV")
    ax.plot(*uav[0], "o", color=_UAV / 255, ms=5)
    ax.plot(*tgt[0], "o", color=_TARGET / 255, ms=5)
    ax.add_patch(Circle(tuple(uav[-1]), env.config.fov_radius, fill=False, ec=_FOV / 255, lw=1.5))
    handles = ax.get_legend_handles_labels()[0] + [
        Patch(color=_OBSTACLE / 255, label="obstacle"),
        Patch(color=_OCCLUSION / 255, label="occlusion zone"),
        Patch(color=_COVERED / 255, label="covered"),
    ]
    ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.85)
    ax.set_xlim(-0.5, m - 0.5)
    ax.set_ylim(-0.5, m - 0.5)
    ax.set_title(title or f"world {world}, {len(uav) - 1} steps")
    return save_figure(fig, Path(path), dpi="figure")  # atomic: never a half-written picture
