"""Figures 11 and 12: episode reward (Fig 11), collision rate and tracking duration (Fig 12) during
training of DDPG, DDPGfD, KAN-DDPG and KbDDPG: mean and 95% Student-t interval over seeds.

``python -m uav_torchrl.experiments.fig11_12_training [profile=full]`` trains every (algo, seed) in
process, one after the other; or train them in parallel with a Hydra sweep and point this at it:

    python -m uav_torchrl.train --multirun hydra/launcher=joblib algo=kbddpg,ddpg,ddpgfd,kan_ddpg \
        seed=0,1,2,3,4 episodes=100 hydra.sweep.dir=outputs/sweeps/fig11_12
    python -m uav_torchrl.experiments.fig11_12_training sweep_dir=outputs/sweeps/fig11_12
"""

from __future__ import annotations

import csv
from pathlib import Path

import torch
from omegaconf import DictConfig, OmegaConf

from uav_torchrl.algos import ALGOS
from uav_torchrl.experiments.common import (
    experiment_main,
    preset_groups,
    profile,
    pyplot,
    save_figure,
    sweep_dirs,
    train_agent,
    write_csv,
    write_summary,
)
from uav_torchrl.stats import t_ci

NAME = "fig11_12_training"
METRICS = ("reward", "collision", "tracking_steps")
PAPER = (
    "Fig 11/12 (100 episodes): KbDDPG converges fastest (DDPGfD fast but later); the others start at "
    "collision rate 1, KbDDPG at ~0.4 and reaches ~0; KbDDPG tracks ~50 steps at the start and ~300 at "
    "the end; KAN-DDPG is the worst throughout."
)


def read_run(run_dir: Path) -> tuple[str, int, dict[str, torch.Tensor]]:
    """(algo, seed, per-episode metrics) of one training run folder (``resolved_config.yaml`` +
    ``episodes.csv``); one ValueError naming the folder if either is missing or empty."""
    cfg_path, log_path = run_dir / "resolved_config.yaml", run_dir / "episodes.csv"
    if not cfg_path.exists() or not log_path.exists():
        raise ValueError(f"sweep_dir: {run_dir} has no resolved_config.yaml / episodes.csv (not a training run)")
    cfg = OmegaConf.load(cfg_path)
    with open(log_path) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f"sweep_dir: {log_path} has no finished episode")
    return str(cfg.algo.name), int(cfg.seed), {k: torch.tensor([float(r[k]) for r in rows]) for k in METRICS}


def collect_runs(cfg: DictConfig, out: Path) -> dict[str, dict[int, dict[str, torch.Tensor]]]:
    """runs[algo][seed] = per-episode metrics: from ``sweep_dir`` or trained here."""
    runs: dict[str, dict[int, dict[str, torch.Tensor]]] = {}
    sweeps = sweep_dirs(cfg)
    if sweeps:
        dirs = sorted(p.parent for d in sweeps for p in d.glob("*/resolved_config.yaml"))
        if not dirs:
            raise ValueError(f"sweep_dir={cfg.sweep_dir!r}: no training runs found")
        where: dict[tuple[str, int], Path] = {}
        for d in dirs:
            algo, seed, m = read_run(d)
            if (algo, seed) in where:  # e.g. a sweep over alpha: one curve per seed would silently keep the last
                raise ValueError(
                    f"sweep_dir: {where[algo, seed]} and {d} are both {algo} seed {seed}; "
                    "pass folders holding one run per (algo, seed)"
                )
            where[algo, seed] = d
            runs.setdefault(algo, {})[seed] = m
        return runs
    prof = profile(cfg)
    overrides = OmegaConf.to_container(prof.get("overrides", {}), resolve=True)
    for algo in cfg.algos:
        for seed in prof.seeds:
            d = out / "runs" / f"{algo}_seed{seed}"
            groups = preset_groups(cfg)
            train_agent(d, str(algo), cfg.env, groups, episodes=int(prof.episodes), seed=int(seed), **overrides)
            runs.setdefault(str(algo), {})[int(seed)] = read_run(d)[2]
    return runs


def better_start(kb: dict, other: dict, k: int) -> bool:
    """The paper's "good from the start" reading of one baseline: KbDDPG's first-``k``-episode collision rate
    is lower, or no higher and its tracking longer (with ``env.shield_horizon`` > 0 every agent collides ~never,
    so collisions alone would call a tie a miss)."""
    kb_c, o_c = kb[f"collision_first{k}"]["mean"], other[f"collision_first{k}"]["mean"]
    kb_t, o_t = kb[f"tracking_steps_first{k}"]["mean"], other[f"tracking_steps_first{k}"]["mean"]
    return kb_c < o_c or (kb_c <= o_c and kb_t > o_t)


