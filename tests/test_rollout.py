"""The main job (Hydra rollout) end to end, and its bad-input errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch
from conftest import run_module

from uav_torchrl.baselines import PriorPolicy, prior_expression
from uav_torchrl.envs import UAVSearchTrackEnv
from uav_torchrl.policies import make_policy
from uav_torchrl.rollout import run_episodes

ROOT = Path(__file__).resolve().parent.parent


def test_prior_policy_formula_and_clipping():
    pol = PriorPolicy(k_p=10.0, omega_max=1.0)
    from tensordict import TensorDict

    td = TensorDict(
        {
            "target_obs": torch.tensor([[5.0, 0.3], [5.0, 0.3], [12.0, 0.0]]),
            "obstacle_obs": torch.tensor([[12.0, 0.0], [4.0, 0.02], [3.0, -0.5]]),
        },
        batch_size=[3],
    )
    omega = pol(td)["action"].squeeze(1)
    assert torch.allclose(omega, torch.tensor([0.3, 0.3 - 0.2, 1.0]))  # last: 0 + 5 clipped to 1
    import sympy

    phi_g, phi_o = sympy.symbols("phi_g phi_o")
    assert sympy.simplify(prior_expression(10.0) - (phi_g - 10 * phi_o)) == 0


def test_run_episodes_metrics_are_consistent(tmp_path):
    env = UAVSearchTrackEnv(num_envs=4, seed=0, max_steps=60)
    m = run_episodes(env, make_policy("prior", env.config), tmp_path)
    assert m["episodes"] == 4
    assert 0 <= m["collision_rate"] <= 1 and 0 <= m["coverage"] <= 1
    assert 0 <= m["tracking_steps"] <= m["episode_length"] <= 60
    assert (tmp_path / "episode_0.png").exists()


def test_unknown_policy_is_named():
    env = UAVSearchTrackEnv(num_envs=1, seed=0)
    with pytest.raises(ValueError, match="policy='wander'"):
        make_policy("wander", env.config)


@pytest.mark.slow
def test_hydra_main_job_writes_metrics_and_picture(tmp_path):
    out = run_module("uav_torchrl.rollout", "num_envs=4", "env.max_steps=80", "env.size=100", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "collision_rate" in out.stdout
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["config"]["env"]["size"] == 100 and metrics["metrics"]["episodes"] == 4
    assert (tmp_path / "episode_0.png").stat().st_size > 10_000


@pytest.mark.slow
def test_hydra_bad_config_value_is_named(tmp_path):
    out = run_module("uav_torchrl.rollout", "env.alpha=3", cwd=tmp_path)
    assert out.returncode != 0
    assert "env.alpha=3" in out.stderr
