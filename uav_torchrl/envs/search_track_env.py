"""Batched UAV target search-and-tracking environment (Feng et al. 2025, Sec 2 and 3.2-3.4).

All ``num_envs`` worlds live in stacked tensors and step in one tensor operation. Grids are stored
padded by ``config.pad`` cells (out-of-map cells count as obstacles), so every FOV window is read and
written through flat indices with no bounds checks, and a step costs O(num_envs * R^2), not O(M^2).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import torch
from tensordict import TensorDictBase
from torchrl.envs import EnvBase

from .config import EnvConfig
from .entropy import InformationDensityMap
from .extras import BeyondPaperExtras
from .fov import COVERED as _COVERED
from .fov import OBSTACLE as _OBSTACLE
from .fov import FovKernel
from .geometry import wrap_angle
from .inspection import WorldInspection
from .sweep import CoverageSweep
from .tensordict_io import REWARD_TERMS, TensorDictIO
from .world_gen import WorldGeneration


def _vo_offsets(count: int = 24) -> torch.Tensor:
    """Heading changes tried by the target's obstacle avoidance, smallest first: 0, +d, -d, 2d, ..."""
    d = 2 * math.pi / count
    offs = [0.0]
    for k in range(1, count // 2):
        offs += [k * d, -k * d]
    offs.append(math.pi)
    return torch.tensor(offs)


class UAVSearchTrackEnv(TensorDictIO, WorldGeneration, BeyondPaperExtras, WorldInspection, EnvBase):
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
        before the first sighting of the episode), for ``state.search_flag``.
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
        self._make_specs()
        # Lay out every world now: impossible obstacle settings fail here, at construction (the bank first).
        self._bank = self._layout(cfg.map_bank) if cfg.map_bank else None
        self._new_worlds(torch.arange(n, device=dev))

    # ------------------------------------------------------------------ specs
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
        }
        self._state = st
        self._last = sense
        td = self._output(st, sense, terms, collided[:, None], (step >= cfg.max_steps)[:, None])
        td.set("reward", sum(terms[k] for k in REWARD_TERMS))
        return td
