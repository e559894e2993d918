"""Figures and pictures."""

from .episode import render_world, save_episode_picture

__all__ = ["render_world", "save_episode_picture"]
