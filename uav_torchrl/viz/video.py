"""Episode videos (MP4 or GIF) drawn frame by frame from the env's own state.

Each frame is the world's raster (``uav_torchrl.envs.raster``: covered cells, occlusion zones, obstacles, both
trails, the FOV disc) with a bar on top coloured by the mode of Sec 3.3 (grey search, green track, orange
predict) and, while the GP predicts the lost target, its predicted path (orange) and a ring of twice the
predicted position's standard deviation around the current prediction. Needs the ``video`` extra (imageio and
imageio-ffmpeg for MP4; GIF uses Pillow).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from uav_torchrl.config import VIDEO_FORMATS
from uav_torchrl.envs import UAVSearchTrackEnv
from uav_torchrl.envs.raster import _draw_track

FORMATS = VIDEO_FORMATS
MODE_COLOURS = {0: (150, 150, 150), 1: (40, 170, 60), 2: (245, 150, 30)}  # search, track, predict
_PREDICTED = np.array([245, 150, 30], np.uint8)
BAR = 6  # mode bar height in cells


def frame(env: UAVSearchTrackEnv, world: int, fill: Any | None = None, scale: int = 3) -> np.ndarray:
    """One RGB frame [H, W, 3] (uint8) of ``world`` now; ``fill`` (the GP fill transform) adds mode and prediction."""
    img = env.render(world, scale=scale)
    mode = 0
    if fill is not None and getattr(fill, "mode", None) is not None:
        mode = int(fill.mode[world])
        if mode == 2:  # PREDICT: the remaining predicted path and a 2-sigma ring at the current prediction
            k = int(fill.k[world].clamp(max=fill.m_max - 1))
            plan = fill.plan[world, k:].detach().cpu().numpy()
            plan = plan[np.isfinite(plan).all(axis=1)]
            if len(plan):
                _draw_track(img, plan, scale, _PREDICTED)
                sigma = float(fill.plan_var[world, k].clamp(min=0).sqrt())
                ring = np.linspace(0, 2 * np.pi, 180)
                circle = plan[0][None] + 2 * sigma * np.stack((np.cos(ring), np.sin(ring)), 1)
                _draw_track(img, circle, scale, _PREDICTED)
    bar = np.empty((BAR * scale, img.shape[1], 3), np.uint8)
    bar[:] = MODE_COLOURS.get(mode, MODE_COLOURS[0])
    return np.concatenate((bar, img), axis=0)


def write_video(frames: list[np.ndarray], path: Path, fps: int = 20) -> Path:
    """Write ``frames`` as ``path`` (.mp4 with imageio-ffmpeg, .gif with Pillow), atomically."""
    try:
        import imageio.v2 as imageio
    except ImportError as err:  # pragma: no cover - the extra is installed in dev
        raise ValueError("video: needs the video extra (pip install -c constraints.txt 'uav-torchrl[video]')") from err
    suffix = path.suffix.lstrip(".")
    if suffix not in FORMATS:
        raise ValueError(f"video_format={suffix!r}: expected one of {FORMATS}")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.stem + ".tmp." + suffix)
    if suffix == "mp4":  # H.264 wants even sides; 16-pixel blocks avoid imageio's resize warning
        h, w = frames[0].shape[:2]
        pad_h, pad_w = (-h) % 16, (-w) % 16
        frames = [np.pad(f, ((0, pad_h), (0, pad_w), (0, 0)), constant_values=255) for f in frames]
        imageio.mimwrite(tmp, frames, fps=fps, codec="libx264", quality=7, macro_block_size=16)
    else:
        imageio.mimwrite(tmp, frames, duration=1000 / fps, loop=0)
    tmp.replace(path)
    return path
