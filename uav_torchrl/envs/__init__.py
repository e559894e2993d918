"""Environments: the batched TorchRL env, its config, and the Gymnasium wrapper."""

from .checks import api_test, seed_test
from .config import EnvConfig
from .search_track_env import REWARD_TERMS, UAVSearchTrackEnv, wrap_angle

__all__ = ["REWARD_TERMS", "EnvConfig", "UAVSearchTrackEnv", "api_test", "seed_test", "wrap_angle"]
