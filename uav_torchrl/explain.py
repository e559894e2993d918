"""What did the agent learn? ``python -m uav_torchrl.explain checkpoint=PATH`` reads a trained KAN actor back
as a formula.

The KbDDPG (or KAN-DDPG) actor is converted to pykan (``LeanKAN.to_pykan``); every trainable B-spline edge
is replaced by the best-fitting function of a documented library (pykan's ``suggest_symbolic`` on the
activations the actor produces on the fixed suite's states; an edge whose output is constant 0 there is set
to 0), while the edges of the compiled prior stay the prior's. The resulting formula (sympy, LaTeX, plain
text) is checked against the actor on held-out suite states (R^2, max |error|) and flown as a policy on the
fixed evaluation suite beside the actor itself. Also written: pykan's network plot and a plot of the learned
correction pi - pi0 over the two inputs it depends on most (pi0: a KbDDPG actor's own start, whatever prior was
compiled into it; the paper's prior for KAN-DDPG). On an untrained KbDDPG actor the formula is the prior,
clip(phi_g - 10 phi_o).
"""

from __future__ import annotations

import contextlib
import copy
import io
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import hydra
import numpy as np
import sympy
import torch
from omegaconf import DictConfig
from tensordict.nn import TensorDictModule
from torch import nn

from uav_torchrl.algos import agent_from_checkpoint
from uav_torchrl.algos.checkpoint import TrainedAgent
from uav_torchrl.algos.diagnostics import _rollout, prior_action
from uav_torchrl.algos.factory import OBS, ActionBound, action_bound_of
from uav_torchrl.config import ExplainConfig, run_keys
from uav_torchrl.envs import EnvConfig
from uav_torchrl.files import atomic_write, pyplot, save_figure, write_json
from uav_torchrl.models import LeanKAN
from uav_torchrl.schema import plain_config, validate_config

CONF_DIR = str(Path(__file__).resolve().parent.parent / "conf")
#: candidate functions per edge (pykan's SYMBOLIC_LIB names): affine, low powers, the common saturations
LIBRARY = ("0", "x", "x^2", "x^3", "sin", "tanh", "exp", "abs", "gaussian")
MAX_FIT_STATES = 512  # states the edges are fitted on (pykan's parameter grid search scales with them)
ZERO_STD = 1e-6  # an edge whose output varies less than this on the states is taken as 0
WEIGHT_SIMPLE = 0.8  # pykan's default complexity weight of suggest_symbolic (explain.weight_simple)


def _kan_of(agent: TrainedAgent, checkpoint: str):
    """(the ActionBound, a pykan copy of its KAN) of a KAN actor; one ValueError naming ``checkpoint`` otherwise."""
    bound = action_bound_of(agent.actor)
    if bound is None:
        raise ValueError(f"checkpoint={checkpoint!r}: explain reads KAN actors (kbddpg, kan_ddpg), not an MLP actor")
    net = bound.net
    model = net.to_pykan() if isinstance(net, LeanKAN) else copy.deepcopy(net.kan)
    return bound, model


def symbolic_fit(
    model, states: torch.Tensor, library=LIBRARY, weight_simple: float = WEIGHT_SIMPLE
) -> list[dict[str, Any]]:
    """Fix every trainable edge of the pykan ``model`` to its best library function on ``states``; returns a
    row per edge (layer, in, out, function, r2). ``weight_simple`` is pykan's trade-off in ``suggest_symbolic``
    between a function's complexity and its fit (1: simplest, 0: best fit)."""
    model.save_act = True
    with torch.no_grad():
        model(states)
    rows = []
    for layer in range(len(model.width_in) - 1):
        sym, act = model.symbolic_fun[layer], model.act_fun[layer]
        for i in range(model.width_in[layer]):
            for j in range(model.width_out[layer + 1]):
                if float(sym.mask[j, i]) > 0 and float(act.mask[i][j]) == 0:
                    rows.append({"layer": layer, "in": i, "out": j, "function": "prior", "r2": 1.0})
                    continue
                post = model.spline_postacts[layer][:, j, i]
                if float(act.mask[i][j]) == 0 or float(post.std()) < ZERO_STD and float(post.abs().max()) < ZERO_STD:
                    name, r2 = "0", 1.0
                else:
                    with contextlib.redirect_stdout(io.StringIO()):
                        name, _, r2, _ = model.suggest_symbolic(
                            layer, i, j, lib=list(library), verbose=False, weight_simple=weight_simple
                        )
                with contextlib.redirect_stdout(io.StringIO()):
                    model.fix_symbolic(layer, i, j, name, verbose=False, log_history=False)
                rows.append({"layer": layer, "in": i, "out": j, "function": name, "r2": float(r2)})
    model.save_act = False
    return rows


