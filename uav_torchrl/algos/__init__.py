"""The DDPG family: DDPG, KAN-DDPG, KbDDPG and DDPGfD (Sec 3.5, 4.4)."""

from .factory import ALGOS, check_algo, make_actor, make_critic, make_env, make_exploration, make_loss

__all__ = ["ALGOS", "check_algo", "make_actor", "make_critic", "make_env", "make_exploration", "make_loss"]
