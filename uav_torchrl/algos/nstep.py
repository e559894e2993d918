"""n-step transitions for the critic's TD target (beyond the paper; the paper uses 1-step DDPG).

Why not TorchRL's ``MultiStep`` postproc: it shifts the ``next`` observation to t + n but keeps
``("next", "terminated")`` of step t, so a window that ends in a collision bootstraps from the terminal
state. Here every ``next`` entry, done flags included, is taken from the window's last step, and
``steps_to_next_obs`` (read by TorchRL's TD0 estimator: gamma ** k) is stored with the transition:

    R_t = sum_{i<k} gamma^i r_{t+i},   target = R_t + gamma^k (1 - terminated_{t+k-1}) Q'(s_{t+k}, pi'(s_{t+k}))

with k = min(n, steps to the episode's end, steps left in the collected batch).
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase

STEPS_KEY = "steps_to_next_obs"


def n_step_transitions(data: TensorDictBase, gamma: float, n: int) -> TensorDictBase:
    """Rewrite a ``[worlds, time]`` batch of transitions into n-step ones (a new tensordict; ``data`` is
    left as it is). ``n = 1`` returns ``data`` with ``steps_to_next_obs = 1``."""
    if data.ndim != 2:
        raise ValueError(f"n_step_transitions: expected [worlds, time] data, got batch_size {tuple(data.shape)}")
    if n < 1:
        raise ValueError(f"algo.n_step={n}: must be an integer >= 1")
    worlds, steps = data.shape
    nxt = data.get("next")
    reward = nxt.get("reward")  # [W, T, 1]
    done = nxt.get("done").reshape(worlds, steps)
    t = torch.arange(steps, device=reward.device).expand(worlds, steps)
    end = t.clone()  # index of the window's last step
    alive = ~done  # the window may extend past its current last step
    summed = reward.clone()
    discount = 1.0
    for k in range(1, n):
        discount *= gamma
        idx = t + k
        ok = alive & (idx < steps)
        idx_c = idx.clamp(max=steps - 1)
        summed = summed + torch.where(ok[..., None], discount * reward.gather(1, idx_c[..., None]), 0.0)
        end = torch.where(ok, idx, end)
        alive = ok & ~done.gather(1, idx_c)
    out = data.clone(False)
    shifted = nxt.exclude("reward").gather(1, end)
    shifted.set("reward", summed)
    out.set("next", shifted)
    out.set(STEPS_KEY, (end - t + 1).to(reward.dtype)[..., None])
    return out
