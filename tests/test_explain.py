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
    # the paper's KbDDPG (prior phi_g - 10 phi_o); the default's gate opens only after a first sighting
    assert run_module("uav_torchrl.train", "preset=paper", *SHORT, cwd=tmp_path / "run").returncode == 0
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


@pytest.mark.slow
def test_gated_actor_survives_its_checkpoint_and_explains_with_its_gate(tmp_path):
    import torch

    from uav_torchrl.algos import agent_from_checkpoint
    from uav_torchrl.algos.diagnostics import prior_action
    from uav_torchrl.explain import explain

    (tmp_path / "run").mkdir()
    train = [
        "algo.prior='phi_g - 10*phi_o'",
        "algo.correction_gate=search",
        "algo.actor_delay_frames=0",
        "batch_size=16",
    ]
    train += ["env=paper", "predict=paper", "state=paper", "state.search_flag=true"]  # 31 columns, `searching` last
    short = ["episodes=1", "env.max_steps=40", "warmup_frames=16", "final_eval_episodes=0", "eval_every=0"]
    assert run_module("uav_torchrl.train", *train, *short, cwd=tmp_path / "run").returncode == 0
    ckpt = str(tmp_path / "run" / "checkpoint.pt")
    agent = agent_from_checkpoint(ckpt, EnvConfig(max_steps=60))
    obs = torch.rand(64, 31) * 2 - 1
    obs[:, 28:] = (torch.rand(64, 3) < 0.5).float()  # the obstacle, target and searching flags
    torch.manual_seed(0)
    with torch.no_grad():  # whatever the loaded KAN holds, the rebuilt gate falls back on the prior
        for p in agent.actor.parameters():
            p.add_(0.5 * torch.randn_like(p))
        act = agent.actor.module(obs)
    on, pi0 = obs[:, 30] == 1, prior_action(obs, 12, 10.0, 1.0)
    assert torch.allclose(act[on], pi0[on], atol=1e-5)
    assert not torch.allclose(act[~on], pi0[~on], atol=1e-2)
    result = explain(ckpt, EnvConfig(max_steps=200), episodes=8, fit_worlds=4, out=tmp_path / "explain")
    assert result["gated_by"] == ["searching"]
    assert "while searching = 0; the prior otherwise" in (tmp_path / "explain" / "formula.txt").read_text()


def test_gate_open_states_are_those_with_every_gate_flag_off():
    """A gated actor's formula is fitted and checked only where its own network decides (the gate open)."""
    import torch

    from uav_torchrl.algos.factory import ActionBound

    bound = ActionBound(torch.nn.Linear(4, 1), -torch.ones(1), torch.ones(1), gate_columns=(2, 3))
    states = torch.tensor([[0.1, 0.2, 0.0, 0.0], [0.3, 0.4, 1.0, 0.0], [0.5, 0.6, 0.0, 1.0], [0.7, 0.8, 0.0, 0.0]])
    assert torch.equal(states[bound.gate_open(states)], states[[0, 3]])


def test_weight_simple_trades_the_simplest_function_for_the_best_fit():
    """explain.weight_simple is passed to pykan's suggest_symbolic: 1 keeps an edge at the simplest function (0),
    0 picks the best fit (sin for a sin-shaped spline)."""
    import torch
    from kan import KAN
    from kan.spline import curve2coef

    from uav_torchrl.explain import symbolic_fit

    def fitted(weight_simple):
        model = KAN(width=[1, 1], grid=10, k=3, seed=0, auto_save=False, save_act=True)
        layer = model.act_fun[0]
        x = torch.linspace(-1, 1, 200)[:, None]
        with torch.no_grad():
            layer.coef.copy_(curve2coef(x, torch.sin(3 * x)[:, :, None], layer.grid, layer.k))
            layer.scale_base.zero_()
            layer.scale_sp.fill_(1.0)
        return symbolic_fit(model, x, weight_simple=weight_simple)[0]

    best, simplest = fitted(0.0), fitted(1.0)
    assert best["function"] == "sin" and best["r2"] > 0.99
    assert simplest["function"] == "0"


def test_correction_map_reads_the_prior_from_the_window_columns_not_the_width(tmp_path, monkeypatch):
    """A density patch and the searching flag widen the state: pi0's window count must still be 12."""
    import torch

    from uav_torchrl import explain
    from uav_torchrl.transforms import state_feature_names

    names = state_feature_names(12, search=True, density_cells=4, searching=True)
    seen = []
    real = explain.prior_action
    monkeypatch.setattr(explain, "prior_action", lambda s, w, k, m: seen.append(w) or real(s, w, k, m))
    states = torch.randn(64, len(names))
    reference = explain.paper_prior_reference(names, 1.0)
    explain._plot_correction(lambda s: torch.zeros(len(s), 1), reference, states, names, tmp_path / "map.png")
    assert seen == [12, 12] and (tmp_path / "map.png").exists()


def test_correction_map_of_a_kbddpg_actor_is_measured_from_its_own_compiled_prior():
    """A sweep prior's 2*phi_s is the start, not learned correction (it was measured from the paper's)."""
    import torch
    from test_train import ALGO

    from uav_torchrl import explain
    from uav_torchrl.algos import make_actor, make_env
    from uav_torchrl.algos.checkpoint import TrainedAgent

    cfg = EnvConfig(sweep_cue=True)
    algo = {**ALGO, "prior": "phi_g - 10*phi_o + 2*phi_s"}
    actor = make_actor(algo, make_env(cfg, None, num_envs=1, seed=0))
    torch.manual_seed(0)
    with torch.no_grad():  # as if trained: the reference must not be the actor itself
        for p in actor.parameters():
            p.add_(0.5 * torch.randn_like(p))
    agent = TrainedAgent(actor, None, observed_env={"sweep_cue": True}, algo=algo)
    names = agent.state_names(cfg)
    states = torch.rand(256, len(names)) * 2 - 1
    col = {n: states[:, names.index(n)] for n in ("phi_g", "phi_o", "phi_s")}
    reference, label = explain.correction_reference(agent, "never-read.pt", cfg, names)
    expected = (col["phi_g"] - 10 * col["phi_o"] + 2 * col["phi_s"]).clamp(-1, 1)
    with torch.no_grad():
        torch.testing.assert_close(reference(states)[:, 0], expected, atol=1e-5, rtol=0)
        assert (actor.module(states)[:, 0] - expected).abs().max() > 1e-2
    assert "2*phi_s" in label
    paper = explain.paper_prior_reference(names, 1.0)(states)[:, 0]
    torch.testing.assert_close(paper, (col["phi_g"] - 10 * col["phi_o"]).clamp(-1, 1))
    kan = TrainedAgent(actor, None, observed_env={"sweep_cue": True}, algo={**algo, "name": "kan_ddpg"})
    assert "paper's prior" in explain.correction_reference(kan, "never-read.pt", cfg, names)[1]
