"""Drawing the worlds (obstacle and occlusion maps, free start positions) and scripting a start.

A mixin of :class:`uav_torchrl.envs.search_track_env.UAVSearchTrackEnv`: it reads and writes that env's tensors."""

from __future__ import annotations

import math

import torch
from tensordict import TensorDictBase

from .fov import COVERED as _COVERED
from .fov import OBSTACLE as _OBSTACLE
from .geometry import place_separated_centres, random_star_polygons, rasterise_polygons

_START_CANDIDATES = 16  # candidate start positions drawn per world and round
_PLACEMENT_ROUNDS = 20  # whole-layout redraws before a world is declared impossible


class WorldGeneration:
    """Drawing the worlds (obstacle and occlusion maps, free start positions) and scripting a start."""

    def _layout(self, k: int) -> tuple[torch.Tensor, torch.Tensor]:
        """Rasterised obstacle and occlusion grids [k, M, M] for ``k`` fresh worlds."""
        cfg, g, dev, m = self.config, self._generator, self.device, self._m
        r_lo, r_hi = cfg.obstacle_radius
        centres = torch.zeros((k, cfg.num_obstacles, 2), device=dev)
        todo = torch.arange(k, device=dev)
        for _ in range(_PLACEMENT_ROUNDS):
            c, failed = place_separated_centres(
                len(todo), cfg.num_obstacles, m, r_hi, cfg.obstacle_gap, cfg.placement_tries, g, dev
            )
            centres[todo] = c
            todo = todo[failed]
            if len(todo) == 0:
                break
        else:
            raise ValueError(
                f"env.num_obstacles={cfg.num_obstacles}: could not place the obstacles "
                f"(radius up to {r_hi}, gap {cfg.obstacle_gap}) in a {m} x {m} map after "
                f"{_PLACEMENT_ROUNDS} x {cfg.placement_tries} tries; lower num_obstacles, "
                "obstacle_radius or obstacle_gap, or raise size"
            )
        ang, rad = random_star_polygons(centres, (r_lo, r_hi), cfg.polygon_vertices, g)
        obstacle = rasterise_polygons(centres, ang, rad, m)
        o_lo, o_hi = cfg.occlusion_radius
        oc = torch.rand((k, cfg.num_occlusions, 2), generator=g, device=dev) * (m - 1)
        o_ang, o_rad = random_star_polygons(oc, (o_lo, o_hi), cfg.polygon_vertices, g)
        return obstacle, rasterise_polygons(oc, o_ang, o_rad, m)

    def _free_positions(self, idx: torch.Tensor, clearance: float, what: str) -> torch.Tensor:
        """Random continuous positions [len(idx), 2] at least ``clearance`` from obstacles/border."""
        cfg, g, dev, m = self.config, self._generator, self.device, self._m
        c = max(clearance, 0.5)
        rc = int(math.ceil(c)) + 1
        offs = torch.arange(-rc, rc + 1, device=dev)
        ox, oy = torch.meshgrid(offs, offs, indexing="ij")
        ox, oy = ox.reshape(-1), oy.reshape(-1)
        out = torch.zeros((len(idx), 2), device=dev)
        todo = torch.arange(len(idx), device=dev)
        for _ in range(_PLACEMENT_ROUNDS):
            k = len(todo)
            cand = torch.rand((k, _START_CANDIDATES, 2), generator=g, device=dev) * (m - 1)
            base = cand.floor().long()
            cx = base[..., 0:1] + ox
            cy = base[..., 1:2] + oy
            d2 = (cx - cand[..., 0:1]) ** 2 + (cy - cand[..., 1:2]) ** 2
            world = idx[todo].view(k, 1, 1)
            near = d2 <= c * c
            hit = (torch.take(self._cells, self._flat(world, cx, cy)) & _OBSTACLE).bool() & near
            # the cell containing the point itself must be free too (round = nearest cell centre)
            hit |= self._blocked(idx[todo].view(k, 1), cand)[..., None]
            ok = ~hit.any(dim=-1)
            first = ok.to(torch.int8).argmax(dim=1)
            good = ok.any(dim=1)
            out[todo[good]] = cand[torch.arange(k, device=dev), first][good]
            todo = todo[~good]
            if len(todo) == 0:
                return out
        key = "start_clearance" if what == "uav" else "num_obstacles"
        raise ValueError(
            f"env.{key}={getattr(cfg, key)!r}: no free start position for the {what} found after "
            f"{_PLACEMENT_ROUNDS * _START_CANDIDATES} candidates; the obstacles leave too little room"
        )

    def _new_worlds(self, idx: torch.Tensor) -> None:
        """Draw new maps, start states and sensing for the worlds ``idx`` (partial reset); with
        ``world_seeds``, world by world from each world's own generator."""
        if self._world_gens is None:
            self._new_worlds_drawn(idx)
            return
        try:
            for i in idx.tolist():
                self._generator = self._world_gens[i]
                self._new_worlds_drawn(torch.tensor([i], device=self.device))
        finally:
            self._generator = self._base_generator

    def _new_worlds_drawn(self, idx: torch.Tensor) -> None:
        cfg, g, dev, m, p, k = self.config, self._generator, self.device, self._m, self._p, len(idx)
        if self._bank is None:
            obstacle, occlusion = self._layout(k)
        else:  # env.map_bank: a map drawn at construction, chosen at random (rasterising is most of a reset)
            pick = torch.randint(len(self._bank[0]), (k,), generator=g, device=dev)
            obstacle, occlusion = self._bank[0][pick], self._bank[1][pick]
        cells = torch.full((k, self._side, self._side), _OBSTACLE | _COVERED, dtype=torch.uint8, device=dev)
        cells[:, p : p + m, p : p + m] = obstacle.to(torch.uint8) * (_OBSTACLE | _COVERED)
        self._cells[idx] = cells
        self._occlusion[idx] = False
        self._occlusion[idx, p : p + m, p : p + m] = occlusion
        self._explorable[idx] = (~obstacle).sum(dim=(1, 2)).float()
        self._info.reset(idx)

        st = {key: val.clone() for key, val in self._state.items()}  # emitted tensors are never mutated
        uav = self._free_positions(idx, cfg.start_clearance, "uav")
        tgt = self._free_positions(idx, 0.5, "target")
        st["uav_pos"][idx] = uav
        st["uav_theta"][idx] = (torch.rand(k, generator=g, device=dev) * 2 - 1) * math.pi
        st["uav_v"][idx] = cfg.uav_speed
        st["tgt_pos"][idx] = tgt
        st["tgt_theta"][idx] = (torch.rand(k, generator=g, device=dev) * 2 - 1) * math.pi
        st["tgt_v"][idx] = cfg.target_speed
        st["tgt_ctrl"][idx] = torch.randint(len(self._controls), (k,), generator=g, device=dev)
        st["step"][idx] = 0
        st["history"][idx] = uav[:, None, :].expand(k, cfg.history_length, 2)
        st["entropy"][idx] = self._info.entropy()[idx]
        self._uav_track[idx] = uav[:, None, :]
        self._target_track[idx] = tgt[:, None, :]
        self._covered_count[idx] = 0.0
        sense = self._sense(st, idx, update_density=False)
        st["visible"][idx] = sense["target_visible"].squeeze(-1)
        st["unseen"][idx] = self._unseen_at_reset(st["visible"][idx])
        self._state = st
        if self._last is None:  # construction: allocate, then fill world by world or all at once
            self._last = {
                k: torch.zeros((self.num_envs, *v.shape[1:]), dtype=v.dtype, device=v.device) for k, v in sense.items()
            }
        else:
            self._last = {key: val.clone() for key, val in self._last.items()}
        for key, val in sense.items():
            self._last[key][idx] = val

    def place(
        self,
        uav_position: torch.Tensor | None = None,
        uav_heading: torch.Tensor | None = None,
        target_position: torch.Tensor | None = None,
        target_heading: torch.Tensor | None = None,
        obstacle: torch.Tensor | None = None,
        occlusion: torch.Tensor | None = None,
    ) -> TensorDictBase:
        """Script the start of the current episode in every world (for tests and scripted experiments).

        Call right after ``reset()``. Positions are [n, 2], headings [n], maps bool [n, M, M] indexed
        [x, y]; ``None`` keeps the drawn value. History, tracks, coverage and density restart from the
        placed state; returns the observation TensorDict, like ``reset()``.
        """
        n, m, p, dev = self.num_envs, self._m, self._p, self.device
        all_idx = torch.arange(n, device=dev)
        if obstacle is not None:
            obstacle = obstacle.to(dev, torch.bool)
            self._cells[:, p : p + m, p : p + m] = obstacle.to(torch.uint8) * _OBSTACLE
            self._explorable = (~obstacle).sum(dim=(1, 2)).float()
        if occlusion is not None:
            self._occlusion[:, p : p + m, p : p + m] = occlusion.to(dev, torch.bool)
        st = {key: val.clone() for key, val in self._state.items()}
        for key, val in (
            ("uav_pos", uav_position),
            ("uav_theta", uav_heading),
            ("tgt_pos", target_position),
            ("tgt_theta", target_heading),
        ):
            if val is not None:
                st[key] = torch.as_tensor(val, dtype=torch.float32, device=dev).reshape(st[key].shape).clone()
        st["step"] = torch.zeros_like(st["step"])
        st["history"] = st["uav_pos"][:, None, :].expand_as(st["history"]).clone()
        self._cells.copy_((self._cells & _OBSTACLE) * (_OBSTACLE | _COVERED))
        self._covered_count.zero_()
        self._info.reset(all_idx)
        st["entropy"] = self._info.entropy().clone()
        self._uav_track[:] = st["uav_pos"][:, None, :]
        self._target_track[:] = st["tgt_pos"][:, None, :]
        self._last = self._sense(st, all_idx, update_density=False)
        st["visible"] = self._last["target_visible"].squeeze(1)
        st["unseen"] = self._unseen_at_reset(st["visible"])
        self._state = st
        self._sweep_restart(all_idx)
        false = torch.zeros((n, 1), dtype=torch.bool, device=dev)
        return self._output(self._state, self._last, None, false, false.clone())
