"""Figure 7: environment coverage vs the density decay alpha, with an RL (KbDDPG) policy trained per alpha.

``python -m uav_torchrl.experiments.fig7_alpha [profile=full]`` trains one agent per (alpha, seed) here
and evaluates each on the fixed suite at its alpha; or aggregate a sweep trained in parallel:

    python -m uav_torchrl.train --multirun hydra/launcher=joblib env.alpha=0.005,0.01,0.015,0.02,0.03 \
        seed=0,1,2 hydra.sweep.dir=outputs/sweeps/fig7
    python -m uav_torchrl.experiments.fig7_alpha sweep_dir=outputs/sweeps/fig7

Coverage = share of explorable cells the FOV covered in the episode. Box plots over the evaluation
episodes of all seeds, with the median trend line (as the paper's figure).
"""

from __future__ import annotations

from pathlib import Path

import torch
from omegaconf import DictConfig, OmegaConf

from uav_torchrl.algos import load_checkpoint
from uav_torchrl.envs import EnvConfig
from uav_torchrl.evaluate import evaluate_policy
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
from uav_torchrl.stats import mean_ci

NAME = "fig7_alpha"
PAPER = (
    "Fig 7: coverage is low with high variance at small alpha, rises to its peak near alpha = 0.015 and "
    "falls again for larger alpha."
)


#: the alpha at which the paper's coverage peaks (Fig 7)
PAPER_PEAK = 0.015


def checkpoints(cfg: DictConfig, out: Path) -> list[tuple[float, int, str]]:
    """(alpha, seed, checkpoint path) of every trained agent: from ``sweep_dir`` or trained here.

    Sweep runs of another algorithm than ``algo``, or of a seed outside the profile's ``seeds``, are skipped, so a
    mixed training sweep (the KbDDPG runs of the Figure 11/12 sweep train at the default alpha, with more seeds)
    can add its runs to this figure and every alpha keeps the same seeds. A run folder without ``checkpoint.pt``
    may hold its ``uav_torchrl.export_policy`` export as ``policy.pt`` (``docs/data/``). Two runs of the same
    (alpha, seed), e.g. an alpha-0.015 run in two sweep folders, are refused: the box would count it twice."""
    sweeps = sweep_dirs(cfg)
    prof = profile(cfg)
    if sweeps:
        seeds = {int(s) for s in prof.seeds}
        found = []
        where: dict[tuple[float, int], Path] = {}
        for d in sweeps:
            runs = sorted({p.parent for name in ("checkpoint.pt", "policy.pt") for p in d.glob(f"*/{name}")})
            for run in runs:
                ckpt = run / "checkpoint.pt" if (run / "checkpoint.pt").exists() else run / "policy.pt"
                state = load_checkpoint(ckpt, None, key="sweep_dir")
                if state["algo"] != str(cfg.policy):
                    continue
                seed = int(OmegaConf.load(ckpt.parent / "resolved_config.yaml").seed)
                if seed not in seeds:
                    continue
                alpha = float(state["config"]["env"]["alpha"])
                if (alpha, seed) in where:
                    raise ValueError(
                        f"sweep_dir: {where[alpha, seed]} and {run} are both {cfg.policy} alpha {alpha:g} seed {seed}; "
                        "pass folders holding one run per (alpha, seed)"
                    )
                where[alpha, seed] = run
                found.append((alpha, seed, str(ckpt)))
        if not found:
            raise ValueError(
                f"sweep_dir={cfg.sweep_dir!r}: no checkpoint.pt or policy.pt of policy={cfg.policy!r} with a seed in "
                f"profile {cfg.profile!r}'s seeds {sorted(seeds)} found"
            )
        return found
    overrides = OmegaConf.to_container(prof.get("overrides", {}), resolve=True)
    found = []
    for alpha in prof.alphas:
        for seed in prof.seeds:
            env = {**OmegaConf.to_container(cfg.env, resolve=True), "alpha": float(alpha)}
            d = out / "runs" / f"alpha{alpha:g}_seed{seed}"
            groups = preset_groups(cfg)
            episodes = int(prof.train_episodes)
            ckpt = train_agent(d, str(cfg.policy), env, groups, episodes=episodes, seed=int(seed), **overrides)
            found.append((float(alpha), int(seed), str(ckpt)))
    return found


