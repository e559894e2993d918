"""Figure 6: the information-density map Phi (Eq. 6-8) along one fixed UAV trajectory for several alpha.

``python -m uav_torchrl.experiments.fig6_density [profile=full]``. The coverage planner drives one world
with a fixed seed; the planner and the dynamics never read Phi, so every alpha sees the same trajectory
(checked). Heatmaps at the configured time steps, with H_SI in bits (log2, as the paper's values: a
uniform 125 x 125 map has H = log2(15625) = 13.93).
"""

from __future__ import annotations

import math
from pathlib import Path

import torch
from omegaconf import DictConfig

from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv
from uav_torchrl.experiments.common import experiment_main, profile, pyplot, save_figure, write_csv, write_summary
from uav_torchrl.policies import make_policy

NAME = "fig6_density"
PAPER = (
    "Fig 6 (125 x 125, alpha values and time steps not stated): H_SI (bits) 13.93 / 13.77 / 13.67 (smallest "
    "alpha), 13.92 / 13.16 / 12.88, 13.89 / 11.63 / 11.59 (largest alpha): larger alpha, faster drop."
)


@torch.no_grad()
def density_snapshots(env_config: EnvConfig, steps: list[int], seed: int) -> tuple[list, list, torch.Tensor]:
    """(Phi [M, M] at each step, H_SI in bits at each step, UAV track [T, 2]) of world 0."""
    env = UAVSearchTrackEnv(env_config, num_envs=1, seed=seed)
    policy = make_policy("cpp", env_config)
    td = env.reset()
    maps, entropies, track = [], [], [td["uav_position"][0].clone()]
    for t in range(1, max(steps) + 1):
        td = env.step(policy(td))["next"]
        track.append(td["uav_position"][0].clone())
        if bool(td["done"].any()):
            raise ValueError(f"env.seed={seed}: the planner's episode ended at step {t}; pick another seed")
        if t in steps:
            maps.append(env._info.density()[0].clone())
            entropies.append(float(td["entropy"][0, 0]) / math.log(2))
    return maps, entropies, torch.stack(track)


def run(cfg: DictConfig, out: Path) -> dict:
    prof = profile(cfg)
    steps, alphas = [int(s) for s in prof.steps], [float(a) for a in prof.alphas]
    rows, grid, reference = [], {}, None
    for alpha in alphas:
        env_config = EnvConfig.from_any(cfg.env, alpha=alpha, max_steps=max(steps) + 1)
        maps, ents, track = density_snapshots(env_config, steps, int(cfg.seed))
        if reference is None:
            reference = track
        elif not torch.equal(track, reference):
            raise RuntimeError("fig6: the UAV trajectory changed with alpha")
        grid[alpha] = maps
        rows += [(alpha, t, h) for t, h in zip(steps, ents, strict=True)]
    write_csv(out / "entropy.csv", ("alpha", "step", "H_SI_bits"), rows)
    plt = pyplot()
    fig, axes = plt.subplots(len(alphas), len(steps), figsize=(3.2 * len(steps), 3.0 * len(alphas)), squeeze=False)
    h = {(a, t): v for a, t, v in rows}
    for i, alpha in enumerate(alphas):
        for j, t in enumerate(steps):
            ax = axes[i][j]
            ax.imshow(grid[alpha][j].T.numpy(), origin="lower", cmap="viridis")
            ax.plot(reference[: t + 1, 0], reference[: t + 1, 1], "w-", lw=0.6)
            ax.set_title(f"alpha={alpha:g}, t={t}: H_SI={h[(alpha, t)]:.2f}", fontsize=8)
            ax.set_xticks([])
            ax.set_yticks([])
    fig.tight_layout()
    save_figure(fig, out / "figure6.png")
    drop = {a: h[(a, steps[0])] - h[(a, steps[-1])] for a in alphas}
    monotone = all(drop[a] <= drop[b] + 1e-9 for a, b in zip(alphas, alphas[1:], strict=False))
    drops = ", ".join(f"{drop[a]:.2f}" for a in alphas)
    verdict = (
        f"{'match' if monotone else 'partial'} (qualitative): H_SI falls by {drops} bits from t={steps[0]} to"
        f" t={steps[-1]} for alpha={', '.join(f'{a:g}' for a in alphas)}"
        + (": larger alpha, faster drop, as the paper." if monotone else ": NOT monotone in alpha (paper: it is).")
    )
    results = {"H_SI_bits": {f"{a:g}@{t}": v for (a, t), v in h.items()}, "drop_bits": drop, "monotone": monotone}
    return write_summary(out, NAME, cfg, ["figure6.png"], ["entropy.csv"], results, PAPER, verdict)


main = experiment_main("experiments/fig6_density", run)

if __name__ == "__main__":
    main()