def formula_of(model, names: list[str], digits: int = 3) -> sympy.Expr:
    """The fully symbolic pykan model's output as one sympy expression over the state's entry names."""
    with contextlib.redirect_stdout(io.StringIO()):
        expr = model.symbolic_formula(var=names)[0][0]
    expr = sympy.expand(expr)
    expr = expr.xreplace({f: sympy.Float(round(float(f), digits), digits + 2) for f in expr.atoms(sympy.Float)})
    # integer-valued coefficients (the prior's 1 and -10) print as integers, 0 terms vanish
    return sympy.expand(
        expr.xreplace({f: sympy.Integer(int(f)) for f in expr.atoms(sympy.Float) if float(f).is_integer()})
    )


class FormulaPolicy(nn.Module):
    """clip(formula(s)) as a network: the formula read back from the actor, run as a policy."""

    def __init__(self, expr: sympy.Expr, names: list[str], low: torch.Tensor, high: torch.Tensor) -> None:
        super().__init__()
        self.expr, self.names = expr, names
        self._fn = sympy.lambdify([sympy.Symbol(n) for n in names], expr, "numpy")
        self.register_buffer("low", low.clone())
        self.register_buffer("high", high.clone())

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        cols = obs.detach().reshape(-1, obs.shape[-1]).double().cpu().numpy().T
        value = np.broadcast_to(np.asarray(self._fn(*cols), dtype=np.float64), cols.shape[1:])
        out = torch.as_tensor(value.copy(), dtype=obs.dtype, device=obs.device).reshape(*obs.shape[:-1], 1)
        return torch.maximum(torch.minimum(out, self.high), self.low)


def _agreement(actor_action: torch.Tensor, formula_action: torch.Tensor) -> dict[str, float]:
    err = (formula_action - actor_action).flatten()
    var = float(actor_action.var())
    return {
        "r2": 1.0 - float((err**2).mean()) / var if var > 0 else (1.0 if float(err.abs().max()) < 1e-6 else 0.0),
        "max_abs_error": float(err.abs().max()),
        "mean_abs_error": float(err.abs().mean()),
        "states": int(err.numel()),
    }


def paper_prior_reference(names: list[str], omega_max: float) -> Callable[[torch.Tensor], torch.Tensor]:
    """pi0 = clip(phi_g - 10 phi_o) on states with columns ``names`` (the reference of a prior-free KAN actor)."""
    windows = sum(n.startswith("h_") for n in names) // 2  # not read from the width: the patch, the flag follow
    return lambda states: prior_action(states, windows, 10.0, omega_max)


def correction_reference(
    agent: TrainedAgent, checkpoint: str, env_config: EnvConfig, names: list[str]
) -> tuple[Callable[[torch.Tensor], torch.Tensor], str]:
    """(pi0, what it is) for the correction map: a KbDDPG actor's own start (its compiled ``algo.prior``, a sweep
    term included), else the paper's prior clip(phi_g - 10 phi_o)."""
    from uav_torchrl.evaluate import start_agent_from_checkpoint

    if agent.algo is not None and agent.algo["name"] == "kbddpg":
        start = start_agent_from_checkpoint(checkpoint, env_config, agent).actor.module
        return start, f"the actor's start, clip({agent.algo['prior']})"
    return paper_prior_reference(names, float(env_config.omega_max)), "the paper's prior, clip(phi_g - 10*phi_o)"


