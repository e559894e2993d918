"""Figure 9: trajectories of many targets (the Markov-chain controller with velocity-obstacle avoidance,
Sec 2.2) over one map, with a visitation heatmap.

``python -m uav_torchrl.experiments.fig9_targets [profile=full]``: world 0's map is copied to every world,
each target starts at a random free cell with a random heading; the UAV circles at its start so no
episode ends early. Reports how often a target entered an obstacle (must be 0) and how unevenly the
targets cover the map.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig

from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv
from uav_torchrl.experiments.common import experiment_main, profile, pyplot, save_figure, write_csv, write_summary

NAME = "fig9_targets"
PAPER = "Fig 9: 1,000 target trajectories; the obstacles and the controller make some places far more likely."


@torch.no_grad()
def target_tracks(env_config: EnvConfig, targets: int, steps: int, seed: int) -> tuple[np.ndarray, dict]:
    """Target positions [targets, steps + 1, 2] in world 0's map, and that map."""
    env = UAVSearchTrackEnv(EnvConfig.from_any(env_config, max_steps=steps), num_envs=targets, seed=seed)
    td = env.reset()
    maps = env.world_maps(0)
    obstacle = torch.as_tensor(maps["obstacle"])
    occlusion = torch.as_tensor(maps["occlusion"])
    gen = torch.Generator().manual_seed(seed)
    free = (~obstacle).nonzero().float()
    far = (free - td["uav_position"][0]).norm(dim=1) > env_config.fov_radius  # start unseen, as the env does
    free = free[far]
    start = free[torch.randint(len(free), (targets,), generator=gen)]
    heading = torch.rand(targets, generator=gen) * 2 * torch.pi - torch.pi
    td = env.place(
        uav_position=td["uav_position"][:1].expand(targets, 2).clone(),
        uav_heading=td["uav_heading"][:1, 0].expand(targets).clone(),
        target_position=start,
        target_heading=heading,
        obstacle=obstacle.expand(targets, -1, -1),
        occlusion=occlusion.expand(targets, -1, -1),
    )
    for _ in range(steps):
        td = td.set("action", torch.full((targets, 1), env_config.omega_max))
        td = env.step(td)["next"]
        if bool(td["done"].any()) and int(td["step_count"].max()) < steps:
            raise RuntimeError("fig9: an episode ended early (the circling UAV collided)")
    return np.stack([env.tracks(w)[1] for w in range(targets)]), maps


def run(cfg: DictConfig, out: Path) -> dict:
    prof = profile(cfg)
    env_config = EnvConfig.from_any(cfg.env)
    tracks, maps = target_tracks(env_config, int(prof.targets), int(prof.steps), int(cfg.seed))
    m = env_config.size
    cells = np.clip(np.rint(tracks).astype(int), 0, m - 1)
    inside = maps["obstacle"][cells[..., 0], cells[..., 1]]
    visits = np.zeros((m, m))
    np.add.at(visits, (cells[..., 0].ravel(), cells[..., 1].ravel()), 1)
    free = ~maps["obstacle"]
    share = visits[free] / visits[free].sum()
    top = np.sort(share)[::-1]
    top10 = float(top[: max(1, len(top) // 10)].sum())  # visits falling on the most-visited 10% of free cells
    never = float((visits[free] == 0).mean())
    write_csv(
        out / "target_tracks.csv",
        ("target", "step", "x", "y"),
        [
            (i, t, float(tracks[i, t, 0]), float(tracks[i, t, 1]))
            for i in range(len(tracks))
            for t in range(0, tracks.shape[1], 5)
        ],
    )
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    extent = (-0.5, m - 0.5, -0.5, m - 0.5)
    axes[0].imshow(maps["occlusion"].T, origin="lower", cmap="Greys", alpha=0.25, extent=extent)
    colors = plt.cm.hsv(np.linspace(0, 1, len(tracks), endpoint=False))
    for i in range(len(tracks)):
        axes[0].plot(tracks[i, :, 0], tracks[i, :, 1], color=colors[i], lw=0.3, alpha=0.5)
    solid = np.zeros((*maps["obstacle"].T.shape, 4))
    solid[maps["obstacle"].T, 3] = 1.0  # obstacles black, the rest transparent
    axes[0].imshow(solid, origin="lower", extent=extent)
    axes[0].set_title(f"{len(tracks)} target trajectories, {tracks.shape[1] - 1} steps")
    im = axes[1].imshow(np.log1p(visits).T, origin="lower", cmap="magma", extent=extent)
    axes[1].set_title(f"log(1 + visits); top 10% of cells hold {100 * top10:.0f}% of visits")
    fig.colorbar(im, ax=axes[1], fraction=0.046)
    for ax in axes:
        ax.set_xlim(-0.5, m - 0.5)
        ax.set_ylim(-0.5, m - 0.5)
    fig.tight_layout()
    save_figure(fig, out / "figure9.png")
    results = {
        "targets": len(tracks),
        "steps": tracks.shape[1] - 1,
        "positions_inside_obstacles": int(inside.sum()),
        "top10pct_cells_share": top10,
        "never_visited_free_share": never,
    }
    verdict = (
        f"{'match' if not inside.any() else 'miss'} (qualitative): {int(inside.sum())} of {inside.size} target "
        f"positions inside an obstacle; the most-visited 10% of free cells hold {100 * top10:.0f}% of the visits "
        f"(uniform: 10%), {100 * never:.0f}% of free cells never visited"
    )
    return write_summary(out, NAME, cfg, ["figure9.png"], ["target_tracks.csv"], results, PAPER, verdict)


main = experiment_main("experiments/fig9_targets", run)

if __name__ == "__main__":
    main()
