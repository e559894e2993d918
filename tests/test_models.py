"""KAN actor with an embedded prior (Sec 3.5): compilation, exact prior at init, pykan equality."""

from __future__ import annotations

import copy

import pytest
import torch

from uav_torchrl.models import LeanKAN, build_prior_kan, parse_prior
from uav_torchrl.transforms import PolicyObservation

NAMES = PolicyObservation(12).feature_names
PHI_G, PHI_O = NAMES.index("phi_g"), NAMES.index("phi_o")


@pytest.fixture(scope="module")
def compiled():
    return build_prior_kan("phi_g - 10*phi_o", NAMES, extra_nodes=2, seed=0)


def test_prior_is_exact_at_initialisation(compiled):
    x = torch.randn(512, len(NAMES)) * 2
    prior = x[:, PHI_G] - 10 * x[:, PHI_O]
    assert torch.allclose(compiled(x)[:, 0], prior, atol=1e-5)
    assert torch.allclose(LeanKAN(compiled)(x)[:, 0], prior, atol=1e-5)
    assert [w[0] for w in compiled.width] == [len(NAMES), 3, 1]  # the prior's node plus 2 extra nodes


@pytest.mark.parametrize("expr", ["sin(phi_g) - 10*phi_o", "phi_g**2 + exp(-rho_o)"])
def test_other_priors_compile_exactly(expr):
    import sympy

    model = build_prior_kan(expr, NAMES)
    x = torch.rand(256, len(NAMES)) * 2 - 1
    fn = sympy.lambdify([sympy.Symbol(n) for n in NAMES], parse_prior(expr, NAMES), "numpy")
    ref = torch.tensor(fn(*x.T.double().numpy()), dtype=torch.float32)
    assert torch.allclose(LeanKAN(model)(x)[:, 0], ref, atol=1e-4)


def test_lean_equals_pykan_after_training_steps(compiled):
    lean = LeanKAN(compiled)
    opt = torch.optim.Adam(lean.parameters(), lr=0.05)
    x = torch.randn(256, len(NAMES))
    target = torch.randn(256, 1)
    for _ in range(5):
        opt.zero_grad()
        ((lean(x) - target) ** 2).mean().backward()
        opt.step()
    exported = lean.to_pykan()
    xq = torch.randn(300, len(NAMES)) * 1.5
    with torch.no_grad():
        assert float((exported(xq) - lean(xq)).abs().max()) <= 1e-5
        assert float((lean(xq)[:, 0] - (xq[:, PHI_G] - 10 * xq[:, PHI_O])).abs().max()) > 1e-3  # it learned


def test_gradients_reach_only_the_trainable_edges(compiled):
    lean = LeanKAN(compiled)
    lean(torch.randn(64, len(NAMES))).sum().backward()
    # layer 1: only the edges out of the 2 new nodes (0, 1) carry gradient; the prior's edge (2) none
    g1 = lean.layers[1].coef.grad
    assert float(g1[:2].abs().sum()) > 0 and float(g1[2].abs().sum()) == 0
    # layer 0: edges into the prior node (2) get none; at init the zero output layer blocks layer 0
    g0 = lean.layers[0].coef.grad
    assert float(g0[:, 2].abs().sum()) == 0
    assert not any(p.requires_grad for p in lean.buffers())


def test_lean_survives_deepcopy_and_is_a_module(compiled):
    lean = LeanKAN(compiled)
    twin = copy.deepcopy(lean)  # DDPGLoss deep-copies the actor for its target network
    x = torch.randn(4, len(NAMES))
    assert torch.equal(twin(x), lean(x))
    assert all(not n.startswith("_template") for n, _ in lean.named_parameters())
    assert lean(torch.randn(3, 5, len(NAMES))).shape == (3, 5, 1)  # any leading batch dims


@pytest.mark.parametrize(
    "expr,msg", [("phi_g - 10*phi_x", "unknown observation entries"), ("phi_g -* 2", "not a parseable")]
)
def test_bad_priors_are_named(expr, msg):
    with pytest.raises(ValueError, match=f"algo.prior=.*{msg}"):
        parse_prior(expr, NAMES)
