"""Pictures of one world: an RGB array for ``env.render()`` and a labelled PNG of an episode."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from uav_torchrl.files import pyplot, save_figure

if TYPE_CHECKING:  # pragma: no cover
    from uav_torchrl.envs import UAVSearchTrackEnv

_WHITE = np.array([255, 255, 255], np.uint8)
_COVERED = np.array([222, 235, 247], np.uint8)
_OCCLUSION = np.array([190, 190, 190], np.uint8)
_OBSTACLE = np.array([30, 30, 30], np.uint8)
_FOV = np.array([120, 190, 255], np.uint8)
_UAV = np.array([20, 90, 220], np.uint8)
_TARGET = np.array([220, 40, 40], np.uint8)


def _draw_track(img: np.ndarray, track: np.ndarray, scale: int, colour: np.ndarray) -> None:
    """Draw a polyline (cells) into ``img`` (rows = y from the top) by dense sampling."""
    h = img.shape[0]
    if len(track) == 1:
        track = np.repeat(track, 2, axis=0)
    for a, b in zip(track[:-1], track[1:], strict=False):
        k = max(2, int(np.ceil(np.abs(b - a).max() * scale * 2)))
        pts = a[None] + np.linspace(0.0, 1.0, k)[:, None] * (b - a)[None]
        px = np.clip(((pts[:, 0] + 0.5) * scale).astype(int), 0, img.shape[1] - 1)
        py = np.clip(h - 1 - ((pts[:, 1] + 0.5) * scale).astype(int), 0, h - 1)
        img[py, px] = colour
        img[np.clip(py + 1, 0, h - 1), px] = colour


def render_world(
    maps: dict[str, np.ndarray], uav_track: np.ndarray, target_track: np.ndarray, fov_radius: float, scale: int = 4
) -> np.ndarray:
    """RGB uint8 image, y axis up: covered cells, occlusion zones, obstacles, FOV ring, both tracks."""
    m = maps["obstacle"].shape[0]
    cells = np.empty((m, m, 3), np.uint8)
    cells[:] = _WHITE
    cells[maps["covered"]] = _COVERED
    cells[maps["occlusion"]] = _OCCLUSION
    cells[maps["obstacle"]] = _OBSTACLE
    img = np.ascontiguousarray(cells.transpose(1, 0, 2)[::-1].repeat(scale, 0).repeat(scale, 1))
    cx, cy = uav_track[-1]
    ring = np.linspace(0, 2 * np.pi, 720)
    ring_track = np.stack((cx + fov_radius * np.cos(ring), cy + fov_radius * np.sin(ring)), 1)
    _draw_track(img, ring_track, scale, _FOV)
    _draw_track(img, target_track, scale, _TARGET)
    _draw_track(img, uav_track, scale, _UAV)
    return img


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
