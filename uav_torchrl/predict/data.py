"""Target acceleration data for the GP predictor (Sec 3.3): per-episode sequences, sliding windows."""

from __future__ import annotations

from collections import deque
from typing import Any

import torch

from uav_torchrl.validation import integer_at_least


def positive_int(key: str, value: Any) -> int:
    """``value`` as a positive int, or one ``ValueError`` naming ``predict.<key>``."""
    return integer_at_least(f"predict.{key}", value)


def second_difference(positions: torch.Tensor) -> torch.Tensor:
    """a_t = p_t - 2 p_{t-1} + p_{t-2} (dt = 1) along dim -2; the first two entries are NaN, as is any
    entry next to a missing (NaN) position."""
    acc = torch.full_like(positions, float("nan"))
    acc[..., 2:, :] = positions[..., 2:, :] - 2 * positions[..., 1:-1, :] + positions[..., :-2, :]
    return acc


def sliding_pairs(accel: torch.Tensor, w: int, m: int) -> tuple[torch.Tensor, torch.Tensor]:
    """X_t = (a_t .. a_{t+w-1}), Y_t = (a_{t+w} .. a_{t+w+m-1}) for t = 1 .. n - w - m + 1 (Sec 3.3),
    flattened to [N, 2w] and [N, 2m]; windows touching a NaN (a gap in tracking) are dropped."""
    n = accel.shape[0]
    if n < w + m:
        return accel.new_zeros((0, 2 * w)), accel.new_zeros((0, 2 * m))
    win = accel.unfold(0, w + m, 1).transpose(1, 2)  # [n - w - m + 1, w + m, 2]
    ok = ~win.isnan().flatten(1).any(dim=1)
    win = win[ok]
    return win[:, :w].flatten(1), win[:, w:].flatten(1)


class AccelerationDataset:
    """The observed target accelerations of the most recent ``max_episodes`` episodes (Sec 4.1: 50).

    Each episode is a [T, 2] tensor with NaN where the target was not observed; ``pairs()`` builds the
    GP training set from all of them.
    """

    def __init__(self, w: int = 20, m: int = 10, max_episodes: int = 50) -> None:
        self.w, self.m = positive_int("w", w), positive_int("m", m)
        self.max_episodes = positive_int("max_episodes", max_episodes)
        self.episodes: deque[torch.Tensor] = deque(maxlen=self.max_episodes)

    def add_episode(self, accel: torch.Tensor) -> None:
        """Store one episode's accelerations [T, 2] (NaN = not observed); empty ones are skipped."""
        accel = torch.as_tensor(accel, dtype=torch.float32).reshape(-1, 2)
        if bool((~accel.isnan().any(dim=1)).any()):
            self.episodes.append(accel.clone())

    def pairs(self, limit: int | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """All (X, Y) window pairs, oldest episode first; at most ``limit`` (the most recent ones)."""
        pairs = [sliding_pairs(e, self.w, self.m) for e in self.episodes]
        if not pairs:
            return torch.zeros((0, 2 * self.w)), torch.zeros((0, 2 * self.m))
        x, y = torch.cat([p[0] for p in pairs]), torch.cat([p[1] for p in pairs])
        if limit is not None and len(x) > limit:
            x, y = x[-limit:], y[-limit:]
        return x, y

    def num_pairs(self) -> int:
        return sum(len(sliding_pairs(e, self.w, self.m)[0]) for e in self.episodes)

    def state_dict(self) -> dict[str, Any]:
        return {"w": self.w, "m": self.m, "max_episodes": self.max_episodes, "episodes": list(self.episodes)}

    @classmethod
    def from_state_dict(cls, state: dict[str, Any]) -> AccelerationDataset:
        ds = cls(state["w"], state["m"], state["max_episodes"])
        for e in state["episodes"]:
            ds.add_episode(e)
        return ds
