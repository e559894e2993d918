"""The DDPG family: DDPG, KAN-DDPG, KbDDPG and DDPGfD (Sec 3.5, 4.4)."""

from .checkpoint import TrainedAgent, agent_from_checkpoint, check_same_config, load_checkpoint, save_checkpoint
from .factory import ALGOS, check_algo, make_actor, make_critic, make_env, make_exploration, make_loss

__all__ = [
    "ALGOS",
    "TrainedAgent",
    "agent_from_checkpoint",
    "check_algo",
    "check_same_config",
    "load_checkpoint",
    "make_actor",
    "make_critic",
    "make_env",
    "make_exploration",
    "make_loss",
    "save_checkpoint",
]
