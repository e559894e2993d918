"""Batched UAV target search-and-tracking environment (Feng et al. 2025, Sec 2 and 3.2-3.4).

All ``num_envs`` worlds live in stacked tensors and step in one tensor operation. Grids are stored
padded by ``config.pad`` cells (out-of-map cells count as obstacles), so every FOV window is read and
written through flat indices with no bounds checks, and a step costs O(num_envs * R^2), not O(M^2).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from .config import EnvConfig
from .entropy import InformationDensityMap
from .fov import COVERED as _COVERED
from .fov import OBSTACLE as _OBSTACLE
from .fov import FovKernel
from .geometry import place_separated_centres, random_star_polygons, rasterise_polygons, wrap_angle
from .raster import render_world
from .sweep import CoverageSweep

#: coverage (k5) and sweep (k6): beyond the paper (0 in it)
REWARD_TERMS = ("search", "tracking", "loss", "collision", "coverage", "sweep")
PRIVILEGED_EXTRA = 7  # privileged_obs entries before the density blocks: target offset (2), pose (4), time (1)
_START_CANDIDATES = 16  # candidate start positions drawn per world and round
_PLACEMENT_ROUNDS = 20  # whole-layout redraws before a world is declared impossible


def _vo_offsets(count: int = 24) -> torch.Tensor:
    """Heading changes tried by the target's obstacle avoidance, smallest first: 0, +d, -d, 2d, ..."""
    d = 2 * math.pi / count
    offs = [0.0]
    for k in range(1, count // 2):
        offs += [k * d, -k * d]
    offs.append(math.pi)
    return torch.tensor(offs)


class UAVSearchTrackEnv(EnvBase):
    """``num_envs`` independent worlds of the paper's search-and-track task as one TorchRL env.

    Observation pieces (all [num_envs, ...]):
      * ``target_obs`` (rho_g, phi_g): noisy range and bearing (relative to the UAV heading) of the
        target, when ``target_visible``; otherwise the sentinel (R, 0).
      * ``obstacle_obs`` (rho_o, phi_o): noisy range and bearing of the nearest obstacle cell within R
        (cells outside the map count as obstacles: leaving the map is a collision), when
        ``obstacle_visible``; otherwise the sentinel (R, 0).
      * ``observation``: [rho_g, phi_g, rho_o, phi_o, target_visible, obstacle_visible] (float32).
      * ``uav_history`` [H, 2]: the last H UAV positions, oldest first; before the episode start the
        start position is repeated.
      * ground truth for evaluation: ``uav_position``, ``uav_heading``, ``uav_speed``,
        ``target_position``, ``entropy`` (H_t), ``coverage``, ``step_count`` and
        ``reward_terms`` (search, tracking, loss, collision).
      * ``target_unseen_steps``: steps since the target was last in view (0 while it is; max_steps + 1
        before the first sighting of the episode), for ``state.flag_hold``.
    """

    batch_locked = True

    def __init__(
        self,
        config: EnvConfig | Mapping[str, Any] | None = None,
        num_envs: int = 1,
        device: str | torch.device = "cpu",
        seed: int | None = None,
        world_seeds: Sequence[int] | None = None,
        **overrides: Any,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs={num_envs!r}: must be a positive integer")
        self.config = cfg = EnvConfig.from_any(config, **overrides)
        super().__init__(device=device, batch_size=torch.Size([num_envs]))
        self.num_envs = n = num_envs
        dev = self.device
        self._generator = torch.Generator(device=dev)
        if seed is None:
            seed = int(torch.empty((), dtype=torch.int64).random_().item())
        self._generator.manual_seed(int(seed) % (2**63))
        self._base_generator = self._generator
        self.rng_before_reset = self._generator.get_state()  # updated by every reset that draws worlds
        # one generator per world (evaluation suites): world i's map, start and every later draw depend on
        # world_seeds[i] alone, not on which or how many worlds are stepped beside it
        self._world_gens: list[torch.Generator] | None = None
        if world_seeds is not None:
            seeds = list(world_seeds)
            if len(seeds) != n or not all(isinstance(x, int) and not isinstance(x, bool) for x in seeds):
                raise ValueError(f"world_seeds: expected {n} integers (one per world), got {seeds!r}")
            self._world_gens = [torch.Generator(device=dev).manual_seed(x % (2**63)) for x in seeds]
            if cfg.map_bank:
                raise ValueError(
                    f"env.map_bank={cfg.map_bank}: not with world_seeds (each suite world draws its map from its seed)"
                )

        m, p = cfg.size, cfg.pad
        self._m, self._p, self._side = m, p, m + 2 * p
        self._r2 = float(cfg.fov_radius) ** 2
        # FOV window: cells round(x) - h .. round(x) + h per axis, h = floor(R + 1/2), cover every cell
        # c with |c - x| <= R (|x - round(x)| <= 1/2)
        self._rc = rc = int(math.floor(cfg.fov_radius + 0.5))
        self._win = torch.arange(-rc, rc + 1, device=dev)
        self._win_f = self._win.float()
        self._win_flat = (self._win[:, None] * self._side + self._win[None, :]).reshape(1, -1)
        self._kernel = FovKernel(compile=cfg.compile_fov)
        self._worlds = torch.arange(n, device=dev)
        self._vo = _vo_offsets().to(dev)
        n_look = max(1, int(math.ceil(cfg.target_lookahead)))
        self._look = torch.linspace(cfg.target_lookahead / n_look, cfg.target_lookahead, n_look, device=dev)
        self._controls = torch.tensor(cfg.target_controls, dtype=torch.float32, device=dev)
        self._uav_sub = self._fractions(cfg.max_uav_speed * cfg.dt)
        self._shield_rates = torch.linspace(-cfg.omega_max, cfg.omega_max, cfg.shield_rates, device=dev)[None, :]
        self._tgt_sub = self._fractions(max(2 * cfg.target_speed, 1e-6) * cfg.dt)

        side = self._side
        # per cell: _OBSTACLE (padding included: leaving the map is a collision) and _COVERED (ever in
        # the FOV; set from the start on obstacle and padding cells so they never count as coverage)
        self._cells = torch.full((n, side, side), _OBSTACLE | _COVERED, dtype=torch.uint8, device=dev)
        self._occlusion = torch.zeros((n, side, side), dtype=torch.bool, device=dev)
        self._explorable = torch.ones(n, device=dev)
        self._covered_count = torch.zeros(n, device=dev)
        self._info = InformationDensityMap(n, m, p, cfg.alpha, dev)
        t1 = cfg.max_steps + 1
        self._uav_track = torch.zeros((n, t1, 2), device=dev)
        self._target_track = torch.zeros((n, t1, 2), device=dev)
        z2, z1 = torch.zeros((n, 2), device=dev), torch.zeros(n, device=dev)
        self._state: dict[str, torch.Tensor] = {
            "uav_pos": z2,
            "uav_theta": z1,
            "uav_v": z1,
            "tgt_pos": z2,
            "tgt_theta": z1,
            "tgt_v": z1,
            "tgt_ctrl": torch.zeros(n, dtype=torch.long, device=dev),
            "step": torch.zeros(n, dtype=torch.long, device=dev),
            "visible": torch.zeros(n, dtype=torch.bool, device=dev),
            "unseen": torch.zeros(n, dtype=torch.long, device=dev),
            "history": torch.zeros((n, cfg.history_length, 2), device=dev),
            "entropy": torch.zeros(n, dtype=torch.float64, device=dev),
            "sweep_wp": torch.zeros(n, dtype=torch.long, device=dev),  # the sweep cue's cursor (env.sweep_cue)
            "sweep_deadline": torch.zeros(n, dtype=torch.long, device=dev),
        }
        self._last: dict[str, torch.Tensor] | None = None
        self._sweep = CoverageSweep(cfg, cfg.sweep_regions, device=dev) if cfg.sweep_cue else None
        self._lane_cells = None  # env.sweep_skip_covered: the cells sampled along each waypoint's two lanes
        if self._sweep is not None and cfg.sweep_skip_covered > 0:
            self._lane_cells = self._sweep.lane_points().round().long().clamp(0, m - 1)
        self._block_pool, self._block_centre = self._search_blocks(m, cfg.search_block, dev)
        b = cfg.privileged_blocks  # B x B blocks of about M / B cells (the last may be shorter)
        self._priv_pool = self._search_blocks(m, math.ceil(m / b), dev)[0] if b > 0 else None
        self._make_specs()
        # Lay out every world now: impossible obstacle settings fail here, at construction (the bank first).
        self._bank = self._layout(cfg.map_bank) if cfg.map_bank else None
        self._new_worlds(torch.arange(n, device=dev))

    # ------------------------------------------------------------------ specs
    def _make_specs(self) -> None:
        cfg, n, dev = self.config, self.num_envs, self.device
        shape = (n,)

        def flag() -> Categorical:
            return Categorical(2, shape=(*shape, 1), dtype=torch.bool, device=dev)

        def real(*s: int, dtype: torch.dtype = torch.float32) -> Unbounded:
            return Unbounded(shape=(*shape, *s), dtype=dtype, device=dev)

        self.observation_spec = Composite(
            observation=real(6),
            target_obs=real(2),
            obstacle_obs=real(2),
            target_visible=flag(),
            obstacle_visible=flag(),
            uav_position=real(2),
            uav_heading=real(1),
            uav_speed=real(1),
            target_position=real(2),
            uav_history=real(cfg.history_length, 2),
            entropy=real(1, dtype=torch.float64),
            coverage=real(1),
            step_count=real(1, dtype=torch.int64),
            target_unseen_steps=real(1, dtype=torch.int64),
            reward_terms=Composite({k: real(1) for k in REWARD_TERMS}, shape=shape, device=dev),
            shape=shape,
            device=dev,
        )
        if cfg.search_block > 0 or cfg.sweep_cue:
            self.observation_spec["search_obs"] = real(1)
        if cfg.density_patch > 0:
            self.observation_spec["density_obs"] = real(cfg.density_cells)
        if cfg.privileged_blocks > 0:
            blocks = len(self._priv_pool) ** 2 * (2 if cfg.privileged_coverage else 1)
            self.observation_spec["privileged_obs"] = real(PRIVILEGED_EXTRA + blocks)
        if cfg.action_accel:
            low = torch.tensor([-cfg.omega_max, -cfg.accel_max], device=dev).expand(n, 2)
        else:
            low = torch.tensor([-cfg.omega_max], device=dev).expand(n, 1)
        self.action_spec = Bounded(low=low, high=-low, shape=low.shape, device=dev)
        self.reward_spec = Unbounded(shape=(n, 1), device=dev)
        self.full_done_spec = Composite(done=flag(), terminated=flag(), truncated=flag(), shape=shape, device=dev)

    @property
    def _never_seen(self) -> int:
        """``target_unseen_steps`` of a world that has not seen its target this episode (max_steps + 1)."""
        return self.config.max_steps + 1

    def _unseen_at_reset(self, visible: torch.Tensor) -> torch.Tensor:
        """``target_unseen_steps`` at the start of an episode: 0 if the target is in view, else never seen."""
        return torch.where(visible, 0, self._never_seen)

    # ------------------------------------------------------------------ seeding
    def _set_seed(self, seed: int | None) -> None:
        if seed is None:
            seed = int(torch.empty((), dtype=torch.int64).random_().item())
        self._generator.manual_seed(int(seed) % (2**63))
        if getattr(self, "_bank", None) is not None:  # the bank, too, follows the seed
            self._bank = self._layout(self.config.map_bank)

    def reseed_worlds(self, seeds: Sequence[int]) -> None:
        """Restart each world's own generator from ``seeds[i]`` mid-episode (common random numbers from here
        on for worlds given one seed, fresh ones for worlds given another; the action-gradient check's
        repetitions). Only for an env built with ``world_seeds``."""
        if self._world_gens is None:
            raise ValueError("reseed_worlds: the env has no per-world generators (build it with world_seeds)")
        seeds = list(seeds)
        if len(seeds) != self.num_envs or not all(isinstance(x, int) and not isinstance(x, bool) for x in seeds):
            raise ValueError(f"seeds: expected {self.num_envs} integers (one per world), got {seeds!r}")
        for g, x in zip(self._world_gens, seeds, strict=True):
            g.manual_seed(x % (2**63))

    # ------------------------------------------------------------------ random draws
    def _draw(self, fn: Any, shape: tuple[int, ...], worlds: torch.Tensor | None) -> torch.Tensor:
        """``fn(shape, generator)`` for the worlds ``worlds`` (None: all), from the shared generator, or
        world by world from their own generators when the env has ``world_seeds``."""
        if self._world_gens is None:
            return fn(shape, self._generator)
        gens = self._world_gens if worlds is None else [self._world_gens[i] for i in worlds.tolist()]
        return torch.cat([fn((1, *shape[1:]), g) for g in gens])

    def _uniform(self, shape: tuple[int, ...], worlds: torch.Tensor | None = None) -> torch.Tensor:
        return self._draw(lambda sh, g: torch.rand(sh, generator=g, device=self.device), shape, worlds)

    def _normal(self, shape: tuple[int, ...], worlds: torch.Tensor | None = None) -> torch.Tensor:
        return self._draw(lambda sh, g: torch.randn(sh, generator=g, device=self.device), shape, worlds)

    def _integers(self, low: int, high: int, shape: tuple[int, ...]) -> torch.Tensor:
        return self._draw(lambda sh, g: torch.randint(low, high, sh, generator=g, device=self.device), shape, None)

    # ------------------------------------------------------------------ helpers
    def _checked_action(self, action: Any) -> torch.Tensor:
        """The action [num_envs, action_dim] on the env's device; one ValueError naming ``action`` if it has
        another shape, is not float32 (the spec's dtype: float64 is refused, not cast) or is not finite.
        Finite out-of-range values are clipped to the bounds (omega_max, accel_max), as the dynamics of
        Sec 2.1 are defined there."""
        width = 2 if self.config.action_accel else 1
        if not isinstance(action, torch.Tensor):
            raise ValueError(f"action={action!r}: expected a tensor of shape [{self.num_envs}, {width}]")
        if tuple(action.shape) != (self.num_envs, width):
            raise ValueError(f"action: shape {tuple(action.shape)}, expected [{self.num_envs}, {width}]")
        if action.dtype != torch.float32:  # the action spec's dtype; a silent cast would hide a caller's bug
            raise ValueError(
                f"action: dtype {action.dtype}, expected torch.float32 (the action spec; cast with .float())"
            )
        action = action.detach().to(self.device)
        bad = ~torch.isfinite(action)
        if bool(bad.any()):
            world = int(bad.any(dim=1).nonzero()[0, 0])
            raise ValueError(f"action: non-finite value {action[world].tolist()} in world {world}")
        return action

    @staticmethod
    def _search_blocks(m: int, block: int, dev: torch.device) -> tuple[torch.Tensor, torch.Tensor]:
        """Averaging matrix [B, M] of the blocks of ``block`` cells along one axis (the last may be
        shorter) and the blocks' centre coordinates [B]; empty when the search cue is off."""
        if block <= 0:
            return torch.zeros((0, m), dtype=torch.float64, device=dev), torch.zeros(0, device=dev)
        ids = torch.arange(m, device=dev) // block
        pool = (ids[None, :] == torch.arange(int(ids[-1]) + 1, device=dev)[:, None]).double()
        pool = pool / pool.sum(dim=1, keepdim=True)
        return pool, pool.float() @ torch.arange(m, device=dev, dtype=torch.float32)

    @staticmethod
    def _pool_blocks(pool: torch.Tensor, grid: torch.Tensor) -> torch.Tensor:
        """Block means [n, B, B] of a per-world grid [n, M, M] under the averaging matrix ``pool`` [B, M]."""
        return torch.einsum("ax,nxy,by->nab", pool, grid, pool)

    def _interior(self) -> torch.Tensor:
        """The map's M x M cell flags [n, M, M] without the padding border (a view of ``_cells``)."""
        p, m = self._p, self._m
        return self._cells[:, p : p + m, p : p + m]

    def _search_bearing(self, pos: torch.Tensor, theta: torch.Tensor) -> torch.Tensor:
        """phi_s [n, 1] (beyond the paper): bearing, relative to the heading, to the centre of the block
        minimising mean(Phi) * A + w * distance / M over its obstacle-free cells, i.e. the least recently
        seen reachable area nearby (Phi is high where the FOV has recently been, Sec 3.2); with
        ``search_score=unseen`` the mean of the seen-ever flags replaces mean(Phi) * A: the nearest block
        with ground never seen, where the coverage reward r5 is still to earn."""
        cfg, pool, c = self.config, self._block_pool, self._block_centre
        cells = self._interior()
        free = ((cells & _OBSTACLE) == 0).double()  # obstacle cells are never reached
        share = self._pool_blocks(pool, free)
        by_seen = cfg.search_score == "unseen"  # score a block by its seen-ever share (low where ground is new)
        score = ((cells & _COVERED) != 0).double() if by_seen else self._info.density()
        mean = self._pool_blocks(pool, score * free)
        blocks = torch.where(share > 0, mean / share.clamp(min=1e-12), math.inf).float()
        if not by_seen:
            blocks = blocks * self._info.area
        dx = c[None, :, None] - pos[:, 0, None, None]  # [n, B, 1]
        dy = c[None, None, :] - pos[:, 1, None, None]  # [n, 1, B]
        dist = (dx * dx + dy * dy).sqrt()  # [n, B, B]
        best = (blocks + cfg.search_distance_weight * dist / self._m).flatten(1).argmin(dim=1)
        b = len(c)
        # aim at the block's centre kept R inside the border: the FOV still sees the edge, the UAV stays off it
        lo, hi = float(cfg.fov_radius), float(self._m - 1 - cfg.fov_radius)
        gx, gy = c[best // b].clamp(lo, hi) - pos[:, 0], c[best % b].clamp(lo, hi) - pos[:, 1]
        return wrap_angle(torch.atan2(gy, gx) - theta)[:, None]

    def _fractions(self, distance: float) -> torch.Tensor:
        k = max(1, int(math.ceil(distance / 0.5)))
        return torch.arange(1, k + 1, device=self.device, dtype=torch.float32) / k

    def _flat(self, world: torch.Tensor, x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        """Flat index into a padded [n, side, side] grid of map cell (x, y) in ``world``."""
        s = self._side
        xi = (x + self._p).clamp(0, s - 1)
        yi = (y + self._p).clamp(0, s - 1)
        return world * (s * s) + xi * s + yi

    def _blocked(self, world: torch.Tensor, pts: torch.Tensor) -> torch.Tensor:
        """Whether continuous points [n, ..., 2] of worlds ``world`` (broadcastable) fall in an obstacle
        or off the map (a point lies in the cell it rounds to)."""
        cells = pts.round().long()
        return (torch.take(self._cells, self._flat(world, cells[..., 0], cells[..., 1])) & _OBSTACLE).bool()

    def _path_blocked(
        self, world: torch.Tensor, start: torch.Tensor, end: torch.Tensor, fr: torch.Tensor
    ) -> torch.Tensor:
        """Whether the straight moves start -> end [n, ..., 2] of worlds ``world`` [n] cross an obstacle at any
        fraction ``fr``."""
        pts = start[..., None, :] + fr[:, None] * (end - start)[..., None, :]  # [n, ..., S, 2]
        return self._blocked(world.view(-1, *([1] * (pts.dim() - 2))), pts).any(dim=-1)

    # ------------------------------------------------------------------ world generation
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

    # ------------------------------------------------------------------ sensing
    def _sense(
        self, st: dict[str, torch.Tensor], idx: torch.Tensor | None, update_density: bool
    ) -> dict[str, torch.Tensor]:
        """FOV window of the worlds ``idx`` (None: all): observations, coverage and, when
        ``update_density``, the density update of Sec 3.2 (which needs all worlds)."""
        cfg, dev = self.config, self.device
        if idx is None:
            world = torch.arange(self.num_envs, device=dev)[:, None]
            pos, theta, tgt = st["uav_pos"], st["uav_theta"], st["tgt_pos"]
        else:
            world = idx[:, None]
            pos, theta, tgt = st["uav_pos"][idx], st["uav_theta"][idx], st["tgt_pos"][idx]
        n, m, p, rc = len(world), self._m, self._p, self._rc
        # window origin, kept inside the padded grid (only a world stepped on after its end needs it)
        base = pos.round().clamp(rc - p, m + p - rc - 1)
        bl = base.long()
        dx = base[:, 0:1] + self._win_f - pos[:, 0:1]  # [n, K1]: cell x minus UAV x
        dy = base[:, 1:2] + self._win_f - pos[:, 1:2]
        cx, cy = bl[:, 0:1] + self._win, bl[:, 1:2] + self._win
        in_map = (((cx >= 0) & (cx < m))[:, :, None] & ((cy >= 0) & (cy < m))[:, None, :]).reshape(n, -1)
        side = self._side
        flat = (world.squeeze(1) * side * side + (bl[:, 0] + p) * side + (bl[:, 1] + p))[:, None] + self._win_flat
        out: dict[str, torch.Tensor] = {}
        info = self._info
        coef = torch.zeros(n, dtype=torch.float64, device=dev)
        if update_density and info.alpha >= 1.0:
            d2 = ((dx * dx)[:, :, None] + (dy * dy)[:, None, :]).reshape(n, -1)
            out["entropy"] = info.replace(flat, (d2 <= self._r2) & in_map)
        elif update_density:
            coef = info.decay()
        s1, s2, fresh, best_d2, best, pull = self._kernel(
            info.q.view(-1),
            self._cells.view(-1),
            flat,
            dx,
            dy,
            in_map,
            coef,
            self._r2,
            update_density and info.alpha < 1.0,
            cfg.obstacle_bearing_power,
        )
        if update_density and info.alpha < 1.0:
            out["entropy"] = info.apply(s1, s2)
        self._covered_count[world.squeeze(1)] += fresh.float()

        # nearest obstacle cell within R (off-map cells are obstacles); beyond the paper, p > 0: its bearing is
        # that of the d^-p weighted mean offset of all obstacle cells within R (the kernel's ``pull``)
        ovis = torch.isfinite(best_d2)
        if cfg.obstacle_bearing_power > 0:
            ox, oy = pull[:, 0], pull[:, 1]
        else:
            k1 = self._win.numel()
            ox = dx.gather(1, (best // k1)[:, None]).squeeze(1)
            oy = dy.gather(1, (best % k1)[:, None]).squeeze(1)

        # target: inside the FOV disc and not in an occlusion zone
        rel = tgt - pos
        tgt_d2 = (rel * rel).sum(dim=1)
        tcell = tgt.round().long()
        occluded = self._occlusion.view(-1)[self._flat(world.squeeze(1), tcell[:, 0], tcell[:, 1])]
        tvis = (tgt_d2 <= self._r2) & ~occluded

        noise = self._normal((n, 4), None if idx is None else idx)
        r = float(cfg.fov_radius)
        rho_g = (tgt_d2.sqrt() + cfg.sigma_g * noise[:, 0]).clamp(min=0.0)
        phi_g = wrap_angle(torch.atan2(rel[:, 1], rel[:, 0]) - theta + cfg.sigma_g * noise[:, 1])
        rho_o = (torch.where(ovis, best_d2, 0.0).sqrt() + cfg.sigma_o * noise[:, 2]).clamp(min=0.0)
        phi_o = wrap_angle(torch.atan2(oy, ox) - theta + cfg.sigma_o * noise[:, 3])
        sentinel = torch.tensor([r, 0.0], device=dev)
        out["target_obs"] = torch.where(tvis[:, None], torch.stack((rho_g, phi_g), 1), sentinel)
        out["obstacle_obs"] = torch.where(ovis[:, None], torch.stack((rho_o, phi_o), 1), sentinel)
        out["target_visible"] = tvis[:, None]
        out["obstacle_visible"] = ovis[:, None]
        return out

    # ------------------------------------------------------------------ TorchRL API
    def _output(
        self,
        st: dict[str, torch.Tensor],
        sense: dict[str, torch.Tensor],
        terms: dict[str, torch.Tensor] | None,
        terminated: torch.Tensor,
        truncated: torch.Tensor,
    ) -> TensorDict:
        n, dev = self.num_envs, self.device
        tv, ov = sense["target_visible"], sense["obstacle_visible"]
        obs = torch.cat((sense["target_obs"], sense["obstacle_obs"], tv.float(), ov.float()), dim=1)
        if terms is None:
            terms = {k: torch.zeros((n, 1), device=dev) for k in REWARD_TERMS}
        td = TensorDict(
            {
                "observation": obs,
                "target_obs": sense["target_obs"],
                "obstacle_obs": sense["obstacle_obs"],
                "target_visible": tv,
                "obstacle_visible": ov,
                "uav_position": st["uav_pos"],
                "uav_heading": st["uav_theta"][:, None],
                "uav_speed": st["uav_v"][:, None],
                "target_position": st["tgt_pos"],
                "uav_history": st["history"],
                "entropy": st["entropy"][:, None],
                "coverage": (self._covered_count / self._explorable.clamp(min=1))[:, None],
                "step_count": st["step"][:, None],
                "target_unseen_steps": st["unseen"][:, None],
                "reward_terms": TensorDict(terms, batch_size=[n]),
                "terminated": terminated,
                "truncated": truncated,
                "done": terminated | truncated,
            },
            batch_size=[n],
            device=dev,
        )
        if self.config.search_block > 0:
            td.set("search_obs", self._search_bearing(st["uav_pos"], st["uav_theta"]))
        if self._sweep is not None:
            cue = self._sweep.bearing(st["sweep_wp"], st["uav_pos"], st["uav_theta"])[:, None]
            td.set("search_obs", cue * self._sweep_speaks(st)[:, None].to(cue.dtype))
        if self.config.density_patch > 0:
            td.set("density_obs", self._density_patch(st["uav_pos"], st["uav_theta"]))
        if self._priv_pool is not None:
            td.set("privileged_obs", self._privileged(st))
        return td

    def _sweep_speaks(self, st: dict[str, torch.Tensor]) -> torch.Tensor:
        """[n] bool: where the sweep cue is not silenced by ``sweep_until`` (the target was seen this episode)
        or ``sweep_from_step`` (before step T)."""
        speaks = torch.ones_like(st["step"], dtype=torch.bool)
        if self.config.sweep_until == "first_sighting":
            speaks = speaks & (st["unseen"] >= self._never_seen)
        if self.config.sweep_from_step > 0:
            speaks = speaks & (st["step"] >= self.config.sweep_from_step)
        return speaks

    def _sweep_reward(self, old: dict[str, torch.Tensor], pos: torch.Tensor) -> torch.Tensor:
        """r6 (beyond the paper): k6 per step of full-speed approach to the waypoint the previous observation's cue
        pointed at, where that cue spoke and the target was out of view (the state gates phi_s there); with k6 = 0
        (the paper) nothing is computed."""
        if self.config.k6 == 0:
            return torch.zeros(pos.shape[0], device=pos.device)
        assert self._sweep is not None  # validated: k6 > 0 needs env.sweep_cue
        wp = self._sweep.waypoints[old["sweep_wp"]]
        approach = (old["uav_pos"] - wp).norm(dim=1) - (pos - wp).norm(dim=1)
        paid = self._sweep_speaks(old) & ~old["visible"]
        return self.config.k6 * torch.where(paid, approach / (self.config.uav_speed * self.config.dt), 0.0)

    def _density_patch(self, pos: torch.Tensor, theta: torch.Tensor) -> torch.Tensor:
        """density_obs [n, K^2] (beyond the paper): Phi * A / (1 + Phi * A) at the cells nearest a K x K grid of
        points in the UAV's body frame (rows: ahead from -span R to +span R; columns: left to right), 1 outside
        the map. Phi * A is 1 where Phi is uniform and large where the FOV has just been (Sec 3.2), so the patch
        says which way the FOV would sweep cells not seen for long: what the search reward's action slope
        depends on and the paper's state leaves out."""
        cfg, m = self.config, self._m
        k, reach = cfg.density_patch, float(cfg.density_patch_span * cfg.fov_radius)
        off = torch.linspace(reach, -reach, k, device=pos.device) if k > 1 else torch.zeros(1, device=pos.device)
        ahead, left = (x.flatten() for x in torch.meshgrid(off, off, indexing="ij"))
        c, s = torch.cos(theta)[:, None], torch.sin(theta)[:, None]
        x = pos[:, 0, None] + ahead * c - left * s
        y = pos[:, 1, None] + ahead * s + left * c
        inside = (x >= 0) & (x <= m - 1) & (y >= 0) & (y <= m - 1)
        xi, yi = x.round().clamp(0, m - 1).long(), y.round().clamp(0, m - 1).long()
        worlds = torch.arange(len(theta), device=pos.device)[:, None]
        info = self._info  # only the K^2 cells: Phi = scale * q (the full map would be O(M^2) per step)
        v = (info.scale[:, None] * info.inner()[worlds, xi, yi] * info.area).float()
        patch = torch.where(inside, v / (1 + v), torch.ones_like(v))
        if not cfg.coverage_patch:
            return patch
        # session 22: 1 where the cell has ever been in the FOV (or is an obstacle / off the map), else 0
        seen = (torch.take(self._cells, self._flat(worlds, xi, yi)) & _COVERED) != 0
        return torch.cat((patch, torch.where(inside, seen.float(), torch.ones_like(v))), dim=1)

    def _privileged(self, st: dict[str, torch.Tensor]) -> torch.Tensor:
        """privileged_obs [n, 7 + B^2 (+ B^2)] (beyond the paper, for an asymmetric critic): the true target's
        offset in the UAV's heading frame / (M / 4), the UAV position / M, cos and sin of its heading, the
        elapsed share of the episode t / T, and the B x B block means of the density Phi times the map area (1
        where Phi is uniform; Sec 3.2), everything the reward depends on that the actor's state leaves out;
        with ``privileged_coverage`` then each block's share of never-seen cells (where r5 is still to earn)."""
        m, pool = self._m, self._priv_pool
        theta = st["uav_theta"]
        c, s = torch.cos(theta), torch.sin(theta)
        d = st["tgt_pos"] - st["uav_pos"]
        body = torch.stack((c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]), dim=1) / (m / 4)
        blocks = self._pool_blocks(pool, self._info.density()).flatten(1) * self._info.area
        t = (st["step"].float() / self.config.max_steps)[:, None]
        pose = torch.cat((st["uav_pos"] / m, c[:, None], s[:, None], t), dim=1)
        out = [body, pose, blocks.float()]
        if self.config.privileged_coverage:  # obstacle cells carry the covered bit, so they count as seen
            unseen = ((self._interior() & _COVERED) == 0).double()
            out.append(self._pool_blocks(pool, unseen).flatten(1).float())
        return torch.cat(out, dim=1)

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs: Any) -> TensorDictBase:
        n, dev = self.num_envs, self.device
        mask = None if tensordict is None else tensordict.get("_reset", None)
        if mask is None:
            idx = torch.arange(n, device=dev)
        else:
            idx = mask.reshape(n, -1).any(dim=1).nonzero().squeeze(1)
        if len(idx):
            self.rng_before_reset = self._generator.get_state()  # training checkpoints replay this reset
            self._new_worlds(idx)
            self._sweep_restart(idx)
        false = torch.zeros((n, 1), dtype=torch.bool, device=dev)
        assert self._last is not None
        return self._output(self._state, self._last, None, false, false.clone())

    def _sweep_restart(self, idx: torch.Tensor) -> None:
        """env.sweep_cue: the worlds ``idx`` start their sweep at the nearest waypoint (as the coverage planner
        does at step 0), and take the cursor step of their first observation."""
        if self._sweep is None:
            return
        assert self._last is not None
        st, last = dict(self._state), self._last
        wp, dl = st["sweep_wp"].clone(), st["sweep_deadline"].clone()
        wp[idx], dl[idx] = self._sweep_begin(st["uav_pos"][idx], idx)
        new_wp, new_dl = self._sweep_step(st, last, wp, dl)
        sel = torch.zeros_like(wp, dtype=torch.bool)
        sel[idx] = True
        st["sweep_wp"], st["sweep_deadline"] = torch.where(sel, new_wp, wp), torch.where(sel, new_dl, dl)
        self._state = st

    def _sweep_step(
        self, st: dict[str, torch.Tensor], sense: dict[str, torch.Tensor], wp: torch.Tensor, dl: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """The sweep cursor after observing ``sense`` (the coverage planner's rules, uav_torchrl.envs.sweep);
        with ``sweep_from_step`` = T it starts afresh at step T, with ``sweep_skip_covered`` it passes over
        waypoints whose two lanes have been seen (beyond the paper, session 22)."""
        assert self._sweep is not None
        pos = st["uav_pos"]
        wp, dl = self._sweep.step(
            wp,
            dl,
            pos,
            st["uav_theta"],
            sense["obstacle_obs"],
            sense["obstacle_visible"][:, 0],
            sense["target_visible"][:, 0],
        )
        if self.config.sweep_from_step > 0:
            again = st["step"] == self.config.sweep_from_step
            if again.any():
                wp0, dl0 = self._sweep_begin(pos, self._worlds)
                wp, dl = torch.where(again, wp0, wp), torch.where(again, dl0, dl)
        if self._lane_cells is not None:
            new = CoverageSweep.skip_covered(wp, self._lanes_covered())
            dl = torch.where(new != wp, self._sweep.deadline(pos, new), dl)
            wp = new
        return wp, dl

    def _sweep_begin(self, pos: torch.Tensor, idx: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(waypoint, deadline) of a sweep starting at ``pos`` in the worlds ``idx``: the nearest waypoint, with
        ``sweep_skip_covered`` the nearest one whose lanes are not both seen."""
        assert self._sweep is not None
        if self._lane_cells is None:
            return self._sweep.start(pos)
        wp = self._sweep.start_uncovered(pos, self._lanes_covered()[idx])
        return wp, self._sweep.deadline(pos, wp)

    def _lanes_covered(self) -> torch.Tensor:
        """[n, K]: whether both lanes of each sweep waypoint have at least ``sweep_skip_covered`` of their
        sample cells covered (ever in the FOV; obstacle cells count as covered)."""
        assert self._lane_cells is not None
        lc, n = self._lane_cells, self._cells.shape[0]
        flat = self._flat(self._worlds.view(n, 1, 1, 1), lc[None, ..., 0], lc[None, ..., 1])  # [n, K, 2, S]
        share = ((torch.take(self._cells, flat) & _COVERED) != 0).float().mean(dim=3)
        return (share >= self.config.sweep_skip_covered).all(dim=2)

    def shielded_rate(
        self, pos: torch.Tensor, theta: torch.Tensor, v: torch.Tensor, omega: torch.Tensor
    ) -> torch.Tensor:
        """The heading rate the safety filter flies (``env.shield_horizon`` = H; beyond the paper, session 24).

        Each candidate (the commanded ``omega`` [n] and ``shield_rates`` rates spread over the bound) is held for
        H steps of the unicycle (Sec 2.1), and its arc counts the steps it stays off obstacles and the map
        border (within H v dt <= R, the sensing range). The commanded rate is kept when its arc is clear for
        all H steps; otherwise the nearest rate among those clear the longest is flown."""
        cfg, n = self.config, pos.shape[0]
        if cfg.shield_horizon == 0:  # the filter is off: the commanded rate flies
            return omega
        cand = torch.cat((omega[:, None], self._shield_rates.expand(n, -1)), dim=1)  # [n, C]
        k = torch.arange(1, cfg.shield_horizon + 1, device=pos.device, dtype=pos.dtype)
        th = theta[:, None, None] + cand[:, :, None] * k * cfg.dt  # [n, C, H]: theta_{t+k}
        moves = (v * cfg.dt)[:, None, None, None] * torch.stack((torch.cos(th), torch.sin(th)), dim=-1)
        ends = pos[:, None, None, :] + moves.cumsum(dim=2)  # [n, C, H, 2]: p_{t+k}
        starts = torch.cat((pos[:, None, None, :].expand(-1, cand.shape[1], 1, -1), ends[:, :, :-1]), dim=2)
        blocked = self._path_blocked(self._worlds, starts, ends, self._uav_sub)  # [n, C, H]
        clear = (~blocked).long().cumprod(dim=2).sum(dim=2)  # [n, C]: steps before the arc's first hit
        gap = (cand - omega[:, None]).abs()
        gap = torch.where(clear == clear.max(dim=1, keepdim=True).values, gap, torch.inf)
        return cand.gather(1, gap.argmin(dim=1, keepdim=True)).squeeze(1)

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        cfg, dev, n = self.config, self.device, self.num_envs
        old = self._state
        action = self._checked_action(tensordict.get("action"))
        omega = action[:, 0].clamp(-cfg.omega_max, cfg.omega_max)
        v = old["uav_v"]
        if cfg.action_accel:  # v_{t+1} = v_t + a dt
            acc = action[:, 1].clamp(-cfg.accel_max, cfg.accel_max)
            v = (v + acc * cfg.dt).clamp(cfg.speed_range[0], cfg.speed_range[1])
        omega = self.shielded_rate(old["uav_pos"], old["uav_theta"], v, omega)  # the commanded rate unless filtered
        theta = wrap_angle(old["uav_theta"] + omega * cfg.dt)  # theta_{t+1} = theta_t + omega dt
        heading = torch.stack((torch.cos(theta), torch.sin(theta)), dim=1)
        pos = old["uav_pos"] + (v * cfg.dt)[:, None] * heading
        collided = self._path_blocked(self._worlds, old["uav_pos"], pos, self._uav_sub)

        # target: Markov-chain controls (Sec 2.2) with velocity-obstacle avoidance
        ctrl = old["tgt_ctrl"]
        n_ctrl = len(self._controls)
        if n_ctrl > 1:
            switch = self._uniform((n,)) >= cfg.target_p_l
            jump = self._integers(1, n_ctrl, (n,))
            ctrl = torch.where(switch, torch.remainder(ctrl + jump, n_ctrl), ctrl)
        a_g, w_g = self._controls[ctrl, 0], self._controls[ctrl, 1]
        v_g = (old["tgt_v"] + a_g * cfg.dt).clamp(0.0, 2 * cfg.target_speed)
        cand = old["tgt_theta"][:, None] + w_g[:, None] * cfg.dt + self._vo[None, :]  # [n, C]
        dirs = torch.stack((torch.cos(cand), torch.sin(cand)), dim=-1)  # [n, C, 2]
        ray = old["tgt_pos"][:, None, None, :] + self._look[None, None, :, None] * dirs[:, :, None, :]
        free = ~self._blocked(self._worlds[:, None, None], ray).any(dim=-1)  # [n, C]
        choice = free.to(torch.int8).argmax(dim=1)
        tgt_theta = cand.gather(1, choice[:, None]).squeeze(1)
        tgt_dir = dirs[torch.arange(n, device=dev), choice]
        tgt_pos = old["tgt_pos"] + (v_g * cfg.dt)[:, None] * tgt_dir
        failed = ~free.any(dim=1) | self._path_blocked(self._worlds, old["tgt_pos"], tgt_pos, self._tgt_sub)
        # failed avoidance: the move is discarded and a new heading drawn (the target never enters Z)
        tgt_pos = torch.where(failed[:, None], old["tgt_pos"], tgt_pos)
        redraw = (self._uniform((n,)) * 2 - 1) * math.pi
        tgt_theta = wrap_angle(torch.where(failed, redraw, tgt_theta))

        step = old["step"] + 1
        st = {
            "uav_pos": pos,
            "uav_theta": theta,
            "uav_v": v,
            "tgt_pos": tgt_pos,
            "tgt_theta": tgt_theta,
            "tgt_v": v_g,
            "tgt_ctrl": ctrl,
            "step": step,
            "history": torch.cat((old["history"][:, 1:], pos[:, None, :]), dim=1),
        }
        covered_before = self._covered_count.clone()
        sense = self._sense(st, None, update_density=True)
        st["entropy"] = sense.pop("entropy")
        fresh = self._covered_count - covered_before  # cells first seen this step (the coverage reward's count)
        visible = sense["target_visible"].squeeze(1)
        st["visible"] = visible
        st["unseen"] = torch.where(visible, 0, (old["unseen"] + 1).clamp(max=self._never_seen))
        st["sweep_wp"], st["sweep_deadline"] = old["sweep_wp"], old["sweep_deadline"]
        if self._sweep is not None:
            st["sweep_wp"], st["sweep_deadline"] = self._sweep_step(st, sense, old["sweep_wp"], old["sweep_deadline"])
        t_idx = step.clamp(max=cfg.max_steps)
        ar = torch.arange(n, device=dev)
        self._uav_track[ar, t_idx] = pos
        self._target_track[ar, t_idx] = tgt_pos

        terms = {  # Sec 3.4: r = r1 + r2 + r3 + r4
            "search": (cfg.k1 * (st["entropy"] - old["entropy"])).float()[:, None],
            "tracking": (cfg.k2 * visible.float())[:, None],
            "loss": (-cfg.k3 * (old["visible"] & ~visible).float())[:, None],
            "collision": (-cfg.k4 * collided.float())[:, None],
            # beyond the paper: r5 = k5 per step's worth of never-seen cells (a straight flight's 2 R v dt new cells)
            "coverage": (cfg.k5 * fresh / (2 * cfg.fov_radius * cfg.uav_speed * cfg.dt))[:, None],
            # beyond the paper (session 29): r6 = k6 per step of full-speed approach to the sweep cue's waypoint
            "sweep": self._sweep_reward(old, pos)[:, None],
        }
        self._state = st
        self._last = sense
        td = self._output(st, sense, terms, collided[:, None], (step >= cfg.max_steps)[:, None])
        td.set("reward", sum(terms[k] for k in REWARD_TERMS))
        return td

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

    # ------------------------------------------------------------------ exact resume
    #: the tensors that change while worlds are stepped (maps, coverage, density, tracks); with ``_state``,
    #: ``_last`` and the generators they are everything a stepped env holds beyond its construction
    _WORLD_TENSORS = ("_cells", "_occlusion", "_explorable", "_covered_count", "_uav_track", "_target_track")
    _DENSITY_TENSORS = ("q", "scale", "s1", "s2")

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

    # ------------------------------------------------------------------ inspection & rendering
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
