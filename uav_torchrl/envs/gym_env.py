"""Single-world Gymnasium view of :class:`UAVSearchTrackEnv`, registered as ``UAVSearchTrack-v0``.

``import uav_torchrl`` registers it, after which ``gymnasium.make("UAVSearchTrack-v0", **env_keys)``
and TorchRL's ``GymEnv("UAVSearchTrack-v0")`` both work.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces

from .config import EnvConfig
from .search_track_env import UAVSearchTrackEnv

ENV_ID = "UAVSearchTrack-v0"


class UAVSearchTrackGym(gym.Env):
    """One world; observations are a dict of ``observation`` (6,) and ``uav_history`` (H, 2), plus the actor
    inputs beyond the paper that the config switches on: ``search_obs`` (1,) (``search_block`` or ``sweep_cue``)
    and ``density_obs`` (K^2,) (``density_patch`` K).

    Keyword arguments are ``EnvConfig`` keys, plus ``frameskip`` (action repeats per step, as TorchRL's
    ``GymEnv(frame_skip=...)`` passes it). ``info`` carries the ground truth (positions, entropy,
    coverage, reward terms).

    Seeding follows Gymnasium: ``reset(seed=s)`` starts a deterministic sequence of worlds; the first
    ``reset()`` without a seed draws one from ``np_random`` (OS entropy), so unseeded copies (e.g. a
    ``SyncVectorEnv``) fly different worlds. ``step()`` after ``terminated`` or ``truncated`` raises
    ``gymnasium.error.ResetNeeded``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, render_mode: str | None = None, frameskip: int = 1, **config: Any) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode={render_mode!r}: only 'rgb_array' is supported")
        if isinstance(frameskip, bool) or not isinstance(frameskip, int) or frameskip < 1:
            raise ValueError(f"frameskip={frameskip!r}: must be a positive integer")
        self.render_mode, self.frameskip = render_mode, frameskip
        # seed 0 lays out the construction-time world only: every episode's world comes from reset()
        self._env = UAVSearchTrackEnv(EnvConfig.from_any(config), num_envs=1, seed=0)
        cfg = self._env.config
        span = cfg.size + cfg.pad
        # ranges <= R when seen (sentinel R otherwise) plus noise: 20 sigma above is never reached
        rho_hi = cfg.fov_radius + 20 * max(cfg.sigma_g, cfg.sigma_o) + 1.0
        low = np.array([0.0, -np.pi, 0.0, -np.pi, 0.0, 0.0], np.float32)
        high = np.array([rho_hi, np.pi, rho_hi, np.pi, 1.0, 1.0], np.float32)
        boxes = {
            "observation": spaces.Box(low, high, dtype=np.float32),
            "uav_history": spaces.Box(-cfg.pad, span, shape=(cfg.history_length, 2), dtype=np.float32),
        }
        # the actor inputs beyond the paper that this config's env emits: (low, high) of each
        extra = {"search_obs": (-np.pi, np.pi), "density_obs": (0.0, 1.0)}  # a bearing; Phi A / (1 + Phi A)
        for key, (lo, hi) in extra.items():
            if key in self._env.observation_spec.keys():
                shape = tuple(self._env.observation_spec[key].shape[1:])
                boxes[key] = spaces.Box(lo, hi, shape=shape, dtype=np.float32)
        self.observation_space = spaces.Dict(boxes)
        low = self._env.action_spec.space.low[0].cpu().numpy()
        self.action_space = spaces.Box(low, -low, dtype=np.float32)
        self._td = None
        self._ended = False  # the episode terminated or was truncated: step() needs a reset() first

    def _obs(self, td: Any) -> dict[str, np.ndarray]:
        return {k: td[k][0].cpu().numpy() for k in self.observation_space.spaces}

    def _info(self, td: Any) -> dict[str, Any]:
        info = {
            k: td[k][0].cpu().numpy()
            for k in ("uav_position", "target_position", "uav_heading", "entropy", "coverage", "target_visible")
        }
        info["reward_terms"] = {k: float(v[0, 0]) for k, v in td["reward_terms"].items()}
        return info

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict, dict]:
        first = self._np_random is None  # gymnasium seeds np_random on first use (OS entropy without a seed)
        super().reset(seed=seed)
        if seed is not None or first:
            self._env.set_seed(int(seed) if seed is not None else int(self.np_random.integers(2**63 - 1)))
        self._td = self._env.reset()
        self._ended = False
        return self._obs(self._td), self._info(self._td)

    def step(self, action: np.ndarray) -> tuple[dict, float, bool, bool, dict]:
        if self._td is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        if self._ended:
            raise gym.error.ResetNeeded("step() after the episode terminated or was truncated: call reset() first")
        act = torch.as_tensor(np.asarray(action, dtype=np.float32)).reshape(1, -1)
        reward = 0.0
        for _ in range(self.frameskip):  # repeat the action, summing rewards, until the episode ends
            self._td.set("action", act)
            nxt = self._env.step(self._td)["next"]
            self._td = nxt.exclude("reward", "done", "terminated", "truncated")
            reward += float(nxt["reward"][0, 0])
            if bool(nxt["done"][0, 0]):
                break
        terminated, truncated = bool(nxt["terminated"][0, 0]), bool(nxt["truncated"][0, 0])
        self._ended = terminated or truncated
        return self._obs(nxt), reward, terminated, truncated, self._info(nxt)

    def render(self) -> np.ndarray | None:
        return self._env.render(0) if self.render_mode == "rgb_array" else None


def register_gym_envs() -> None:
    """Register ``UAVSearchTrack-v0`` with Gymnasium (idempotent)."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="uav_torchrl.envs.gym_env:UAVSearchTrackGym")
