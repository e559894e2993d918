"""Table 2 and Figure 5: re-localisation after an occlusion with and without GP prediction (Sec 4.2).

1. Collect target accelerations by tracking with the prior policy in random worlds (default env).
2. For each training-set size N, fit the GP on N pairs and run a fixed, seeded set of scripted
   occlusion events: a target walks into a disc-shaped occlusion zone while the UAV tracks it with
   the prior policy fed by :class:`TargetPredictorFill`. An event succeeds when the target is inside
   the FOV at the step it leaves the zone. Mean prediction error: distance between predicted and true
   target positions over all predicted steps.

``python -m uav_torchrl.experiments.prediction`` (quick) or ``profile=full``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import hydra
import torch
from omegaconf import DictConfig, OmegaConf
from torchrl.envs import TransformedEnv

from uav_torchrl.baselines import PriorPolicy
from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv
from uav_torchrl.experiments.common import profile, write_summary
from uav_torchrl.files import atomic_write, pyplot, save_figure, write_json
from uav_torchrl.predict import AccelerationDataset, GPAccelerationPredictor
from uav_torchrl.predict.factory import make_fill, make_predictor, predict_config
from uav_torchrl.schema import validate_config
from uav_torchrl.validation import integer, number_range

CONF_DIR = str(Path(__file__).resolve().parent.parent.parent / "conf")
PAPER = (
    "Table 2: re-localisation success 0.197 without prediction; 0.901 / 0.929 / 0.935 / 0.935 / 0.937 with "
    "50 / 100 / 500 / 1000 / 1500 samples; mean prediction error 3.765 -> 3.470 cells."
)
PAPER_TABLE2 = {
    0: (0.197, None),
    50: (0.901, 3.765),
    100: (0.929, 3.485),
    500: (0.935, 3.480),
    1000: (0.935, 3.479),
    1500: (0.937, 3.470),
}


@torch.no_grad()
def collect_dataset(
    env_config: EnvConfig, p: dict[str, Any], worlds: int, min_pairs: int, seed: int
) -> AccelerationDataset:
    """Track with the prior policy until the stored episodes give ``min_pairs`` pairs (no fitting)."""
    dataset = AccelerationDataset(p["w"], p["m"], max_episodes=10_000)
    fill = make_fill(make_predictor(p), dataset, p, refit_every=10**9)
    env = TransformedEnv(UAVSearchTrackEnv(env_config, num_envs=worlds, seed=seed), fill)
    policy = PriorPolicy(omega_max=env_config.omega_max)
    rounds = 0
    while dataset.num_pairs() < min_pairs and rounds < 20:
        env.rollout(env_config.max_steps, policy, break_when_any_done=False)
        env.reset()  # resetting commits every world's episode to the dataset
        rounds += 1
    return dataset


def scripted_events(n: int, env_config: EnvConfig, radius: tuple[float, float], seed: int) -> dict[str, torch.Tensor]:
    """Start states of ``n`` occlusion events: zone disc, target 12-14 cells before its edge heading
    at it, UAV 6 cells behind the target."""
    g = torch.Generator().manual_seed(seed)
    m = env_config.size
    r = radius[0] + (radius[1] - radius[0]) * torch.rand(n, generator=g)
    centre = 30 + (m - 61) * torch.rand((n, 2), generator=g)
    ang = (torch.rand(n, generator=g) * 2 - 1) * math.pi
    lead = r + 12 + 2 * torch.rand(n, generator=g)
    direction = torch.stack((torch.cos(ang), torch.sin(ang)), 1)
    target = centre - lead[:, None] * direction
    heading = ang + (torch.rand(n, generator=g) * 2 - 1) * 0.3
    uav = target - 6 * direction
    xs = torch.arange(m, dtype=torch.float32)
    gx, gy = torch.meshgrid(xs, xs, indexing="ij")
    occ = (gx[None] - centre[:, 0, None, None]) ** 2 + (gy[None] - centre[:, 1, None, None]) ** 2 <= r[
        :, None, None
    ] ** 2
    return {"target": target, "target_heading": heading, "uav": uav, "uav_heading": ang, "occlusion": occ}


@torch.no_grad()
def run_events(
    predictor: GPAccelerationPredictor,
    p: dict[str, Any],
    env_config: EnvConfig,
    events: dict[str, torch.Tensor],
    horizon: int,
    seed: int,
) -> dict[str, Any]:
    """Re-localisation success rate and mean prediction error over the scripted events."""
    n = len(events["target"])
    cfg = EnvConfig.from_any(env_config, num_obstacles=0, num_occlusions=0, max_steps=horizon)
    env = UAVSearchTrackEnv(cfg, num_envs=n, seed=seed)
    fill = make_fill(predictor, AccelerationDataset(p["w"], p["m"]), p, learn=False)
    tenv = TransformedEnv(env, fill)
    tenv.reset()
    td = env.place(
        uav_position=events["uav"],
        uav_heading=events["uav_heading"],
        target_position=events["target"],
        target_heading=events["target_heading"],
        occlusion=events["occlusion"],
    )
    td = fill._reset(None, td)
    policy = PriorPolicy(omega_max=cfg.omega_max)
    occ = events["occlusion"]
    ar = torch.arange(n)
    entered = torch.zeros(n, dtype=torch.bool)
    entered_at = torch.zeros(n)
    duration = torch.zeros(n)
    decided = torch.zeros(n, dtype=torch.bool)
    success = torch.zeros(n, dtype=torch.bool)
    err_sum, err_n = 0.0, 0
    first_plans: dict[int, dict[str, Any]] = {}
    for _ in range(horizon):
        td = tenv.step(policy(td))["next"]
        tgt = td["target_position"]
        c = tgt.round().long().clamp(0, cfg.size - 1)
        inside = occ[ar, c[:, 0], c[:, 1]]
        exited = entered & ~inside & ~decided
        success |= exited & td["target_visible"][:, 0]
        step = td["step_count"][:, 0].float()
        duration = torch.where(exited, step - entered_at, duration)
        decided |= exited
        entered_at = torch.where(inside & ~entered, step, entered_at)
        entered |= inside
        pred = td["target_predicted"][:, 0]
        if pred.any():
            k = fill.k.clamp(max=fill.m_max - 1)
            d = (fill.plan[ar, k] - tgt).norm(dim=1)
            err_sum += float(d[pred].sum())
            err_n += int(pred.sum())
            for w in pred.nonzero().squeeze(1).tolist():
                if w not in first_plans and int(fill.k[w]) == 0:
                    first_plans[w] = {"plan": fill.plan[w].clone(), "var": fill.plan_var[w].clone(), "truth": []}
        for w, rec in first_plans.items():
            if len(rec["truth"]) < fill.m_max:
                rec["truth"].append(tgt[w].clone())
        if bool(decided.all()):
            break
    valid = int(decided.sum())
    short = decided & (duration <= p["m_max"])  # occlusions the m_max-step prediction can bridge
    return {
        "events": valid,
        "success_rate": float(success[decided].float().mean()) if valid else float("nan"),
        "mean_error": err_sum / err_n if err_n else float("nan"),
        "predicted_steps": err_n,
        "occlusion_steps": float(duration[decided].mean()) if valid else float("nan"),
        "long_occlusions": float((duration[decided] > p["m_max"]).float().mean()) if valid else float("nan"),
        "success_short": float(success[short].float().mean()) if bool(short.any()) else float("nan"),
        "plans": first_plans,
    }


def plot_figure5(plans: dict[int, dict[str, Any]], path: Path) -> Path | None:
    """Predicted mean with a 2-sigma band vs the true target path, for two events."""
    plt = pyplot()
    full = [(w, r) for w, r in plans.items() if len(r["truth"]) >= 5]
    if not full:
        return None

    def turn(r: dict[str, Any]) -> float:  # how far the true path bends (wrapped heading change)
        t = torch.stack(r["truth"])
        d = t[1:] - t[:-1]
        a = torch.atan2(d[:, 1], d[:, 0])
        return abs(math.remainder(float(a[-1] - a[0]), 2 * math.pi))

    full.sort(key=lambda wr: turn(wr[1]))
    picks = [("straight target", full[0][1]), ("turning target", full[-1][1])]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.5), dpi=110)
    for ax, (title, r) in zip(axes, picks, strict=True):
        truth = torch.stack(r["truth"])
        k = len(truth)
        plan, sd = r["plan"][:k], r["var"][:k].clamp(min=0).sqrt()
        ax.plot(truth[:, 0], truth[:, 1], "k.-", label="true target")
        ax.plot(plan[:, 0], plan[:, 1], "C0.-", label="predicted mean")
        for (x, y), s in zip(plan.tolist(), sd.tolist(), strict=True):
            ax.add_patch(plt.Circle((x, y), 2 * s, color="C0", alpha=0.08))
        ax.set_title(f"{title}: {k} predicted steps (band: 2 sigma)")
        ax.set_aspect("equal")
        ax.legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path, dpi="figure")


def run_table2(cfg: DictConfig, out: Path) -> list[dict[str, Any]]:
    """Every row of Table 2 for the configured profile; writes table2.json/.md and figure5.png."""
    prof = cfg.profiles[cfg.profile]
    env_config = EnvConfig.from_any(cfg.env)
    p = predict_config(cfg.predict)
    sizes = [int(s) for s in prof.sizes]
    for s in sizes:
        if s < 0:
            raise ValueError(f"profiles.{cfg.profile}.sizes contains {s}: sizes must be >= 0")
    dataset = collect_dataset(env_config, p, int(prof.collect_worlds), max(sizes), int(cfg.seed))
    x_all, y_all = dataset.pairs()
    events = scripted_events(int(prof.events), env_config, tuple(cfg.occlusion_radius), int(cfg.seed) + 1)
    rows = []
    for s in sizes:
        predictor = make_predictor(p, int(cfg.seed))
        if s > 0:
            if len(x_all) < s:
                raise RuntimeError(f"collected only {len(x_all)} pairs, fewer than the size {s}")
            predictor.fit(x_all[:s], y_all[:s])
        res = run_events(predictor, p, env_config, events, int(cfg.event_horizon), int(cfg.seed) + 2)
        paper = PAPER_TABLE2.get(s, (None, None))
        rows.append(
            {
                "samples": s,
                "success_rate": res["success_rate"],
                "mean_error": res["mean_error"],
                "events": res["events"],
                "predicted_steps": res["predicted_steps"],
                "occlusion_steps": res["occlusion_steps"],
                "long_occlusions": res["long_occlusions"],
                "success_rate_short_occlusions": res["success_short"],
                "paper_success_rate": paper[0],
                "paper_mean_error": paper[1],
            }
        )
        print(
            f"  samples={s:5d}  success={res['success_rate']:.3f} (occlusions <= m_max: {res['success_short']:.3f})"
            f"  mean_error={res['mean_error']:.3f}"
            f"  (events {res['events']}, predicted steps {res['predicted_steps']}, occlusions last "
            f"{res['occlusion_steps']:.1f} steps on average, {res['long_occlusions']:.0%} longer than m_max)"
        )
        if s == max(sizes):
            plot_figure5(res["plans"], out / "figure5.png")
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "table2.json", {"config": OmegaConf.to_container(cfg, resolve=True), "rows": rows})
    lines = [
        "| samples | success rate | success, occlusion <= m_max | mean error (cells) | paper success | paper error |",
        "| ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        pe = "-" if r["paper_mean_error"] is None else f"{r['paper_mean_error']:.3f}"
        me = "-" if math.isnan(r["mean_error"]) else f"{r['mean_error']:.3f}"
        ps = "-" if r["paper_success_rate"] is None else f"{r['paper_success_rate']:.3f}"
        short = r["success_rate_short_occlusions"]
        lines.append(f"| {r['samples']} | {r['success_rate']:.3f} | {short:.3f} | {me} | {ps} | {pe} |")
    atomic_write(out / "table2.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    fitted = [r for r in rows if r["samples"] > 0]
    zero = [r for r in rows if r["samples"] == 0]
    short = [r["success_rate_short_occlusions"] for r in fitted]
    paper = [r["paper_success_rate"] for r in fitted if r["paper_success_rate"] is not None]
    if fitted and paper:
        ok = [r["success_rate"] for r in fitted]
        verdict = (
            (f"0 samples: {zero[0]['success_rate']:.3f} (paper 0.197); " if zero else "")
            + f"with data: success {min(ok):.2f}-{max(ok):.2f} overall, {min(short):.2f}-{max(short):.2f} on"
            f" occlusions <= m_max (paper {min(paper):.2f}-{max(paper):.2f}); mean error"
            f" {fitted[0]['mean_error']:.2f} -> {fitted[-1]['mean_error']:.2f} cells (paper 3.77 -> 3.47)"
        )
    else:
        verdict = "no fitted sizes in this profile"
    figures = ["figure5.png"] if (out / "figure5.png").exists() else []
    write_summary(out, "table2_prediction", cfg, figures, ["table2.json", "table2.md"], {"rows": rows}, PAPER, verdict)
    return rows


#: the run keys of conf/prediction.yaml (profile: checked against its profiles by validate)
PREDICTION_KEYS = {
    "seed": integer(0),
    "event_horizon": integer(1),
    "occlusion_radius": number_range(0),
}


def validate(cfg: Mapping[str, Any] | DictConfig) -> None:
    """One ValueError naming the first bad key (run keys, profile, env and predict groups)."""
    validate_config(cfg, PREDICTION_KEYS, also=("profile", "profiles"))
    profile(cfg)


@hydra.main(version_base=None, config_path=CONF_DIR, config_name="prediction")
def main(cfg: DictConfig) -> None:
    """Hydra entry point: Table 2 / Figure 5 in the run folder."""
    validate(cfg)
    run_table2(cfg, Path(hydra.core.hydra_config.HydraConfig.get().runtime.output_dir))


if __name__ == "__main__":
    main()
