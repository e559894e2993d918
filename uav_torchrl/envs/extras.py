"""The env's inputs and filters beyond the paper, each off in the paper's set-up: the search cue (least-visited
block or the coverage sweep's waypoint), the sweep reward, the body-frame density patch, the privileged critic input
and the safety filter on the heading rate.

A mixin of :class:`uav_torchrl.envs.search_track_env.UAVSearchTrackEnv`: it reads and writes that env's tensors."""

from __future__ import annotations

import math

import torch

from .fov import COVERED as _COVERED
from .fov import OBSTACLE as _OBSTACLE
from .geometry import wrap_angle
from .sweep import CoverageSweep


class BeyondPaperExtras:
    """The env's inputs and filters beyond the paper, each off in the paper's set-up: the search cue (least-visited"""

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
        # 1 where the cell has ever been in the FOV (or is an obstacle / off the map), else 0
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
        waypoints whose two lanes have been seen (beyond the paper)."""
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
        """The heading rate the safety filter flies (``env.shield_horizon`` = H; beyond the paper).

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
