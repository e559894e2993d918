"""RGB rasters of one world (numpy only): what ``env.render()`` returns and the frames of episode videos.

Rendering lives beside the env it draws; ``uav_torchrl.viz`` builds pictures and videos on top of it.
"""

from __future__ import annotations

import numpy as np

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
