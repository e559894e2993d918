"""Spatial information entropy (Sec 3.2): the O(R^2) update equals the direct O(M^2) formula."""

from __future__ import annotations

import math

import torch
from conftest import empty_env
from hypothesis import given, settings
from hypothesis import strategies as st


def direct_entropy_run(positions: torch.Tensor, size: int, radius: float, alpha: float) -> list[float]:
    """Independent reference: Phi_0 = 1/A, Phi_t = (1-a) Phi_{t-1} + a/A_r J_r, H = -sum Phi log Phi."""
    xs = torch.arange(size, dtype=torch.float64)
    gx, gy = torch.meshgrid(xs, xs, indexing="ij")
    phi = torch.full((size, size), 1.0 / (size * size), dtype=torch.float64)
    out = []
    for x, y in positions.tolist():
        j = ((gx - x) ** 2 + (gy - y) ** 2 <= radius**2).to(torch.float64)
        phi = (1 - alpha) * phi + alpha / j.sum() * j
        out.append(float(-(torch.special.xlogy(phi, phi)).sum()))
    return out


def wander(td, g: torch.Generator, size: int) -> torch.Tensor:
    """Random heading rate, but steer back to the centre when near the border (episode never ends)."""
    pos, heading = td["uav_position"], td["uav_heading"][:, 0]
    rel = (size - 1) / 2 - pos
    back = torch.remainder(torch.atan2(rel[:, 1], rel[:, 0]) - heading + math.pi, 2 * math.pi) - math.pi
    far = rel.abs().max(dim=1).values > size / 2 - 12
    rand = torch.rand(len(pos), generator=g) * 2 - 1
    return torch.where(far, back.clamp(-1, 1), rand)[:, None]


def run_env(alpha: float, steps: int, seed: int = 3, size: int = 125):
    env = empty_env(seed=seed, alpha=alpha, size=size, max_steps=steps)
    td = env.reset()
    g = torch.Generator().manual_seed(seed)
    pos, ent = [], []
    for _ in range(steps):
        td["action"] = wander(td, g, size)
        td = env.step(td)["next"]
        assert not td["terminated"].any()
        pos.append(td["uav_position"][0])
        ent.append(float(td["entropy"][0, 0]))
    return env, torch.stack(pos).double(), ent


def test_incremental_entropy_matches_direct_formula_over_500_steps():
    env, pos, ent = run_env(alpha=0.015, steps=500)
    ref = direct_entropy_run(pos, 125, 12.0, 0.015)
    assert max(abs(a - b) for a, b in zip(ent, ref, strict=True)) <= 1e-6
    assert ent[0] < math.log(125 * 125)  # the first update concentrates mass: H drops below log A


def test_renormalisation_path_stays_exact():
    # alpha = 0.06: the scale (1 - alpha)^t falls below 1e-6 after ~220 steps and is folded back
    env, pos, ent = run_env(alpha=0.06, steps=400, size=60)
    ref = direct_entropy_run(pos, 60, 12.0, 0.06)
    assert max(abs(a - b) for a, b in zip(ent, ref, strict=True)) <= 1e-6
    assert abs(float(env._info.density().sum()) - 1.0) < 1e-9


def test_alpha_edge_cases():
    _, _, ent0 = run_env(alpha=0.0, steps=20, size=60)
    assert all(abs(h - math.log(3600)) < 1e-9 for h in ent0)  # nothing ever changes
    env, pos, ent1 = run_env(alpha=1.0, steps=20, size=60)
    ref = direct_entropy_run(pos, 60, 12.0, 1.0)  # Phi_t = J_r / A_r: H = log A_r
    assert max(abs(a - b) for a, b in zip(ent1, ref, strict=True)) <= 1e-9


def test_search_reward_is_k1_times_entropy_change():
    env = empty_env(seed=5)
    td = env.reset()
    h_prev = float(td["entropy"][0, 0])
    for _ in range(30):
        td["action"] = torch.tensor([[0.3]])
        td = env.step(td)["next"]
        h = float(td["entropy"][0, 0])
        assert abs(float(td["reward_terms", "search"][0, 0]) - 200.0 * (h - h_prev)) < 1e-3
        h_prev = h


@settings(max_examples=15, deadline=None)
@given(alpha=st.floats(0.0, 1.0), seed=st.integers(0, 10_000), steps=st.integers(1, 60))
def test_density_sums_to_one_and_entropy_bounded(alpha, seed, steps):
    env = empty_env(seed=seed, alpha=alpha, size=40)
    td = env.reset()
    g = torch.Generator().manual_seed(seed)
    for _ in range(steps):
        td["action"] = wander(td, g, 40)
        td = env.step(td)["next"]
        assert not td["terminated"].any()
        assert float(td["entropy"][0, 0]) <= math.log(40 * 40) + 1e-9
    phi = env._info.density()
    assert abs(float(phi.sum()) - 1.0) < 1e-9
    assert float(phi.min()) >= 0.0
    direct = float(-(torch.special.xlogy(phi, phi)).sum())
    assert abs(direct - float(td["entropy"][0, 0])) < 1e-9
