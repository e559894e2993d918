"""Figures 13 and 14: the trained agent with 2-5 obstacles (Fig 13, T = 300) and in 100/150/200/300-cell
worlds (Fig 14, T = 300/300/500/700), one pictured episode per scenario plus suite metrics with 95% CIs.

``python -m uav_torchrl.experiments.fig13_14_scenarios [profile=full] [checkpoint=PATH]`` (without a
checkpoint the profile trains a KbDDPG agent first).
"""

from __future__ import annotations

from pathlib import Path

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

NAME = "fig13_14_scenarios"
METRICS = ("search_success_rate", "tracking_steps", "collision_rate", "coverage")
PAPER = (
    "Fig 13/14 (pictures only): the trained agent searches, tracks stably and avoids obstacles with 2-5 "
    "obstacles and at every size (100-300 cells, T = 300/300/500/700)."
)


def scenarios(cfg: DictConfig) -> list[tuple[str, str, dict]]:
    """(figure, label, env overrides) of every scenario."""
    out = [
        ("13", f"{k} obstacles", {"num_obstacles": int(k), "max_steps": int(cfg.fig13_steps)}) for k in cfg.obstacles
    ]
    out += [
        ("14", f"{int(s)} cells", {"size": int(s), "max_steps": int(t)})
        for s, t in zip(cfg.sizes, cfg.size_steps, strict=True)
    ]
    return out


def run(cfg: DictConfig, out: Path) -> dict:
    prof = profile(cfg)
    if len(cfg.sizes) != len(cfg.size_steps):
        raise ValueError(f"size_steps={list(cfg.size_steps)}: needs one T per entry of sizes={list(cfg.sizes)}")
    ckpt = agent_checkpoint(cfg, out)
    rows, results, pictures = [], {}, {}
    for fig, label, over in scenarios(cfg):
        env_config = EnvConfig.from_any(cfg.env, **over)
        pic_dir = out / f"fig{fig}_{label.replace(' ', '_')}"
        pic_dir.mkdir(parents=True, exist_ok=True)
        summary, _ = evaluate_policy(
            "checkpoint",
            env_config,
            int(prof.episodes),
            suite_seed=int(cfg.suite_seed),
            checkpoint=ckpt,
            picture_dir=pic_dir,
            pictures=1,
        )
        results[label] = {k: summary[k] for k in METRICS}
        rows.append([fig, label, *(summary[k][s] for k in METRICS for s in ("mean", "ci_low", "ci_high"))])
        pictures.setdefault(fig, []).append((label, pic_dir / "episode_0.png"))
    header = ["figure", "scenario"] + [f"{k}{s}" for k in METRICS for s in ("", "_ci_low", "_ci_high")]
    write_csv(out / "scenarios.csv", header, rows)
    plt = pyplot()
    for fig, pics in pictures.items():
        f, axes = plt.subplots(1, len(pics), figsize=(4.2 * len(pics), 4.4), squeeze=False)
        for ax, (label, path) in zip(axes[0], pics, strict=True):
            ax.imshow(plt.imread(path))
            r = results[label]
            ax.set_title(
                f"{label}: tracked {r['tracking_steps']['mean']:.0f} steps, "
                f"collisions {r['collision_rate']['mean']:.2f}",
                fontsize=8,
            )
            ax.axis("off")
        f.tight_layout()
        save_figure(f, out / f"figure{fig}.png")
    worst = max(results, key=lambda k: results[k]["collision_rate"]["mean"])
    ok = all(r["collision_rate"]["mean"] <= 0.2 and r["search_success_rate"]["mean"] >= 0.5 for r in results.values())
    verdict = (
        f"{'match' if ok else 'miss'} (success >= 0.5 and collision <= 0.2 everywhere): "
        + "; ".join(
            f"{k}: success {r['search_success_rate']['mean']:.2f}, tracking {r['tracking_steps']['mean']:.0f}, "
            f"collision {r['collision_rate']['mean']:.2f}"
            for k, r in results.items()
        )
        + f" (most collisions: {worst})"
    )
    figs = [f"figure{f}.png" for f in pictures]
    return write_summary(out, NAME, cfg, figs, ["scenarios.csv"], results | {"checkpoint": ckpt}, PAPER, verdict)


main = experiment_main("experiments/fig13_14_scenarios", run)

if __name__ == "__main__":
    main()
