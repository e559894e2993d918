"""The env's inputs and filters beyond the paper, each off in the paper's set-up: the sweep cue (the bearing to the
coverage sweep's waypoint), the body-frame density patch and the safety filter on the heading rate.

A mixin of :class:`uav_torchrl.envs.search_track_env.UAVSearchTrackEnv`: it reads and writes that env's tensors."""

from __future__ import annotations

import torch

from .fov import COVERED as _COVERED


class BeyondPaperExtras:
    """The env's inputs and filters beyond the paper, each off in the paper's set-up."""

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

    def _sweep_restart(self, idx: torch.Tensor) -> None:
        """env.sweep_cue: the worlds ``idx`` start their sweep at the nearest waypoint (as the coverage planner
        does at step 0), and take the cursor step of their first observation."""
        if self._sweep is None:
            return
        assert self._last is not None
        st, last = dict(self._state), self._last
        wp, dl = st["sweep_wp"].clone(), st["sweep_deadline"].clone()
        wp[idx], dl[idx] = self._sweep.start(st["uav_pos"][idx])
        new_wp, new_dl = self._sweep_step(st, last, wp, dl)
        sel = torch.zeros_like(wp, dtype=torch.bool)
        sel[idx] = True
        st["sweep_wp"], st["sweep_deadline"] = torch.where(sel, new_wp, wp), torch.where(sel, new_dl, dl)
        self._state = st

    def _sweep_step(
        self, st: dict[str, torch.Tensor], sense: dict[str, torch.Tensor], wp: torch.Tensor, dl: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """The sweep cursor after observing ``sense`` (the coverage planner's rules, uav_torchrl.envs.sweep)."""
        assert self._sweep is not None
        return self._sweep.step(
            wp,
            dl,
            st["uav_pos"],
            st["uav_theta"],
            sense["obstacle_obs"],
            sense["obstacle_visible"][:, 0],
            sense["target_visible"][:, 0],
        )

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
