"""KAN actor with an embedded prior policy (Sec 3.5, Fig 4): compile, extend, and a lean twin.

``build_prior_kan`` compiles the symbolic prior (a sympy expression over named observation entries)
into a pykan ``MultKAN`` with ``kan.compiler.kanpiler`` and extends it by ``extra_nodes`` hidden nodes
(paper: 2). The compiled prior edges stay symbolic and fixed; the new nodes' edges get a trainable
B-spline branch, zero on the edges into the next layer, so at initialisation the network computes
pi = pi0 + delta_pi with delta_pi = 0 exactly.

pykan evaluates symbolic edges in a Python loop over edges; :class:`LeanKAN` loads such a model and
evaluates the same function with the B-spline branch vectorised per layer and the symbolic edges
grouped by function (one tensor op per function), and writes its trained parameters back into a
pykan model (``to_pykan``) for ``plot()`` / ``auto_symbolic()``.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import sympy
import torch
from torch import nn


def parse_prior(expr: str | sympy.Expr, feature_names: Sequence[str]) -> sympy.Expr:
    """The prior as a sympy expression; one ``ValueError`` naming ``algo.prior`` if it does not parse or
    uses names that are not observation entries."""
    if isinstance(expr, str):
        try:
            parsed = sympy.sympify(expr, locals={n: sympy.Symbol(n) for n in feature_names})
        except (sympy.SympifyError, SyntaxError, TypeError) as err:
            raise ValueError(f"algo.prior={expr!r}: not a parseable expression ({err})") from err
    else:
        parsed = expr
    if not isinstance(parsed, sympy.Expr):
        raise ValueError(f"algo.prior={expr!r}: not an expression")
    unknown = sorted(str(s) for s in parsed.free_symbols if str(s) not in set(feature_names))
    if unknown:
        raise ValueError(
            f"algo.prior={str(expr)!r}: unknown observation entries {unknown}; known: {list(feature_names)}"
        )
    return parsed


def build_prior_kan(
    expr: str | sympy.Expr, feature_names: Sequence[str], extra_nodes: int = 2, grid: int = 5, k: int = 3, seed: int = 0
):  # -> kan.MultKAN
    """Compile ``expr`` over ``feature_names`` and extend the first hidden layer by ``extra_nodes``."""
    from kan.compiler import kanpiler

    parsed = parse_prior(expr, feature_names)
    torch.manual_seed(seed)
    model = kanpiler([sympy.Symbol(n) for n in feature_names], parsed, grid=grid, k=k, auto_save=False)
    model.save_act = False  # else DDPGLoss's deepcopy fails after a forward
    model.auto_save = False
    if model.depth == 1:
        model.expand_depth()  # an identity layer after the compiled one: room for hidden nodes
    if extra_nodes > 0:
        model.expand_width(1, extra_nodes)  # new nodes are prepended to hidden layer 1
        new = slice(0, extra_nodes)
        into, out_of = model.act_fun[0], model.act_fun[1]
        with torch.no_grad():
            into.mask[:, new] = 1.0  # trainable B-spline edges into the new nodes (pykan's random init)
            out_of.mask[new, :] = 1.0  # and out of them, zero at init: the output is the prior's
            out_of.coef[new] = 0.0
            out_of.scale_base[new] = 0.0
    return model


class _LeanLayer(nn.Module):
    """One KAN layer: masked B-spline + base edges (vectorised) plus grouped fixed symbolic edges, then
    pykan's multiplication nodes: after the first ``dim_sum`` (sum) subnodes, each next ``arity`` subnodes
    are multiplied into one node (``mult_arity``, empty for a sum-only layer)."""

    def __init__(
        self, act, sym, subnode_scale, subnode_bias, node_scale, node_bias, dim_sum: int, mult_arity: Sequence[int] = ()
    ) -> None:
        super().__init__()
        self.dim_sum, self.mult_arity = int(dim_sum), tuple(int(a) for a in mult_arity)
        self.k = int(act.k)
        self.base_fun = act.base_fun
        self.register_buffer("grid", act.grid.detach().clone())
        self.coef = nn.Parameter(act.coef.detach().clone())
        self.scale_base = nn.Parameter(act.scale_base.detach().clone())
        self.scale_sp = nn.Parameter(act.scale_sp.detach().clone())
        self.register_buffer("mask", act.mask.detach().clone())
        self._fast: bool | None = None  # closed-form bases apply (decided on the first call)
        for name, p in (
            ("subnode_scale", subnode_scale),
            ("subnode_bias", subnode_bias),
            ("node_scale", node_scale),
            ("node_bias", node_bias),
        ):
            self.register_buffer(name, p.detach().clone())  # fixed: the prior's node transforms
        # group the symbolic edges by function: one evaluation per function over all its edges
        self.groups: list[tuple[str, object]] = []
        affine, smask = sym.affine.detach(), sym.mask.detach()
        by_name: dict[str, list[tuple[int, int]]] = {}
        for j in range(sym.out_dim):
            for i in range(sym.in_dim):
                name = sym.funs_name[j][i]
                if name != "0" and float(smask[j, i]) != 0.0:
                    by_name.setdefault(name, []).append((j, i))
        for g, (name, edges) in enumerate(sorted(by_name.items())):
            j_idx = torch.tensor([e[0] for e in edges])
            i_idx = torch.tensor([e[1] for e in edges])
            self.register_buffer(f"sym_j{g}", j_idx)
            self.register_buffer(f"sym_i{g}", i_idx)
            self.register_buffer(f"sym_affine{g}", affine[j_idx, i_idx].clone())  # [E, 4]: a, b, c, d
            self.register_buffer(f"sym_mask{g}", smask[j_idx, i_idx].clone())
            self.groups.append((name, sym.funs[edges[0][0]][edges[0][1]]))
        self.out_dim = int(sym.out_dim)

    def _load_from_state_dict(self, *args, **kwargs) -> None:  # a loaded grid is checked again
        self._fast = None
        super()._load_from_state_dict(*args, **kwargs)

    def _uniform_cubic(self) -> bool:
        """Whether every input's grid is uniform and k = 3 (pykan's default): closed-form bases apply."""
        if self.k != 3:
            return False
        step = self.grid[:, 1:] - self.grid[:, :-1]
        return bool(torch.allclose(step, step[:, :1].expand_as(step), rtol=1e-5, atol=1e-6) and (step > 0).all())

    def _b_splines(self, x: torch.Tensor) -> torch.Tensor:
        """B-spline bases [batch, in, G + k]: closed form on a uniform cubic grid, else Cox-de Boor.

        The bases depend on the input only, so without an input gradient they are built outside autograd
        (the spline parameters' gradients flow through the einsum with ``coef``)."""
        if self._fast is None:
            self._fast = self._uniform_cubic()
        if not self._fast:
            return self._cox_de_boor(x)
        with torch.set_grad_enabled(torch.is_grad_enabled() and x.requires_grad):
            return self._uniform_cubic_bases(x)

    def _uniform_cubic_bases(self, x: torch.Tensor) -> torch.Tensor:
        """Uniform cubic B-splines: in interval i (t in [0, 1)) the nonzero bases B_{i-3} .. B_i are
        (1-t)^3/6, (3t^3 - 6t^2 + 4)/6, (-3t^3 + 3t^2 + 3t + 1)/6, t^3/6; zero outside the grid."""
        grid = self.grid
        n_int = grid.shape[1] - 1  # G + 2k intervals
        u = (x - grid[:, 0]) / (grid[:, 1] - grid[:, 0])
        inside = (u >= 0) & (u < n_int)
        idx = u.detach().floor().clamp(0, n_int - 1)
        t = u - idx
        t2 = t * t
        t3 = t2 * t
        w = torch.stack(((1 - t) ** 3, 3 * t3 - 6 * t2 + 4, -3 * t3 + 3 * t2 + 3 * t + 1, t3), dim=-1)
        w = w * (inside.to(x.dtype) / 6)[..., None]
        pos = idx.long()[..., None] + torch.arange(4, device=x.device)  # basis j sits at j + 3
        out = torch.zeros((*x.shape, n_int + 3), dtype=x.dtype, device=x.device).scatter(-1, pos, w)
        return out[..., 3 : 3 + n_int - self.k]

    def _cox_de_boor(self, x: torch.Tensor) -> torch.Tensor:
        """B-spline bases [batch, in, G + k] by the Cox-de Boor recursion (as pykan's B_batch)."""
        grid = self.grid[None]  # [1, in, G + 2k + 1]
        xs = x[:, :, None]
        value = ((xs >= grid[:, :, :-1]) & (xs < grid[:, :, 1:])).to(x.dtype)
        for p in range(1, self.k + 1):
            left = (xs - grid[:, :, : -(p + 1)]) / (grid[:, :, p:-1] - grid[:, :, : -(p + 1)])
            right = (grid[:, :, p + 1 :] - xs) / (grid[:, :, p + 1 :] - grid[:, :, 1:-p])
            value = left * value[:, :, :-1] + right * value[:, :, 1:]
        return torch.nan_to_num(value)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        # sum_i mask_ij (scale_base_ij b(x_i) + scale_sp_ij sum_c coef_ijc B_c(x_i)) as two matmuls
        bases = self._b_splines(x)  # [batch, in, C]
        w_sp = (self.coef * (self.mask * self.scale_sp)[:, :, None]).transpose(1, 2)  # [in, C, out]
        y = bases.flatten(1) @ w_sp.reshape(-1, w_sp.shape[-1]) + self.base_fun(x) @ (self.mask * self.scale_base)
        for g, (_, fun) in enumerate(self.groups):
            i_idx, j_idx = getattr(self, f"sym_i{g}"), getattr(self, f"sym_j{g}")
            aff, m = getattr(self, f"sym_affine{g}"), getattr(self, f"sym_mask{g}")
            z = aff[:, 2] * fun(aff[:, 0] * x[:, i_idx] + aff[:, 1]) + aff[:, 3]
            y = y.index_add(1, j_idx, m * z)
        y = self.subnode_scale * y + self.subnode_bias
        if self.mult_arity:  # MultKAN.forward: products of consecutive subnodes after the sum nodes
            products, at = [], self.dim_sum
            for arity in self.mult_arity:
                products.append(y[:, at : at + arity].prod(dim=1, keepdim=True))
                at += arity
            y = torch.cat([y[:, : self.dim_sum], *products], dim=1)
        return self.node_scale * y + self.node_bias


def _mult_arities(model, layer: int) -> list[int]:
    """The arity of each multiplication node of ``model``'s layer ``layer`` (pykan keeps one int for all
    nodes when ``mult_homo``, else a list per layer); [] for a layer of sum nodes."""
    count = int(model.width[layer][1])
    if count == 0:
        return []
    if model.mult_homo:
        return [int(model.mult_arity)] * count
    return [int(a) for a in model.mult_arity[layer]]


class LeanKAN(nn.Module):
    """Vectorised twin of a pykan ``MultKAN`` (what the compiler builds; a prior with a product, such as
    ``phi_o*target_visible``, compiles into multiplication nodes)."""

    def __init__(self, model) -> None:
        super().__init__()
        # kept outside the module tree (a tuple is not registered): its parameters are not ours
        self._template = (copy.deepcopy(model),)
        self.input_id = model.input_id.detach().clone().long()
        self.layers = nn.ModuleList(
            _LeanLayer(
                model.act_fun[li],
                model.symbolic_fun[li],
                model.subnode_scale[li],
                model.subnode_bias[li],
                model.node_scale[li],
                model.node_bias[li],
                dim_sum=int(model.width[li + 1][0]),
                mult_arity=_mult_arities(model, li + 1),
            )
            for li in range(model.depth)
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        shape = x.shape[:-1]
        x = x.reshape(-1, x.shape[-1])[:, self.input_id]  # pykan wants 2-D input
        for layer in self.layers:
            x = layer(x)
        return x.reshape(*shape, x.shape[-1])

    def to_pykan(self):  # -> kan.MultKAN
        """A pykan model with this network's (trained) spline parameters, for plot() / auto_symbolic()."""
        model = copy.deepcopy(self._template[0])
        with torch.no_grad():
            for act, layer in zip(model.act_fun, self.layers, strict=True):
                act.coef.copy_(layer.coef)
                act.scale_base.copy_(layer.scale_base)
                act.scale_sp.copy_(layer.scale_sp)
        return model