def paired_by_world(per_alpha: dict[float, list[torch.Tensor]], ref: float) -> dict[float, dict[str, float]]:
    """Each alpha's coverage minus ``ref``'s, paired by suite world: world i is the same map and start at every
    alpha, so per world the mean over that alpha's seeds minus ``ref``'s, with its 95% interval over the worlds
    (more sensitive than comparing the box plots). ``per_alpha``: per alpha, one [worlds] tensor per seed."""
    base = torch.stack(per_alpha[ref]).double().mean(0)
    return {a: mean_ci(torch.stack(per_alpha[a]).double().mean(0) - base) for a in sorted(per_alpha)}


def run(cfg: DictConfig, out: Path) -> dict:
    prof = profile(cfg)
    per_alpha: dict[float, list[torch.Tensor]] = {}
    rows = []
    found = checkpoints(cfg, out)
    for alpha, seed, ckpt in found:
        env_config = EnvConfig.from_any(cfg.env, alpha=alpha)
        _, data = evaluate_policy(
            "checkpoint", env_config, int(prof.episodes), suite_seed=int(cfg.suite_seed), checkpoint=ckpt
        )
        per_alpha.setdefault(alpha, []).append(data["coverage"])
        rows += [(alpha, seed, i, float(c)) for i, c in enumerate(data["coverage"])]
    write_csv(out / "coverage.csv", ("alpha", "seed", "episode", "coverage"), rows)
    alphas = sorted(per_alpha)
    cov = {a: torch.cat(per_alpha[a]) for a in alphas}
    stats = {a: {**mean_ci(cov[a]), "median": float(cov[a].median()), "std": float(cov[a].std())} for a in alphas}
    for a in alphas:  # which training seeds each box holds (a partial sweep shows here)
        stats[a]["seeds"] = sorted(seed for alpha, seed, _ in found if alpha == a)
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.boxplot([cov[a].numpy() for a in alphas], positions=range(len(alphas)))
    ax.plot(range(len(alphas)), [stats[a]["median"] for a in alphas], "k:", label="median trend")
    ax.set_xticks(range(len(alphas)), [f"{a:g}" for a in alphas])
    ax.set_xlabel("alpha")
    ax.set_ylabel("coverage")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, out / "figure7.png")
    peak = max(alphas, key=lambda a: stats[a]["median"])
    results = {f"{a:g}": s for a, s in stats.items()} | {"peak_alpha": peak}
    paired = None
    if PAPER_PEAK in per_alpha:  # the paper's peak as the reference of the paired differences
        paired = paired_by_world(per_alpha, PAPER_PEAK)
        results[f"paired_minus_{PAPER_PEAK:g}"] = {f"{a:g}": d for a, d in paired.items() if a != PAPER_PEAK}
    verdict = (
        f"{shape_verdict(alphas, peak, paired)}: median coverage peaks at alpha={peak:g} (paper: {PAPER_PEAK:g}); "
        "medians " + ", ".join(f"{a:g}: {stats[a]['median']:.3f}" for a in alphas)
    )
    return write_summary(out, NAME, cfg, ["figure7.png"], ["coverage.csv"], results, PAPER, verdict)


def shape_verdict(alphas: list[float], peak: float, paired: dict[float, dict[str, float]] | None) -> str:
    """The paper's shape is a peak at 0.015 with lower coverage on both sides: ``match`` needs the median's peak
    there and both end alphas below it paired by world (interval under 0); a peak at an inner alpha without that
    separation is ``partial`` (saying why), a peak at an end alpha ``miss``."""
    inner = 0 < alphas.index(peak) < len(alphas) - 1
    if not inner:
        return "miss"
    if abs(peak - PAPER_PEAK) > 1e-9:
        return "partial"
    ends = [alphas[0], alphas[-1]]
    if paired is not None and all(paired[a]["ci_high"] < 0 for a in ends):
        return "match"
    return f"partial (both ends not below {PAPER_PEAK:g} paired by world: the curve is not separated from flat)"


main = experiment_main("experiments/fig7_alpha", run)

if __name__ == "__main__":
    main()
