"""``algo.spline_grid`` (beyond the paper): the bearings' B-spline grid on [-pi, pi] instead of [-1, 1]."""

from __future__ import annotations

import math

import pytest
import torch
from test_train import ALGO as TRAIN_ALGO

from uav_torchrl.algos import make_actor, make_env
from uav_torchrl.envs import EnvConfig
from uav_torchrl.models import LeanKAN, build_prior_kan, stretch_angle_grids
from uav_torchrl.transforms.state import state_feature_names

NAMES = state_feature_names(12, search=True)
PRIOR = "phi_g - 10*phi_o + 2*phi_s"


def _lean(spline_grid: str) -> LeanKAN:
    return LeanKAN(stretch_angle_grids(build_prior_kan(PRIOR, NAMES, seed=3), NAMES, spline_grid))


def test_angles_scale_the_bearing_rows_by_pi_and_leave_the_rest():
    unit, angles = _lean("unit").layers[0].grid, _lean("angles").layers[0].grid
    for i, name in enumerate(NAMES):
        want = unit[i] * math.pi if name.startswith("phi_") else unit[i]
        assert torch.allclose(angles[i], want), name
    assert float(angles[NAMES.index("phi_s"), 3]) == pytest.approx(-math.pi)  # interior starts at -pi (k = 3)
    assert float(angles[NAMES.index("phi_s"), -4]) == pytest.approx(math.pi)


def test_the_prior_is_unchanged_and_a_far_bearing_gets_a_trainable_edge():
    unit, angles = _lean("unit"), _lean("angles")
    x = torch.randn(64, len(NAMES), generator=torch.Generator().manual_seed(0)) * 2
    assert torch.allclose(unit(x), angles(x), atol=1e-6)  # new nodes start at zero: pi = pi0 either way
    far = torch.zeros(1, len(NAMES))
    far[0, NAMES.index("phi_s")] = -2.5  # beyond [-1, 1]'s cubic support, which ends at -2.2
    i = NAMES.index("phi_s")
    grads = {}
    for name, net in (("unit", unit), ("angles", angles)):
        layer = net.layers[0]
        layer.coef.grad = None
        layer(far[:, net.input_id])[0, :2].sum().backward()  # the 2 new hidden nodes (prepended)
        grads[name] = layer.coef.grad[i, :2].abs().sum()
    assert float(grads["unit"]) == 0.0 and float(grads["angles"]) > 0.0


def test_the_key_reaches_the_actor_and_an_mlp_refuses_it():
    env = make_env(EnvConfig(max_steps=10, sweep_cue=True), None, num_envs=1, seed=0)
    algo = {**TRAIN_ALGO, "prior": PRIOR}
    unit = make_actor({**algo, "spline_grid": "unit"}, env).module.net.layers[0].grid
    angles = make_actor({**algo, "spline_grid": "angles"}, env).module.net.layers[0].grid
    i = NAMES.index("phi_g")
    assert torch.allclose(angles[i], unit[i] * math.pi) and torch.equal(angles[0], unit[0])
    with pytest.raises(ValueError, match=r"^algo.spline_grid='angles': KAN actors only"):
        make_actor({**TRAIN_ALGO, "name": "ddpg", "spline_grid": "angles"}, env)
    with pytest.raises(ValueError, match=r"^algo.spline_grid='wide'"):
        stretch_angle_grids(build_prior_kan(PRIOR, NAMES), NAMES, "wide")
