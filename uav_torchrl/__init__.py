"""uav-torchrl: UAV target search, tracking and re-localisation (Feng et al., Electronics 2025)."""

from . import config, experiment_config  # noqa: F401  (register the structured configs in Hydra's ConfigStore)
from .envs import EnvConfig, UAVSearchTrackEnv
from .envs.gym_env import register_gym_envs

register_gym_envs()

__all__ = ["EnvConfig", "UAVSearchTrackEnv"]
__version__ = "0.1.0"
