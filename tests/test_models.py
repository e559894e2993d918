"""KAN actor with an embedded prior (Sec 3.5): compilation, exact prior at init, pykan equality."""

from __future__ import annotations

import copy

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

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


@pytest.mark.parametrize(
    "expr",
    [
        "phi_g - 10*phi_o + 10*phi_o*target_visible",  # a multiplication node beside sum nodes
        "phi_g*phi_o*target_visible + rho_g*rho_o",  # two multiplication nodes of arity 3 and 2, no sum node
        "phi_g - 10*phi_o + 10*phi_o*target_visible*sqrt(rho_o)",  # the tracking avoidance
    ],
)
def test_priors_with_products_compile_into_multiplication_nodes_that_lean_evaluates(expr):
    import sympy

    model = build_prior_kan(expr, NAMES)
    assert model.width[1][1] >= 1  # the compiler built multiplication nodes
    x = torch.rand(256, len(NAMES)) * 4 - 2
    ranges = [NAMES.index("rho_g"), NAMES.index("rho_o")]
    x[:, ranges] = x[:, ranges].abs()  # ranges are >= 0 (a sqrt prior)
    fn = sympy.lambdify([sympy.Symbol(n) for n in NAMES], parse_prior(expr, NAMES), "numpy")
    ref = torch.tensor(fn(*x.T.double().numpy()), dtype=torch.float32)
    lean = LeanKAN(model)
    assert torch.allclose(lean(x)[:, 0], ref, atol=1e-4)
    with torch.no_grad():  # trained splines (random coefficients): still pykan's function, products included
        for layer in lean.layers:
            layer.coef.normal_()
            layer.scale_base.normal_()
        exported = lean.to_pykan()
        assert float((exported(x) - lean(x)).abs().max()) <= 1e-4
        assert float((lean(x)[:, 0] - ref).abs().max()) > 1e-2


def test_lean_evaluates_homogeneous_multiplication_nodes_as_pykan():
    """pykan keeps one arity for every multiplication node when ``mult_homo`` (a KAN built by hand, not compiled)."""
    from kan import MultKAN

    torch.manual_seed(0)
    model = MultKAN(width=[3, [1, 2], 1], mult_arity=2, auto_save=False, save_act=False)
    assert model.mult_homo
    x = torch.randn(64, 3)
    with torch.no_grad():
        assert float((model(x) - LeanKAN(model)(x)).abs().max()) <= 1e-5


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


@settings(max_examples=30, deadline=None)
@given(scale=st.floats(0.1, 5.0), shift=st.floats(-3.0, 3.0), seed=st.integers(0, 2**16))
def test_closed_form_cubic_bases_equal_cox_de_boor(compiled, scale, shift, seed):
    layer = LeanKAN(compiled).layers[0]
    assert layer._uniform_cubic()
    x = torch.randn(64, layer.grid.shape[0], generator=torch.Generator().manual_seed(seed)) * scale + shift
    torch.testing.assert_close(layer._uniform_cubic_bases(x), layer._cox_de_boor(x), atol=2e-6, rtol=0)
    x.requires_grad_(True)  # with an input gradient the bases stay in the graph, d/dx as the recursion's
    g_fast = torch.autograd.grad(layer._b_splines(x).pow(2).sum(), x)[0]
    g_ref = torch.autograd.grad(layer._cox_de_boor(x).pow(2).sum(), x)[0]
    torch.testing.assert_close(g_fast, g_ref, atol=1e-4, rtol=1e-4)


def test_non_uniform_grid_falls_back_to_the_recursion(compiled):
    lean = LeanKAN(compiled)
    layer = lean.layers[0]
    state = lean.state_dict()
    grid = state["layers.0.grid"].clone()
    grid[:, 5] += 0.05  # one knot moved: no longer uniform
    state["layers.0.grid"] = grid
    lean.load_state_dict(state)
    x = torch.randn(32, layer.grid.shape[0])
    assert not layer._uniform_cubic()
    torch.testing.assert_close(layer._b_splines(x), layer._cox_de_boor(x))
    assert layer._fast is False
