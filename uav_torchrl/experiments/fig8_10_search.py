"""Figures 8 and 10: search success rate vs target speed (Fig 8) and vs time step within an episode at
target speeds 0.5 and 0.75 (Fig 10), for the trained agent, coverage path planning and a random walk (and
the prior policy the agent started from, as a reference).

``python -m uav_torchrl.experiments.fig8_10_search [profile=full] [checkpoint=PATH]``. Every policy runs
the same fixed seeded suite (uav_torchrl.evaluate) at each speed; success = the target entered the FOV
at least once in the episode (95% Wilson intervals). Without ``checkpoint`` the profile trains a KbDDPG
agent first.
"""

from __future__ import annotations

from pathlib import Path

import torch
from omegaconf import DictConfig

from uav_torchrl.envs import EnvConfig
from uav_torchrl.evaluate import evaluate_policy
from uav_torchrl.experiments.common import (
    agent_checkpoint,
    experiment_main,
    profile,
    pyplot,
    save_figure,
    write_csv,
    write_summary,
)
from uav_torchrl.stats import proportion_ci

NAME = "fig8_10_search"
COMPARED = {"trained": "ours (trained KbDDPG)", "cpp": "coverage path planning", "random_walk": "random walk"}
#: the paper's three policies plus the prior policy KbDDPG starts from (a reference the paper does not plot)
LABELS = {**COMPARED, "prior": "prior policy (reference)"}
PAPER = (
    "Fig 8 (alpha = 0.015): CPP falls from 1.0 at low target speed to its worst at medium speed; random walk "
    "is low at low speed and rises with speed; ours is stable and highest, most clearly at medium speed; all "
    "similar at high speed. Fig 10 (speeds 0.5, 0.75): ours has the higher success rate at most time steps."
)


def run(cfg: DictConfig, out: Path) -> dict:
    prof = profile(cfg)
    ckpt = agent_checkpoint(cfg, out)
    speeds = [float(s) for s in prof.speeds]
    curves_at = [float(s) for s in cfg.curve_speeds]
    for s in curves_at:
        if s not in speeds:
            raise ValueError(f"curve_speeds={list(curves_at)}: {s} is not in profiles.{cfg.profile}.speeds")
    rates, first = {}, {}
    for speed in speeds:
        env_config = EnvConfig.from_any(cfg.env, target_speed=speed)
        for name in LABELS:
            summary, data = evaluate_policy(
                "checkpoint" if name == "trained" else name,
                env_config,
                episodes=int(prof.episodes),
                suite_seed=int(cfg.suite_seed),
                checkpoint=ckpt if name == "trained" else None,
            )
            rates[(name, speed)] = summary["search_success_rate"]
            first[(name, speed)] = data["first_detection"]
    write_csv(
        out / "success_vs_speed.csv",
        ("policy", "target_speed", "success_rate", "ci_low", "ci_high", "episodes"),
        [(n, s, r["mean"], r["ci_low"], r["ci_high"], r["n"]) for (n, s), r in rates.items()],
    )
    t_max = EnvConfig.from_any(cfg.env).max_steps
    steps = torch.arange(0, t_max + 1)
    curve_rows = []
    for speed in curves_at:
        for name in LABELS:
            fd = first[(name, speed)]
            for t in steps[:: max(1, t_max // 100)].tolist():
                k = float((fd <= t).sum())  # NaN (never seen) compares False
                ci = proportion_ci(k, len(fd))
                curve_rows.append((name, speed, t, ci["mean"], ci["ci_low"], ci["ci_high"]))
    write_csv(
        out / "success_vs_step.csv", ("policy", "target_speed", "step", "success_rate", "ci_low", "ci_high"), curve_rows
    )
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for name, label in LABELS.items():
        r = [rates[(name, s)] for s in speeds]
        ax.errorbar(
            speeds,
            [x["mean"] for x in r],
            yerr=[[x["mean"] - x["ci_low"] for x in r], [x["ci_high"] - x["mean"] for x in r]],
            marker="o",
            capsize=3,
            label=label,
        )
    ax.set_xlabel("target speed (cells / step)")
    ax.set_ylabel("search success rate")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, out / "figure8.png")
    fig, axes = plt.subplots(1, len(curves_at), figsize=(5.2 * len(curves_at), 3.6), squeeze=False)
    for ax, speed in zip(axes[0], curves_at, strict=True):
        for name, label in LABELS.items():
            rows = [r for r in curve_rows if r[0] == name and r[1] == speed]
            t, m, lo, hi = ([r[i] for r in rows] for i in (2, 3, 4, 5))
            ax.plot(t, m, label=label)
            ax.fill_between(t, lo, hi, alpha=0.2)
        ax.set_title(f"target speed {speed:g}")
        ax.set_xlabel("time step")
        ax.set_ylabel("search success rate")
        ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, out / "figure10.png")
    best = {s: max(COMPARED, key=lambda n, s=s: rates[(n, s)]["mean"]) for s in speeds}
    ours_best = [s for s in speeds if best[s] == "trained"]
    mid = [s for s in speeds if 0 < s < max(speeds)]
    table = "; ".join(f"v={s:g}: " + ", ".join(f"{n} {rates[(n, s)]['mean']:.2f}" for n in LABELS) for s in speeds)
    beats_mid = all(rates[("trained", s)]["mean"] >= rates[("cpp", s)]["mean"] for s in mid)
    verdict = (
        f"{'match' if beats_mid and len(ours_best) >= len(speeds) / 2 else 'miss'}: ours is best at "
        f"{len(ours_best)}/{len(speeds)} speeds ({table})"
    )
    results = {
        "success_rate": {f"{n}@{s:g}": r for (n, s), r in rates.items()},
        "ours_best_at": ours_best,
        "checkpoint": ckpt,
    }
    figs = ["figure8.png", "figure10.png"]
    return write_summary(out, NAME, cfg, figs, ["success_vs_speed.csv", "success_vs_step.csv"], results, PAPER, verdict)


main = experiment_main("experiments/fig8_10_search", run)

if __name__ == "__main__":
    main()