def _plot_correction(
    actor: nn.Module,
    reference: Callable[[torch.Tensor], torch.Tensor],
    states: torch.Tensor,
    names: list[str],
    path: Path,
) -> dict[str, Any]:
    """pi - pi0 over the two inputs it varies with most (others at their median state), as a heat map; returns
    those two inputs and the mean |pi - pi0| over ``states``."""
    with torch.no_grad():
        corr = (actor(states) - reference(states)).squeeze(-1)
    x = states.double()
    cov = ((x - x.mean(0)) * (corr.double() - corr.double().mean())[:, None]).mean(0).abs()
    score = cov / x.std(0).clamp(min=1e-9)  # |correlation| times the correction's spread
    top = [int(i) for i in torch.argsort(score, descending=True)[:2]]
    base = states.median(dim=0).values
    a = torch.linspace(float(states[:, top[0]].quantile(0.02)), float(states[:, top[0]].quantile(0.98)), 60)
    b = torch.linspace(float(states[:, top[1]].quantile(0.02)), float(states[:, top[1]].quantile(0.98)), 60)
    grid = base.repeat(60 * 60, 1)
    ga, gb = torch.meshgrid(a, b, indexing="ij")
    grid[:, top[0]], grid[:, top[1]] = ga.flatten(), gb.flatten()
    with torch.no_grad():
        z = (actor(grid) - reference(grid)).reshape(60, 60)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    mesh = ax.pcolormesh(a.numpy(), b.numpy(), z.T.numpy(), cmap="RdBu_r", shading="auto")
    fig.colorbar(mesh, ax=ax, label="pi - pi0 (rad/step)")
    ax.set_xlabel(names[top[0]])
    ax.set_ylabel(names[top[1]])
    ax.set_title("learned correction (other inputs at their median)")
    save_figure(fig, path)
    return {"inputs": [names[i] for i in top], "mean_abs": float(corr.abs().mean())}


def explain(
    checkpoint: str,
    env_config: EnvConfig,
    episodes: int = 100,
    suite_seed: int = 1000,
    fit_worlds: int = 16,
    out: Path | None = None,
    weight_simple: float = WEIGHT_SIMPLE,
) -> dict[str, Any]:
    """The formula of the actor in ``checkpoint``, its agreement with the actor and both on the suite."""
    from uav_torchrl.evaluate import evaluate_policy

    agent = agent_from_checkpoint(checkpoint, env_config)
    bound, model = _kan_of(agent, checkpoint)
    env_config = agent.env_config(env_config)
    rec = _rollout(agent, env_config, 2 * fit_worlds, suite_seed)  # the actor's own states on suite-seeded worlds
    obs = rec["obs"][rec["alive"]]
    half = rec["alive"].clone()
    half[:, fit_worlds:] = False  # fit on the first worlds' states, check on the others
    fit_states, check_states = rec["obs"][half], rec["obs"][rec["alive"] & ~half]
    if bound.gate_columns:  # the formula speaks only where the gate is open: fit and check it there
        fit_states, check_states = fit_states[bound.gate_open(fit_states)], check_states[bound.gate_open(check_states)]
        if len(fit_states) < 2 or len(check_states) < 2:
            raise ValueError(
                f"fit_worlds={fit_worlds}: fewer than 2 states with the correction gate open in the fit or check "
                "worlds (the gate held the prior throughout); use more fit_worlds"
            )
    names = agent.state_names(env_config)
    pick = torch.randperm(len(fit_states), generator=torch.Generator().manual_seed(0))[:MAX_FIT_STATES]
    edges = symbolic_fit(model, fit_states[pick], weight_simple=weight_simple)
    expr = formula_of(model, names)
    formula_net: torch.nn.Module = FormulaPolicy(expr, names, bound.low, bound.high)
    if bound.gate_columns:  # algo.correction_gate: the formula speaks where the actor's gate is open
        gates = {"gate_columns": bound.gate_columns, "start": bound.start}
        formula_net = ActionBound(formula_net, bound.low, bound.high, **gates)
    with torch.no_grad():
        agreement = _agreement(agent.actor.module(check_states), formula_net(check_states))
    formula_agent = TrainedAgent(
        TensorDictModule(formula_net, in_keys=[OBS], out_keys=["action"]),
        agent.state_config,
        agent.predict,
        agent.predictor_state,
        agent.observed_env,
    )
    suite = {}
    for name, who in (("actor", agent), ("formula", formula_agent)):
        summary, _ = evaluate_policy(name, env_config, episodes, suite_seed=suite_seed, agent=who)
        suite[name] = summary
    result = {
        "checkpoint": checkpoint,
        "formula": str(expr),
        "gated_by": [names[c] for c in bound.gate_columns],
        "latex": sympy.latex(expr),
        "library": list(LIBRARY),
        "edges": edges,
        "agreement": agreement,
        "suite": {"episodes": episodes, "suite_seed": suite_seed, **suite},
    }
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        gate = _gate_note(result["gated_by"])
        atomic_write(
            out / "formula.txt", f"omega = clip({expr}, {float(bound.low[0]):g}, {float(bound.high[0]):g}){gate}\n"
        )
        atomic_write(out / "formula.tex", f"\\omega = \\mathrm{{clip}}\\left({sympy.latex(expr)}\\right)\n")
        reference, result["correction_reference"] = correction_reference(agent, checkpoint, env_config, names)
        correction = _plot_correction(agent.actor.module, reference, obs, names, out / "correction.png")
        result["correction_inputs"], result["correction_mean_abs"] = correction["inputs"], correction["mean_abs"]
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                model.save_act = True
                with torch.no_grad():
                    model(fit_states[pick])
                model.plot(folder=str(out / "kan_plot"), in_vars=names, out_vars=["omega"])
            save_figure(pyplot().gcf(), out / "kan_network.png")
        except Exception as err:  # pykan's plot is best effort: report, do not fail the formula
            result["kan_plot_error"] = repr(err)
        write_json(out / "explain.json", result)
    return result


