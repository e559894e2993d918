"""Environments: the batched TorchRL env, its config, and the Gymnasium wrapper."""

from .config import EnvConfig
from .search_track_env import REWARD_TERMS, UAVSearchTrackEnv, wrap_angle

__all__ = ["REWARD_TERMS", "EnvConfig", "UAVSearchTrackEnv", "wrap_angle"]
