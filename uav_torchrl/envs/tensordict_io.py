"""The env's TensorDict interface: the observation, action, reward and done specs, and the TensorDict a reset or
a step emits.

A mixin of :class:`uav_torchrl.envs.search_track_env.UAVSearchTrackEnv`: it reads that env's tensors."""

from __future__ import annotations

import torch
from tensordict import TensorDict
from torchrl.data import Bounded, Categorical, Composite, Unbounded

#: Sec 3.4's r1 .. r4, then coverage (k5): beyond the paper (0 in it)
REWARD_TERMS = ("search", "tracking", "loss", "collision", "coverage")


class TensorDictIO:
    """The specs and the emitted TensorDicts of the batched env."""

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
        if cfg.sweep_cue:
            self.observation_spec["search_obs"] = real(1)
        if cfg.density_patch > 0:
            self.observation_spec["density_obs"] = real(cfg.density_cells)
        if cfg.action_accel:
            low = torch.tensor([-cfg.omega_max, -cfg.accel_max], device=dev).expand(n, 2)
        else:
            low = torch.tensor([-cfg.omega_max], device=dev).expand(n, 1)
        self.action_spec = Bounded(low=low, high=-low, shape=low.shape, device=dev)
        self.reward_spec = Unbounded(shape=(n, 1), device=dev)
        self.full_done_spec = Composite(done=flag(), terminated=flag(), truncated=flag(), shape=shape, device=dev)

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
        if self._sweep is not None:
            td.set("search_obs", self._sweep.bearing(st["sweep_wp"], st["uav_pos"], st["uav_theta"])[:, None])
        if self.config.density_patch > 0:
            td.set("density_obs", self._density_patch(st["uav_pos"], st["uav_theta"]))
        return td
