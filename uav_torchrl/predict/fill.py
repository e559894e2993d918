"""Search / tracking / prediction mode switching (Sec 3.3, Figure 2) as a TorchRL transform."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import torch
from tensordict import TensorDictBase
from torchrl.data import Categorical, Composite
from torchrl.envs.transforms import Transform

from uav_torchrl.envs import EnvConfig, wrap_angle
from uav_torchrl.validation import integer_at_least, positive_number

from .data import AccelerationDataset, positive_int
from .gp import GPAccelerationPredictor, integrate

SEARCH, TRACK, PREDICT = 0, 1, 2


def estimate_target_position(td: TensorDictBase) -> torch.Tensor:
    """World position [n, 2] of the target from the UAV pose and the noisy (rho_g, phi_g); NaN where
    the target is not visible."""
    obs, vis = td.get("target_obs"), td.get("target_visible")
    pos, heading = td.get("uav_position"), td.get("uav_heading")[:, 0]
    ang = heading + obs[:, 1]
    est = pos + obs[:, 0:1] * torch.stack((torch.cos(ang), torch.sin(ang)), dim=1)
    return torch.where(vis, est, torch.full_like(est, float("nan")))


def quadratic_accel_filter(k: int) -> torch.Tensor:
    """Weights c [k] with a = sum_j c_j p_j the second derivative of the least-squares quadratic through
    k equally spaced points (a Savitzky-Golay filter); for k = 3 it is the plain second difference."""
    t = torch.arange(k, dtype=torch.float64)
    t = t - t.mean()
    design = torch.stack((torch.ones_like(t), t, t * t), dim=1)
    return (2 * torch.linalg.pinv(design)[2]).float()


def line_through_seen(pts: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Position at the last step and velocity [n, 2] of the least-squares line through the positions
    ``pts`` [n, k, 2] (equally spaced in time, oldest first), skipping NaN (unseen) ones; velocity 0 where only
    one was seen. A raw difference of two noisy positions is dominated by the sensing noise; a long line lags a
    turn."""
    valid = (~pts[..., 0].isnan()).to(pts.dtype)  # [n, k]
    pts = pts.nan_to_num(0.0)
    count = valid.sum(dim=1).clamp(min=1)
    tc = torch.arange(pts.shape[1], dtype=pts.dtype, device=pts.device)[None, :]
    t_mean = (valid * tc).sum(dim=1) / count
    p_mean = (valid[..., None] * pts).sum(dim=1) / count[:, None]
    dt = (tc - t_mean[:, None]) * valid
    denom = (dt * dt).sum(dim=1)
    vel = (dt[..., None] * (pts - p_mean[:, None])).sum(dim=1) / denom.clamp(min=1e-12)[:, None]
    vel = torch.where((denom > 0)[:, None], vel, torch.zeros_like(vel))  # one point: stand still
    return p_mean + vel * (tc[0, -1] - t_mean)[:, None], vel