def _gate_note(gated_by: list[str]) -> str:
    """The formula's scope under ``algo.correction_gate``: the prior holds where a gate flag is on."""
    return f"  while {' and '.join(f'{n} = 0' for n in gated_by)}; the prior otherwise" if gated_by else ""


def format_report(result: dict[str, Any]) -> str:
    a, s = result["agreement"], result["suite"]
    lines = [f"omega = clip({result['formula']}){_gate_note(result.get('gated_by', []))}", ""]
    where = " with the gate open" if result.get("gated_by") else ""
    lines.append(
        f"agreement with the actor on {a['states']} held-out states{where}: R^2 {a['r2']:.3f}, max |error| "
        f"{a['max_abs_error']:.3f}, mean |error| {a['mean_abs_error']:.4f} rad/step"
    )
    lines.append(f"fixed suite (seed {s['suite_seed']}, {s['episodes']} worlds), mean [95% CI]:")
    for key in ("tracking_steps", "search_success_rate", "coverage", "collision_rate"):
        act, frm = s["actor"][key], s["formula"][key]
        lines.append(
            f"  {key:20s} actor {act['mean']:8.3f} [{act['ci_low']:.3f}, {act['ci_high']:.3f}]"
            f"   formula {frm['mean']:8.3f} [{frm['ci_low']:.3f}, {frm['ci_high']:.3f}]"
        )
    t_a, t_f = s["actor"]["tracking_steps"], s["formula"]["tracking_steps"]
    gap = min(abs(t_f["mean"] - t_a["ci_low"]), abs(t_f["mean"] - t_a["ci_high"]))
    if t_a["ci_low"] <= t_f["mean"] <= t_a["ci_high"]:
        lines.append("the formula's tracking steps lie inside the actor's 95% interval")
    else:
        lines.append(f"the formula's tracking steps fall outside the actor's 95% interval by {gap:.1f} steps")
    return "\n".join(lines)


#: the run keys of the explanation and their checks (uav_torchrl.config.ExplainConfig)
EXPLAIN_KEYS = run_keys(ExplainConfig)


def validate(cfg: Mapping[str, Any] | DictConfig) -> None:
    """One ValueError naming the first bad key (a checkpoint is required)."""
    validate_config(cfg, EXPLAIN_KEYS)
    if not plain_config(cfg)["checkpoint"]:
        raise ValueError("checkpoint=None: give the checkpoint.pt of a trained kbddpg or kan_ddpg run")


@hydra.main(version_base=None, config_path=CONF_DIR, config_name="explain")
def main(cfg: DictConfig) -> dict[str, Any]:
    """Hydra entry point (see module docstring)."""
    validate(cfg)
    out = Path(hydra.core.hydra_config.HydraConfig.get().runtime.output_dir)
    result = explain(
        str(cfg.checkpoint),
        EnvConfig.from_any(cfg.env),
        episodes=int(cfg.episodes),
        suite_seed=int(cfg.suite_seed),
        fit_worlds=int(cfg.fit_worlds),
        out=out,
        weight_simple=float(cfg.weight_simple),
    )
    print(format_report(result))
    print(f"wrote {out}/formula.txt, formula.tex, explain.json, correction.png, kan_network.png")
    return result


if __name__ == "__main__":
    main()
