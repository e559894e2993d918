"""uav_torchrl.explain: the trained KAN actor read back as a formula."""

from __future__ import annotations

import pytest
import sympy
from conftest import run_module

from uav_torchrl.envs import EnvConfig

SHORT = ["episodes=1", "env.max_steps=40", "warmup_frames=10000", "final_eval_episodes=0", "eval_every=0"]


@pytest.mark.slow
def test_untrained_kbddpg_actor_reads_back_as_the_prior(tmp_path):
    from uav_torchrl.explain import explain

    (tmp_path / "run").mkdir()
    assert run_module("uav_torchrl.train", "algo=kbddpg", *SHORT, cwd=tmp_path / "run").returncode == 0
    out, ckpt = tmp_path / "explain", str(tmp_path / "run" / "checkpoint.pt")
    result = explain(ckpt, EnvConfig(max_steps=60), episodes=2, fit_worlds=1, out=out)
    phi_g, phi_o = sympy.symbols("phi_g phi_o")
    assert sympy.simplify(sympy.sympify(result["formula"]) - (phi_g - 10 * phi_o)) == 0
    assert result["agreement"]["max_abs_error"] < 1e-4
    actor, formula = result["suite"]["actor"], result["suite"]["formula"]
    assert actor["tracking_steps"]["mean"] == pytest.approx(formula["tracking_steps"]["mean"])
    for name in ("formula.txt", "formula.tex", "explain.json", "correction.png"):
        assert (out / name).stat().st_size > 0
    assert (out / "formula.txt").read_text().startswith("omega = clip(phi_g - 10*phi_o, -1, 1)")


@pytest.mark.slow
def test_explain_names_an_mlp_checkpoint(tmp_path):
    (tmp_path / "run").mkdir()
    (tmp_path / "x").mkdir()
    assert run_module("uav_torchrl.train", "algo=ddpg", *SHORT, cwd=tmp_path / "run").returncode == 0
    out = run_module("uav_torchrl.explain", f"checkpoint={tmp_path / 'run' / 'checkpoint.pt'}", cwd=tmp_path / "x")
    assert out.returncode != 0 and "checkpoint=" in out.stderr and "KAN actors" in out.stderr
