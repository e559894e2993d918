"""An exponential moving average of the actor's weights, the policy a run hands on (beyond the paper).

DDPG's last actor is one draw from a policy that keeps wandering with the critic's noisy gradient (the periodic suite
evaluations move by tens of tracking steps and 0.05-0.10 search success between readings). Averaging the weights
over the last updates (Polyak averaging of the policy, as in Nikishin et al. 2018 for SAC/DDPG) keeps what the
updates agree on. With decay d the average after each update is

    theta_avg <- d theta_avg + (1 - d) theta,

a memory of about 1 / (1 - d) updates (d = 0.9998: 5,000 updates, 10 one-world episodes of 500 steps). Training
itself (collection, the loss, the target networks) never reads the average.
"""

from __future__ import annotations

import copy

import torch


def make_average(actor: torch.nn.Module, decay: float) -> torch.nn.Module | None:
    """A copy of ``actor`` to average into, or None when ``decay`` is 0 (``algo.actor_average`` off)."""
    if decay == 0:
        return None
    average = copy.deepcopy(actor)
    average.requires_grad_(False)
    return average


@torch.no_grad()
def update_average(average: torch.nn.Module, actor: torch.nn.Module, decay: float) -> None:
    """theta_avg <- decay theta_avg + (1 - decay) theta for every floating parameter and buffer (masks, grids and
    other buffers the updates never change stay equal to the actor's)."""
    mine, theirs = average.state_dict(keep_vars=True), actor.state_dict(keep_vars=True)
    for key, value in mine.items():
        if value.is_floating_point():
            value.lerp_(theirs[key].detach(), 1.0 - decay)