class TargetPredictorFill(Transform):
    """Fills the target observation with the GP prediction while a tracked target is lost.

    Per world: search mode until the target is seen, tracking mode while it is seen. On a loss in
    tracking mode the last ``w`` observed accelerations (second derivatives of a least-squares quadratic
    through the last ``accel_window`` target positions estimated from the UAV pose and the noisy
    (rho_g, phi_g): a raw second difference would be mostly sensing noise) are fed to the GP, in one call for all
    worlds that lose their target on that step. The predicted accelerations are integrated to
    positions for ``m_max`` steps (autoregressively when ``m_max > m``), starting from the position and
    velocity of a least-squares line through the last ``velocity_window`` observed positions.

    While predicting, ``target_obs`` holds the predicted relative position and ``target_predicted``
    is set; the world returns to search mode when the predicted position variance exceeds
    ``sigma_thresh`` or after ``m_max`` steps without a new sighting. An unfitted predictor (no data
    yet) sends a loss straight to search mode: the paper's 0-sample row, as does a loss after fewer than
    ``w + accel_window - 1`` tracked steps (no full GP input). With ``fallback_steps`` = F > 0 (beyond the
    paper) such a loss is predicted instead for F steps at constant velocity, from the least-squares line
    through the observed positions among the last ``velocity_window`` (zero velocity from one). With
    ``relocalise_steps`` = N > 0 (beyond the paper) a prediction that ends without a sighting hands over to an
    outward spiral around its last point (rings ``relocalise_spacing`` cells apart, from half a spacing out,
    flown at the UAV's speed in the sense it already turns): for N steps (or until a sighting) ``target_obs`` holds
    the bearing of a point 2 v dt ahead on it, as a prediction (mode 2), so the prior's pursuit flies the spiral. Emits
    ``mode`` (0 search, 1 track, 2 predict), ``target_predicted`` and ``target_known`` (visible or predicted).

    Observed accelerations are logged per episode and given to ``dataset`` when the world resets;
    every ``refit_every`` finished episodes the GP is refitted on the most recent ``fit_pairs``
    pairs: between episodes, never inside a step.
    """

    def __init__(
        self,
        predictor: GPAccelerationPredictor,
        dataset: AccelerationDataset,
        m_max: int = 20,
        sigma_thresh: float = 36.0,
        refit_every: int = 10,
        fit_pairs: int = 1500,
        learn: bool = True,
        velocity_window: int = 4,
        accel_window: int = 7,
        fallback_steps: int = 0,
        relocalise_steps: int = 0,
        relocalise_spacing: float = 20.0,
    ) -> None:
        super().__init__(in_keys=["target_obs", "target_visible"], out_keys=["target_obs"])
        if (predictor.w, predictor.m) != (dataset.w, dataset.m):
            raise ValueError(
                f"predict.w/m: predictor ({predictor.w}, {predictor.m}) and dataset ({dataset.w}, {dataset.m}) disagree"
            )
        self.predictor, self.dataset = predictor, dataset
        self.m_max = positive_int("m_max", m_max)
        self.sigma_thresh = positive_number("predict.sigma_thresh", sigma_thresh)
        self.refit_every = positive_int("refit_every", refit_every)
        self.fit_pairs = positive_int("fit_pairs", fit_pairs)
        self.learn = learn
        self.velocity_window = integer_at_least("predict.velocity_window", velocity_window, minimum=2)  # a line
        if velocity_window > predictor.w + 1:
            raise ValueError(f"predict.velocity_window={velocity_window}: at most w + 1 = {predictor.w + 1}")
        self.accel_window = integer_at_least("predict.accel_window", accel_window, minimum=3)
        if accel_window > predictor.w + 2:
            raise ValueError(f"predict.accel_window={accel_window}: at most w + 2 = {predictor.w + 2}")
        self._accel_filter = quadratic_accel_filter(accel_window)
        self.fallback_steps = integer_at_least("predict.fallback_steps", fallback_steps, minimum=0)
        if fallback_steps > m_max:
            raise ValueError(f"predict.fallback_steps={fallback_steps}: at most m_max = {m_max}")
        self.relocalise_steps = integer_at_least("predict.relocalise_steps", relocalise_steps, minimum=0)
        self.relocalise_spacing = positive_number("predict.relocalise_spacing", relocalise_spacing)
        self._since_fit = 0
        self._n = 0
        self._geometry(EnvConfig())  # the parent env's, read at reset; EnvConfig's defaults without one

    # ---------------------------------------------------------------- state
    def _alloc(self, n: int, t_max: int, device: torch.device) -> None:
        w = self.predictor.w
        nan = float("nan")
        self._n, self._t_max = n, t_max
        self.mode = torch.zeros(n, dtype=torch.long, device=device)
        self.k = torch.zeros(n, dtype=torch.long, device=device)
        self.hist = torch.full((n, w + 2, 2), nan, device=device)  # last w + 2 estimated positions
        self.log = torch.full((n, t_max + 1, 2), nan, device=device)  # accelerations of this episode
        self.plan = torch.full((n, self.m_max, 2), nan, device=device)
        self.plan_var = torch.full((n, self.m_max), math.inf, device=device)
        self._w = w
        self.reloc_left = torch.zeros(n, dtype=torch.long, device=device)  # spiral steps left, 0 = none
        self.anchor = torch.full((n, 2), nan, device=device)  # the spiral's centre
        self.turned = torch.zeros(n, device=device)  # angle flown round it so far (rad)
        self.theta0 = torch.zeros(n, device=device)  # where the spiral starts, and its sense (+1 / -1)
        self.spin = torch.ones(n, device=device)

    #: the per-world tensors of the episodes in progress (mode, prediction, spiral), for exact resume
    _EPISODE_TENSORS = (
        "mode",
        "k",
        "hist",
        "log",
        "plan",
        "plan_var",
        "reloc_left",
        "anchor",
        "turned",
        "theta0",
        "spin",
    )

    def episode_state(self) -> dict[str, Any]:
        """The episodes in progress in every world and the refit counter (the dataset and GP are saved apart)."""
        return {"tensors": {k: getattr(self, k).clone() for k in self._EPISODE_TENSORS}, "since_fit": self._since_fit}

    def load_episode_state(self, state: Mapping[str, Any]) -> None:
        """Restore :meth:`episode_state` after the first reset (which sized the per-world tensors)."""
        dev = self.mode.device
        for k in self._EPISODE_TENSORS:
            setattr(self, k, state["tensors"][k].to(dev).clone())
        self._since_fit = int(state["since_fit"])

    def refit(self) -> None:
        """Fit the GP on the stored pairs (between episodes)."""
        x, y = self.dataset.pairs(limit=self.fit_pairs)
        self.predictor.fit(x, y)
        self._since_fit = 0

    def _commit(self, worlds: torch.Tensor) -> None:
        if not self.learn:
            return
        for w in worlds.tolist():
            self.dataset.add_episode(self.log[w].cpu())
            self._since_fit += 1
        if self._since_fit >= self.refit_every:
            self.refit()

    # ---------------------------------------------------------------- prediction
    def _predict(self, worlds: torch.Tensor, step: torch.Tensor) -> torch.Tensor:
        """Plans for ``worlds`` that just lost the target at ``step``; returns which could be planned."""
        w, m = self.predictor.w, self.predictor.m
        if not self.predictor.fitted or len(worlds) == 0:
            return torch.zeros(len(worlds), dtype=torch.bool, device=worlds.device)
        idx = (step[:, None] - w + torch.arange(w, device=step.device)).clamp(min=0)  # a_{t-w} .. a_{t-1}
        x = self.log[worlds[:, None], idx]  # [b, w, 2]
        ok = ~x.isnan().flatten(1).any(dim=1) & (step >= w)
        if not ok.any():
            return ok
        worlds, x = worlds[ok], x[ok]
        # p_{t-1} and v_{t-1} from a least-squares line through the last k observed positions: a raw
        # difference of two noisy positions is dominated by the sensing noise, a long line lags a turn
        pos, vel = line_through_seen(self.hist[worlds, -1 - self.velocity_window : -1])  # p_{t-k} .. p_{t-1}
        plans, variances, var_acc = [], [], torch.zeros(len(worlds), device=x.device)
        for _ in range(math.ceil(self.m_max / m)):  # autoregressive beyond m steps
            mean, var = self.predictor.predict(x.flatten(1).cpu())  # the GP (small, float64) lives on the CPU
            mean, var = mean.to(x.device), var.to(x.device) + var_acc[:, None, None]
            p, pv = integrate(pos, vel, mean, var)
            plans.append(p)
            variances.append(pv)
            vel = vel + mean.sum(dim=1)
            pos = p[:, -1]
            var_acc = var[:, -1, 0]
            x = torch.cat((x, mean), dim=1)[:, -w:]
        self.plan[worlds] = torch.cat(plans, dim=1)[:, : self.m_max]
        self.plan_var[worlds] = torch.cat(variances, dim=1)[:, : self.m_max]
        return ok

    def _fallback(self, worlds: torch.Tensor) -> None:
        """Constant-velocity plans for ``fallback_steps`` steps for ``worlds`` the GP could not plan."""
        pos, vel = line_through_seen(self.hist[worlds, -1 - self.velocity_window : -1])  # NaN where unseen
        ahead = torch.arange(1, self.m_max + 1, dtype=pos.dtype, device=pos.device)
        self.plan[worlds] = pos[:, None] + ahead[None, :, None] * vel[:, None]
        var = torch.full((len(worlds), self.m_max), math.inf, device=pos.device)
        var[:, : self.fallback_steps] = 0.0
        self.plan_var[worlds] = var

    def _geometry(self, cfg: EnvConfig) -> None:
        """The spiral's step (UAV speed x dt, cells) and the map side it is clamped to, from the env's config."""
        self._v, self._size = float(cfg.uav_speed * cfg.dt), float(cfg.size)

    def _spiral_radius(self, angle: torch.Tensor) -> torch.Tensor:
        """The spiral's radius after ``angle`` radians round its centre: half a spacing, plus a spacing per turn."""
        return 0.5 * self.relocalise_spacing + self.relocalise_spacing / (2 * math.pi) * angle

    def _spiral_point(self, worlds: torch.Tensor, ahead: float) -> torch.Tensor:
        """World point ``ahead`` cells further along the spiral of ``worlds`` than the angle flown so far."""
        angle = self.turned[worlds] + ahead / self._spiral_radius(self.turned[worlds]).clamp(min=1.0)
        r = self._spiral_radius(angle)
        theta = self.theta0[worlds] + self.spin[worlds] * angle
        return self.anchor[worlds] + r[:, None] * torch.stack((theta.cos(), theta.sin()), dim=1)

    def _start_spiral(
        self, worlds: torch.Tensor, centre: torch.Tensor, pos: torch.Tensor, heading: torch.Tensor
    ) -> None:
        """Spirals for ``worlds`` round ``centre`` [b, 2], starting on the UAV's side, turning the UAV's way round."""
        rel = pos - centre
        self.anchor[worlds] = centre
        self.theta0[worlds] = torch.atan2(rel[:, 1], rel[:, 0])
        cross = rel[:, 0] * heading.sin() - rel[:, 1] * heading.cos()  # > 0: the UAV flies anticlockwise round it
        self.spin[worlds] = torch.where(cross >= 0, 1.0, -1.0)
        self.turned[worlds] = 0.0
        self.reloc_left[worlds] = self.relocalise_steps + 1  # counted down before each of its N steps

    # ---------------------------------------------------------------- TorchRL hooks
    def _call(self, td: TensorDictBase) -> TensorDictBase:
        n = td.shape[0]
        if self._n != n:
            raise RuntimeError("TargetPredictorFill: step before reset")
        vis = td.get("target_visible")[:, 0]
        obs = td.get("target_obs")
        pos, heading = td.get("uav_position"), td.get("uav_heading")[:, 0]
        step = td.get("step_count")[:, 0].clamp(max=self._t_max)
        self.hist = torch.cat((self.hist[:, 1:], estimate_target_position(td)[:, None]), dim=1)
        k_a = self.accel_window
        acc = torch.einsum("j,njc->nc", self._accel_filter.to(self.hist), self.hist[:, -k_a:])
        ar = torch.arange(n, device=vis.device)
        self.log[ar, step] = acc

        lost = (self.mode == TRACK) & ~vis
        self.k = torch.where(self.mode == PREDICT, self.k + 1, self.k)
        new_mode = torch.where(vis, TRACK, self.mode)
        if lost.any():
            worlds = lost.nonzero().squeeze(1)
            planned = self._predict(worlds, step[worlds])
            if self.fallback_steps and not planned.all():
                self._fallback(worlds[~planned])
                planned = torch.ones_like(planned)
            new_mode[worlds] = torch.where(planned, PREDICT, SEARCH)
            self.k[worlds] = 0
        k = self.k.clamp(max=self.m_max - 1)
        var = self.plan_var[ar, k]
        self.reloc_left = torch.where(vis, 0, self.reloc_left)
        spiral = self.reloc_left > 0
        expired = (new_mode == PREDICT) & ~spiral & ((self.k >= self.m_max) | (var > self.sigma_thresh))
        goal = self.plan[ar, k]
        if self.relocalise_steps and expired.any():  # the prediction hands over to a spiral round its last point
            start = expired & ~goal.isnan().any(dim=1)
            if start.any():
                worlds = start.nonzero().squeeze(1)
                self._start_spiral(worlds, goal[worlds], pos[worlds], heading[worlds])
                expired &= ~start
                spiral = spiral | start
        new_mode = torch.where(expired, SEARCH, new_mode)
        if spiral.any():
            worlds = spiral.nonzero().squeeze(1)
            goal = goal.clone()
            goal[worlds] = self._spiral_point(worlds, 2.0 * self._v).clamp(0.0, self._size - 1.0)
            self.turned[worlds] += self._v / self._spiral_radius(self.turned[worlds])  # one step of arc at speed v
            self.reloc_left[worlds] -= 1
            new_mode[worlds] = torch.where(self.reloc_left[worlds] > 0, PREDICT, SEARCH)  # then search, no new spiral
        self.mode = new_mode
        predicting = new_mode == PREDICT
        if predicting.any():
            rel = goal - pos
            filled = torch.stack((rel.norm(dim=1), wrap_angle(torch.atan2(rel[:, 1], rel[:, 0]) - heading)), dim=1)
            obs = torch.where(predicting[:, None], filled, obs)
        td.set("target_obs", obs)
        td.set("mode", new_mode[:, None].clone())  # self.mode is updated in place on resets
        td.set("target_predicted", predicting[:, None])
        td.set("target_known", (vis | predicting)[:, None])
        return td

    def _reset(self, tensordict: TensorDictBase | None, tensordict_reset: TensorDictBase) -> TensorDictBase:
        n, dev = tensordict_reset.shape[0], tensordict_reset.device
        mask = None if tensordict is None else tensordict.get("_reset", None)
        t_max = self.parent.base_env.config.max_steps if self.parent is not None else 10_000
        if self._n != n:
            self._alloc(n, t_max, dev)
            worlds = torch.arange(n, device=dev)
        else:
            worlds = torch.arange(n, device=dev) if mask is None else mask.reshape(n, -1).any(1).nonzero().squeeze(1)
            self._commit(worlds)
        nan = float("nan")
        self.log[worlds] = nan
        self.hist[worlds] = nan
        self.plan[worlds] = nan
        self.plan_var[worlds] = math.inf
        self.k[worlds] = 0
        self.reloc_left[worlds] = 0
        if self.parent is not None:
            self._geometry(self.parent.base_env.config)
        vis = tensordict_reset.get("target_visible")[:, 0]
        self.mode[worlds] = torch.where(vis[worlds], TRACK, SEARCH)
        self.hist[worlds, -1] = estimate_target_position(tensordict_reset)[worlds]
        false = torch.zeros((n, 1), dtype=torch.bool, device=dev)
        tensordict_reset.set("mode", self.mode[:, None].clone())
        tensordict_reset.set("target_predicted", false)
        tensordict_reset.set("target_known", vis[:, None].clone())
        return tensordict_reset

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        ref = observation_spec["target_visible"]
        shape, dev = ref.shape, ref.device
        observation_spec["mode"] = Categorical(3, shape=shape, dtype=torch.long, device=dev)
        observation_spec["target_predicted"] = Categorical(2, shape=shape, dtype=torch.bool, device=dev)
        observation_spec["target_known"] = Categorical(2, shape=shape, dtype=torch.bool, device=dev)
        return observation_spec