def run(cfg: DictConfig, out: Path) -> dict:
    for algo in cfg.algos:
        if algo not in ALGOS:
            raise ValueError(f"algos: {algo!r} is not one of {ALGOS}")
    runs = collect_runs(cfg, out)
    algos = [a for a in cfg.algos if a in runs]
    n_ep = min(len(m["reward"]) for a in algos for m in runs[a].values())
    k = max(1, n_ep // 10)
    rows, results, curves = [], {}, {}
    for algo in algos:
        stack = {key: torch.stack([m[key][:n_ep] for m in runs[algo].values()]) for key in METRICS}  # [seeds, ep]
        curves[algo] = stack
        for e in range(n_ep):
            row = [algo, e + 1]
            for key in METRICS:
                ci = t_ci(stack[key][:, e])
                row += [ci["mean"], ci["ci_low"], ci["ci_high"]]
            rows.append(row)
        results[algo] = {
            "seeds": len(runs[algo]),
            **{f"{key}_first{k}": t_ci(stack[key][:, :k].mean(1)) for key in METRICS},
            **{f"{key}_last{k}": t_ci(stack[key][:, -k:].mean(1)) for key in METRICS},
        }
    header = ["algo", "episode"] + [f"{key}{s}" for key in METRICS for s in ("", "_ci_low", "_ci_high")]
    write_csv(out / "training_curves.csv", header, rows)
    plt = pyplot()
    smooth = max(1, int(cfg.smooth))

    def band(ax, key: str, ylabel: str) -> None:
        kernel = torch.ones(1, 1, smooth) / smooth
        for algo in algos:
            x = curves[algo][key]
            if smooth > 1 and x.shape[1] >= smooth:  # moving average per seed, then mean and CI over seeds
                x = torch.nn.functional.conv1d(x[:, None], kernel)[:, 0]
            cis = [t_ci(x[:, e]) for e in range(x.shape[1])]
            ep = torch.arange(x.shape[1]) + smooth if x.shape[1] < n_ep else torch.arange(1, n_ep + 1)
            ax.plot(ep, [c["mean"] for c in cis], label=f"{algo} ({x.shape[0]} seed{'' if x.shape[0] == 1 else 's'})")
            lo, hi = [c["ci_low"] for c in cis], [c["ci_high"] for c in cis]
            if key == "collision":  # a rate: the t-interval is clipped to [0, 1]
                lo, hi = [max(0.0, v) for v in lo], [min(1.0, v) for v in hi]
            elif key == "tracking_steps":  # a count of steps: clipped at 0
                lo = [max(0.0, v) for v in lo]
            ax.fill_between(ep, lo, hi, alpha=0.2)
        ax.set_xlabel("episode")
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=7)

    fig, ax = plt.subplots(figsize=(6, 4))
    band(ax, "reward", f"episode reward ({smooth}-episode moving average)")
    fig.tight_layout()
    save_figure(fig, out / "figure11.png")
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    band(axes[0], "collision", "collision rate")
    band(axes[1], "tracking_steps", "tracking duration (steps)")
    fig.tight_layout()
    save_figure(fig, out / "figure12.png")
    kb = results.get("kbddpg")
    others = [a for a in algos if a != "kbddpg"]

    def change(a: str, key: str, fmt: str) -> str:
        first, last = results[a][f"{key}_first{k}"]["mean"], results[a][f"{key}_last{k}"]["mean"]
        return f"{first:{fmt}} -> {last:{fmt}}"

    parts = [
        f"{a}: collision {change(a, 'collision', '.2f')}, tracking {change(a, 'tracking_steps', '.0f')}" for a in algos
    ]
    if kb is not None and others:
        start_ok = all(better_start(kb, results[a], k) for a in others)
        end_ok = kb[f"tracking_steps_last{k}"]["mean"] >= 300 * 0.8 and kb[f"collision_last{k}"]["mean"] <= 0.1
        verdict = (
            f"start {'match' if start_ok else 'miss'} (KbDDPG collides less than every baseline in the first {k}"
            " episodes, or as little and tracks longer, e.g. all at ~0 inside the safety filter),"
            f" end {'match' if end_ok else 'miss'} (paper ~0 collisions, ~300 tracking steps) over "
            f"{n_ep} episodes: " + "; ".join(parts)
        )
    else:
        verdict = "; ".join(parts)
    figs = ["figure11.png", "figure12.png"]
    results["episodes"], results["window"] = n_ep, k
    return write_summary(out, NAME, cfg, figs, ["training_curves.csv"], results, PAPER, verdict)


main = experiment_main("experiments/fig11_12_training", run)

if __name__ == "__main__":
    main()
