"""Reading a stepped env back: its whole state for exact resume, the maps and tracks of a world, and pictures.

A mixin of :class:`uav_torchrl.envs.search_track_env.UAVSearchTrackEnv`: it reads and writes that env's tensors."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch

from .fov import COVERED as _COVERED
from .fov import OBSTACLE as _OBSTACLE
from .raster import render_world


class WorldInspection:
    """Reading a stepped env back: its whole state for exact resume, the maps and tracks of a world, and pictures."""

    #: the tensors that change while worlds are stepped (maps, coverage, density, tracks); with ``_state``,
    #: ``_last`` and the generators they are everything a stepped env holds beyond its construction
    _WORLD_TENSORS = ("_cells", "_occlusion", "_explorable", "_covered_count", "_uav_track", "_target_track")
    _DENSITY_TENSORS = ("q", "scale", "s1", "s2")

    def stagger(self, generator: torch.Generator) -> torch.Tensor:
        """Move each world's episode clock forward by a random step in [0, max_steps), so the worlds' episodes end
        at different steps and a batch of a few steps per world holds every phase of an episode (on-policy
        training over many worlds); returns the offsets. The shortened first episodes are the caller's to skip."""
        n, steps = self.num_envs, self.config.max_steps
        offsets = torch.randint(0, steps, (n,), generator=generator).to(self.device)
        st = dict(self._state)
        st["step"] = st["step"] + offsets
        self._state = st
        return offsets

    def world_state(self) -> dict[str, Any]:
        """Every world as it stands mid-episode, and the generators' states (training checkpoints): after
        :meth:`load_world_state` the env steps on exactly as this one would."""
        assert self._last is not None
        return {
            "tensors": {k: getattr(self, k).clone() for k in self._WORLD_TENSORS},
            "density": {k: getattr(self._info, k).clone() for k in self._DENSITY_TENSORS},
            "state": {k: v.clone() for k, v in self._state.items()},
            "last": {k: v.clone() for k, v in self._last.items()},
            "rng": self._generator.get_state(),
            "rng_before_reset": self.rng_before_reset,
            "world_rngs": None if self._world_gens is None else [g.get_state() for g in self._world_gens],
        }

    def load_world_state(self, state: Mapping[str, Any]) -> None:
        """Restore :meth:`world_state` into an env built with the same config and number of worlds."""
        dev = self.device
        for k in self._WORLD_TENSORS:
            setattr(self, k, state["tensors"][k].to(dev).clone())
        for k in self._DENSITY_TENSORS:
            setattr(self._info, k, state["density"][k].to(dev).clone())
        self._state = {k: v.to(dev).clone() for k, v in state["state"].items()}
        self._last = {k: v.to(dev).clone() for k, v in state["last"].items()}
        self._generator.set_state(state["rng"])
        self.rng_before_reset = state["rng_before_reset"]
        if state["world_rngs"] is not None and self._world_gens is not None:
            for g, s in zip(self._world_gens, state["world_rngs"], strict=True):
                g.set_state(s)

    def world_maps(self, world: int = 0) -> dict[str, np.ndarray]:
        """Obstacle/occlusion/covered grids and density Phi of one world, [M, M] arrays indexed [x, y]."""
        p, m = self._p, self._m
        sl = (world, slice(p, p + m), slice(p, p + m))
        cells = self._cells[sl].cpu().numpy()
        obstacle = (cells & _OBSTACLE) != 0  # new arrays: a later reset must not change them
        return {
            "obstacle": obstacle,
            "occlusion": self._occlusion[sl].cpu().numpy().copy(),
            "covered": ((cells & _COVERED) != 0) & ~obstacle,
            "density": self._info.density()[world].cpu().numpy(),
        }

    def tracks(self, world: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """UAV and target positions since the episode start (inclusive) for one world, [t + 1, 2]."""
        t = int(self._state["step"][world].clamp(max=self.config.max_steps))
        return (
            self._uav_track[world, : t + 1].cpu().numpy().copy(),
            self._target_track[world, : t + 1].cpu().numpy().copy(),
        )

    def render(self, world: int = 0, scale: int = 4) -> np.ndarray:
        """RGB image [M*scale, M*scale, 3] (uint8, y up) of one world (``uav_torchrl.envs.raster``)."""
        uav, tgt = self.tracks(world)
        return render_world(self.world_maps(world), uav, tgt, float(self.config.fov_radius), scale)
