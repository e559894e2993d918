"""State extraction of Sec 3.1 as TorchRL transforms: trajectory centring, dynamic-window averaging,
and assembly of the policy state s_t = [h_s, L~o, L~g] (plus visibility flags).

All three are stateless functions of the current TensorDict (the env keeps ``uav_history``), so
batched worlds and partial resets need no bookkeeping here.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from tensordict import TensorDictBase
from torchrl.data import Composite, Unbounded
from torchrl.envs.transforms import Transform

from uav_torchrl.validation import integer_at_least, positive_number


class _StatelessTransform(Transform):
    """A transform computed from the current TensorDict alone: applied on step and on reset."""

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._call(tensordict_reset)


FRAMES = ("world", "body")  # frame of the centred history (state.frame)


class TrajectoryCentering(_StatelessTransform):
    """p_center(j) = p_j - p_t: the UAV history [..., H, 2] (oldest first) relative to the newest point.

    ``frame="world"`` (Sec 3.1 as written) keeps the world axes; ``frame="body"`` also rotates by the
    UAV's heading theta_t, R(-theta_t) (p_j - p_t), so the history is expressed in the frame the
    bearings phi_g, phi_o are measured in and the state no longer reveals the compass heading.
    """

    def __init__(
        self,
        in_key: str = "uav_history",
        out_key: str = "uav_history_centred",
        frame: str = "world",
        heading_key: str = "uav_heading",
    ) -> None:
        if frame not in FRAMES:
            raise ValueError(f"state.frame={frame!r}: expected one of {FRAMES}")
        self.frame, self.heading_key = frame, heading_key
        super().__init__(in_keys=[in_key], out_keys=[out_key])

    def _apply_transform(self, history: torch.Tensor) -> torch.Tensor:
        return history - history[..., -1:, :]

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        centred = self._apply_transform(next_tensordict.get(self.in_keys[0]))
        if self.frame == "body":
            theta = next_tensordict.get(self.heading_key).to(centred.dtype)  # [..., 1]
            c, s = torch.cos(theta), torch.sin(theta)
            x, y = centred[..., 0], centred[..., 1]
            centred = torch.stack((c * x + s * y, -s * x + c * y), dim=-1)
        next_tensordict.set(self.out_keys[0], centred)
        return next_tensordict

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        src = observation_spec[self.in_keys[0]]
        observation_spec[self.out_keys[0]] = Unbounded(shape=src.shape, dtype=src.dtype, device=src.device)
        return observation_spec


def window_sizes(w0: int, d: int, u: int, num_windows: int) -> list[int]:
    """W(i) = w0 + d * floor(i / u), i = 0 .. num_windows - 1 (Sec 3.1, window function)."""
    return [w0 + d * (i // u) for i in range(num_windows)]


class DynamicWindowAverage(_StatelessTransform):
    """h_s^i = mean of window i of the centred history, windows tiling it from the newest point back.

    Window i (0 = newest) spans W(i) = w0 + d * floor(i / u) points; the output is
    [..., num_windows * 2] ordered (x_0, y_0, x_1, y_1, ...). The history must hold at least
    sum_i W(i) points (the env repeats the start position before the episode start).
    """

    def __init__(
        self,
        w0: int = 1,
        d: int = 4,
        u: int = 3,
        num_windows: int = 12,
        in_key: str = "uav_history_centred",
        out_key: str = "h_s",
    ) -> None:
        self.w0 = integer_at_least("state.w0", w0)
        self.d = integer_at_least("state.d", d, minimum=0)
        self.u = integer_at_least("state.u", u)
        self.num_windows = integer_at_least("state.num_windows", num_windows)
        self.sizes = window_sizes(self.w0, self.d, self.u, self.num_windows)
        super().__init__(in_keys=[in_key], out_keys=[out_key])
        self._weights: torch.Tensor | None = None

    def check_history(self, history_length: int) -> None:
        """The windows must fit in the history (Sec 3.1): one ValueError naming ``state.num_windows``."""
        need = sum(self.sizes)
        if need > history_length:
            raise ValueError(
                f"state.num_windows={self.num_windows}: windows {self.sizes} need {need} history points, "
                f"the history holds {history_length}"
            )

    def weights(self, history_length: int, dtype: torch.dtype, device: torch.device) -> torch.Tensor:
        """[num_windows, history_length] averaging matrix (row i: 1 / W(i) on window i's points)."""
        self.check_history(history_length)
        w = self._weights
        if w is None or w.shape[1] != history_length or w.dtype != dtype or w.device != device:
            w = torch.zeros((self.num_windows, history_length), dtype=dtype, device=device)
            end = history_length  # exclusive index of the newest point not yet used
            for i, size in enumerate(self.sizes):
                w[i, end - size : end] = 1.0 / size
                end -= size
            self._weights = w
        return w

    def _apply_transform(self, centred: torch.Tensor) -> torch.Tensor:
        w = self.weights(centred.shape[-2], centred.dtype, centred.device)
        return torch.einsum("ih,...hc->...ic", w, centred).flatten(-2)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        src = observation_spec[self.in_keys[0]]
        self.weights(src.shape[-2], src.dtype, src.device)  # validates the history length now
        shape = (*src.shape[:-2], 2 * self.num_windows)
        observation_spec[self.out_keys[0]] = Unbounded(shape=shape, dtype=src.dtype, device=src.device)
        return observation_spec


def state_feature_names(
    num_windows: int, search: bool = False, density_cells: int = 0, searching: bool = False
) -> list[str]:
    """Names of the policy state's columns (Sec 3.1 order), then ``phi_s`` with the search cue,
    ``d_0 .. d_{K^2-1}`` with the density patch and ``searching`` with ``state.search_flag`` (beyond the paper)."""
    hist = [f"h_{i}_{c}" for i in range(num_windows) for c in "xy"]
    base = hist + ["rho_o", "phi_o", "rho_g", "phi_g", "obstacle_visible", "target_visible"]
    density = [f"d_{i}" for i in range(density_cells)]
    return base + (["phi_s"] if search else []) + density + (["searching"] if searching else [])


def feature_names_for(width: int, density_cells: int = 0, searching: bool = False) -> list[str]:
    """The column names of a policy state ``width`` wide: 2 per window + 6, + 1 with the search cue,
    + ``density_cells`` with the density patch, + 1 with ``searching`` (``state.search_flag``)."""
    rest = width - density_cells - 6 - int(searching)
    return state_feature_names(rest // 2, search=rest % 2 == 1, density_cells=density_cells, searching=searching)


class PolicyObservation(_StatelessTransform):
    """s_t = [h_s * history_scale, rho_o * rho_scale, phi_o, rho_g * rho_scale, phi_g, obstacle_visible,
    target_visible] (Sec 3.1), written to ``out_key``. ``feature_names`` names every column, the
    names a symbolic prior policy may use.

    With a sixth in-key (``search_obs``, the env's ``sweep_cue``; beyond the paper) the state then holds
    ``phi_s``, set to 0 while the target flag is on, so ``phi_g - 10*phi_o + 2*phi_s`` is the coverage planner's
    steering whenever no target is known. With ``density_cells`` > 0 the next in-key is the env's ``density_obs``
    (beyond the paper), appended as ``d_0 ..``; a prior that does not name them gives them zero weight, so the
    start policy is unchanged. With ``search_flag`` (beyond the paper) the last in-key is the env's
    ``target_unseen_steps`` and the state ends with ``searching``, 1 while the target has not been seen this
    episode (``target_unseen_steps`` above ``never_seen_after``, the env's max_steps): the flag of
    ``algo.correction_gate=search``, which holds the prior until the first sighting.
    """

    def __init__(
        self,
        num_windows: int,
        history_scale: float = 1.0,
        rho_scale: float = 1.0,
        in_keys: Sequence[str] = ("h_s", "obstacle_obs", "target_obs", "obstacle_visible", "target_visible"),
        out_key: str = "policy_observation",
        density_cells: int = 0,
        search_flag: bool = False,
        never_seen_after: int = 0,
    ) -> None:
        positive_number("state.history_scale", history_scale)
        positive_number("state.rho_scale", rho_scale)
        self.num_windows = integer_at_least("state.num_windows", num_windows)
        self.history_scale, self.rho_scale = float(history_scale), float(rho_scale)
        self.density_cells = int(density_cells)
        if not isinstance(search_flag, bool):
            raise ValueError(f"state.search_flag={search_flag!r}: must be true or false")
        if search_flag and never_seen_after < 1:
            raise ValueError(
                f"never_seen_after={never_seen_after!r}: state.search_flag needs the env's max_steps (>= 1)"
            )
        self.search_flag, self.never_seen_after = search_flag, int(never_seen_after)
        unseen = search_flag
        extra = len(in_keys) - 5 - (self.density_cells > 0) - unseen
        if extra not in (0, 1):
            raise ValueError(
                f"in_keys={list(in_keys)!r}: expected 5 keys, + 1 with the search cue, + 1 with the density patch,"
                " + 1 (target_unseen_steps, last) with search_flag"
            )
        self.search = extra == 1
        # positions of the optional in-keys, in their fixed order after the five base keys (one place)
        order = [
            name
            for name, on in (
                ("search", self.search),
                ("density", self.density_cells > 0),
                ("unseen", unseen),
            )
            if on
        ]
        self._at = {name: 5 + i for i, name in enumerate(order)}
        super().__init__(in_keys=list(in_keys), out_keys=[out_key])

    @property
    def feature_names(self) -> list[str]:
        return state_feature_names(self.num_windows, self.search, self.density_cells, self.search_flag)

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        h_key, o_key, g_key, ov_key, tv_key = self.in_keys[:5]
        obst, tgt = next_tensordict.get(o_key), next_tensordict.get(g_key)
        rho_scale = torch.tensor([self.rho_scale, 1.0], dtype=obst.dtype, device=obst.device)
        flag = next_tensordict.get(tv_key).to(obst.dtype)
        parts = [
            next_tensordict.get(h_key) * self.history_scale,
            obst * rho_scale,
            tgt * rho_scale,
            next_tensordict.get(ov_key).to(obst.dtype),
            flag,
        ]
        if self.search:  # the sweep cue also speaks beside an obstacle, as the planner's goal does
            parts.append(next_tensordict.get(self.in_keys[self._at["search"]]).to(obst.dtype) * (1 - flag))
        if self.density_cells > 0:
            parts.append(next_tensordict.get(self.in_keys[self._at["density"]]).to(obst.dtype))
        if self.search_flag:  # not seen this episode: target_unseen_steps keeps the env's never-seen sentinel
            unseen = next_tensordict.get(self.in_keys[self._at["unseen"]])
            parts.append((unseen > self.never_seen_after).to(obst.dtype))
        state = torch.cat(parts, dim=-1)
        next_tensordict.set(self.out_keys[0], state)
        return next_tensordict

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        """Same as on env outputs, so the transform also works in a module or a replay buffer."""
        return self._call(tensordict)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        ref = observation_spec[self.in_keys[1]]
        shape = (*ref.shape[:-1], len(self.feature_names))
        observation_spec[self.out_keys[0]] = Unbounded(shape=shape, dtype=ref.dtype, device=ref.device)
        return observation_spec
