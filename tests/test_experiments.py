"""Figure experiments: every quick profile end to end, the report (and its refusal of missing inputs),
the statistics and helpers they share."""

from __future__ import annotations

import json
import math
import os
import shutil

import pytest
import torch
from conftest import run_module
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_torchrl.experiments.report import EXPERIMENTS, build_report, latest
from uav_torchrl.stats import t_ci

QUICK = {  # module -> experiment folder (each run writes <root>/<folder>/quick/run/)
    "uav_torchrl.experiments.prediction": "table2_prediction",
    "uav_torchrl.experiments.fig6_density": "fig6_density",
    "uav_torchrl.experiments.fig7_alpha": "fig7_alpha",
    "uav_torchrl.experiments.fig8_10_search": "fig8_10_search",
    "uav_torchrl.experiments.fig9_targets": "fig9_targets",
    "uav_torchrl.experiments.fig11_12_training": "fig11_12_training",
    "uav_torchrl.experiments.fig13_14_scenarios": "fig13_14_scenarios",
}


def _run_quick_profiles(root):
    """Every experiment's quick profile, each in <root>/<folder>/quick/run/."""
    for module, folder in QUICK.items():
        run_dir = root / folder / "quick" / "run"
        run_dir.mkdir(parents=True)
        out = run_module(module, "profile=quick", cwd=run_dir)
        assert out.returncode == 0, f"{module}: {out.stderr[-3000:]}"


@pytest.mark.slow
def test_every_quick_profile_writes_its_outputs_and_the_report_renders_them(tmp_path):
    """One test, not two sharing a module fixture: pytest-xdist 3.8's ``loadgroup`` does not keep a group on one
    worker under pytest 9.2 (it rewrites ``item._nodeid``, which pytest 9.2 no longer reads), so two tests ran the
    ~3 min of quick experiments once each."""
    quick_root = tmp_path / "experiments"
    _run_quick_profiles(quick_root)
    assert {e[0] for e in EXPERIMENTS} == set(QUICK.values())
    for folder in QUICK.values():
        run_dir = quick_root / folder / "quick" / "run"
        summary = json.loads((run_dir / "summary.json").read_text())
        assert summary["experiment"] == folder and summary["profile"] == "quick"
        assert summary["figures"] and summary["verdict"]
        for f in summary["figures"] + summary["data"]:
            assert (run_dir / f).stat().st_size > 0, f

    report = build_report(quick_root, tmp_path / "report", ["full", "quick"])
    text = report.read_text()
    for folder, title, _ in EXPERIMENTS:
        summary = json.loads((quick_root / folder / "quick" / "run" / "summary.json").read_text())
        assert f"## {title}" in text and summary["verdict"] in text
        for fig in summary["figures"]:
            assert (tmp_path / "report" / f"{folder}_{fig}").exists()
    # remove one figure: the strict report is refused (naming it) and the old report is left as it was
    figure = quick_root / "fig9_targets" / "quick" / "run" / "figure9.png"
    shutil.move(figure, tmp_path / "away.png")
    with pytest.raises(ValueError, match=r"fig9_targets: .*figure9.png"):
        build_report(quick_root, tmp_path / "report", ["full", "quick"])
    assert report.read_text() == text
    loose = build_report(quick_root, tmp_path / "loose", ["full", "quick"], strict=False).read_text()
    assert "## Figure 9\n\nNot rendered: missing input(s)" in loose
    assert not (tmp_path / "loose" / "fig9_targets_figure9.png").exists()
    assert "![Figure 6" in loose  # the complete ones still are


def test_report_takes_the_run_written_last_not_the_last_name(tmp_path):
    """A hand-named run folder (``s38``) sorts after every dated one by name; the report takes the newest summary."""
    runs = tmp_path / "fig6_density" / "full"
    for i, folder in enumerate(["s38", "2026-12-24_06-00-00", "2026-12-24_07-00-00"]):
        (runs / folder).mkdir(parents=True)
        (runs / folder / "summary.json").write_text("{}")
        os.utime(runs / folder / "summary.json", (1_000_000 + i, 1_000_000 + i))
    assert latest(tmp_path, "fig6_density", ["full"]) == runs / "2026-12-24_07-00-00"
    os.utime(runs / "s38" / "summary.json", (2_000_000, 2_000_000))  # rewritten since: now the newest
    assert latest(tmp_path, "fig6_density", ["full"]) == runs / "s38"
    assert latest(tmp_path, "fig6_density", ["quick"]) is None


def test_report_with_no_results_is_refused(tmp_path):
    with pytest.raises(ValueError, match="table2_prediction: .*summary.json"):
        build_report(tmp_path / "nothing", tmp_path / "report", ["full", "quick"])
    assert not (tmp_path / "report" / "README.md").exists()


def test_report_refuses_a_corrupt_summary(tmp_path):
    run = tmp_path / "fig6_density" / "quick" / "x"
    run.mkdir(parents=True)
    (run / "summary.json").write_text("{not json")
    with pytest.raises(ValueError, match="fig6_density: .*unreadable"):
        build_report(tmp_path, tmp_path / "report", ["quick"])


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-100, 100), min_size=2, max_size=30))
def test_t_interval_matches_scipy(values):
    from scipy import stats

    v = torch.tensor(values, dtype=torch.float64)
    ci = t_ci(v)
    n = len(values)
    half = stats.t.ppf(0.975, n - 1) * float(v.std(unbiased=True)) / math.sqrt(n)
    assert ci["n"] == n and math.isclose(ci["mean"], float(v.mean()), abs_tol=1e-9)
    assert math.isclose(ci["ci_high"] - ci["mean"], half, rel_tol=2e-3, abs_tol=1e-9)


def test_t_interval_edge_cases():
    assert t_ci(torch.tensor([float("nan")]))["n"] == 0
    one = t_ci(torch.tensor([3.0]))
    assert one["mean"] == 3.0 and math.isnan(one["ci_low"])


def test_train_config_matches_what_hydra_composes():
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from uav_torchrl.experiments.common import CONF, train_config

    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        composed = compose(config_name="train", overrides=["algo=ddpg", "episodes=7"])
    ours = train_config("ddpg", composed.env, episodes=7)
    a = OmegaConf.to_container(composed, resolve=True)
    b = OmegaConf.to_container(ours, resolve=True)
    a.pop("hydra", None)
    assert a == b


def test_experiment_inputs_are_checked(tmp_path):
    from omegaconf import OmegaConf

    from uav_torchrl.experiments.common import agent_checkpoint, profile
    from uav_torchrl.experiments.fig11_12_training import read_run

    cfg = OmegaConf.create({"profile": "huge", "profiles": {"quick": {}}})
    with pytest.raises(ValueError, match="profile='huge'"):
        profile(cfg)
    (tmp_path / "x.pt").write_text("no")
    with pytest.raises(ValueError, match="checkpoint=.*corrupt"):
        agent_checkpoint(OmegaConf.create({"checkpoint": str(tmp_path / "x.pt")}), tmp_path)
    with pytest.raises(ValueError, match="not a training run"):
        read_run(tmp_path)


def test_training_curves_from_sweep_folders_match_a_hand_computation(tmp_path):
    """Two sweep folders (one run per seed) -> per-episode mean and 95% t-interval over the seeds."""
    from omegaconf import OmegaConf

    from uav_torchrl.experiments.common import CONF
    from uav_torchrl.experiments.fig11_12_training import run

    logs = {0: [(-10.0, 1.0, 0.0), (5.0, 0.0, 40.0)], 1: [(-20.0, 1.0, 2.0), (15.0, 0.0, 60.0)]}
    for seed, rows in logs.items():
        d = tmp_path / f"sweep{seed}" / "0"
        d.mkdir(parents=True)
        (d / "resolved_config.yaml").write_text(f"seed: {seed}\nalgo:\n  name: ddpg\n")
        lines = ["episode,reward,collision,tracking_steps"]
        lines += [f"{i + 1},{r},{c},{t}" for i, (r, c, t) in enumerate(rows)]
        (d / "episodes.csv").write_text("\n".join(lines) + "\n")
    cfg = OmegaConf.load(CONF / "experiments" / "fig11_12_training.yaml")
    cfg.pop("defaults")
    cfg.pop("hydra")
    cfg.profile = "full"
    cfg.algos = ["ddpg"]
    cfg.smooth = 1
    cfg.sweep_dir = [str(tmp_path / "sweep0"), str(tmp_path / "sweep1")]
    out = tmp_path / "out"
    out.mkdir()
    summary = run(cfg, out)
    rows = (out / "training_curves.csv").read_text().splitlines()
    header = rows[0].split(",")
    second = dict(zip(header, rows[2].split(","), strict=True))
    # episode 2 rewards 5 and 15: mean 10, s = 7.0711, t_{0.975,1} = 12.706 -> half width 63.53
    assert float(second["reward"]) == pytest.approx(10.0)
    assert float(second["reward_ci_high"]) - 10.0 == pytest.approx(12.706 * 7.0710678 / math.sqrt(2), rel=1e-4)
    assert float(second["tracking_steps"]) == pytest.approx(50.0)
    assert summary["results"]["ddpg"]["seeds"] == 2
    assert summary["results"]["ddpg"]["collision_first1"]["mean"] == pytest.approx(1.0)
    # a third folder holding ddpg seed 0 again (e.g. another alpha's run): refused, naming both runs
    shutil.copytree(tmp_path / "sweep0", tmp_path / "sweep2")
    cfg.sweep_dir = [*cfg.sweep_dir, str(tmp_path / "sweep2")]
    with pytest.raises(ValueError, match=r"sweep0/0 and .*sweep2/0 are both ddpg seed 0"):
        run(cfg, out)


def test_alpha_sweep_takes_only_its_algorithms_checkpoints(tmp_path):
    """Fig 7 reads alpha and seed from each sweep run and skips runs of another algorithm or another seed."""
    from omegaconf import OmegaConf

    from uav_torchrl.algos.checkpoint import CHECKPOINT_FORMAT, CONFIG_SECTIONS, POLICY_KEYS, RESUME_KEYS
    from uav_torchrl.experiments.fig7_alpha import checkpoints

    def ckpt(algo: str, alpha: float) -> dict:  # every field a checkpoint must have, None where this test needs none
        config = {"algo": {"name": algo}, "env": {"alpha": alpha}, "state": {}, "predict": None}  # schema defaults
        assert set(config) == set(CONFIG_SECTIONS)
        return {**dict.fromkeys(POLICY_KEYS + RESUME_KEYS), "format": CHECKPOINT_FORMAT, "algo": algo, "config": config}

    runs = [("kbddpg", 0.015, 0, "checkpoint.pt"), ("ddpg", 0.015, 0, "checkpoint.pt")]
    runs += [("kbddpg", 0.015, 3, "policy.pt"), ("kbddpg", 0.03, 2, "policy.pt")]  # seed 3: not the profile's
    for i, (algo, alpha, seed, name) in enumerate(runs):  # policy.pt: an export_policy file (docs/data/)
        d = tmp_path / "sweep" / str(i)
        d.mkdir(parents=True)
        torch.save(ckpt(algo, alpha), d / name)
        (d / "resolved_config.yaml").write_text(f"seed: {seed}\n")
    torch.save(ckpt("kbddpg", 0.9), d / "checkpoint.pt")
    profiles = {"full": {"seeds": [0, 1, 2]}}
    cfg = {"sweep_dir": str(tmp_path / "sweep"), "policy": "kbddpg", "profile": "full", "profiles": profiles}
    cfg = OmegaConf.create(cfg)
    found = checkpoints(cfg, tmp_path)  # a folder with both files: its checkpoint.pt
    assert [(a, s) for a, s, _ in found] == [(0.015, 0), (0.9, 2)]
    (d / "checkpoint.pt").unlink()
    assert [(a, s, p.rsplit("/", 1)[-1]) for a, s, p in checkpoints(cfg, tmp_path)][1] == (0.03, 2, "policy.pt")
    # the same (alpha, seed) in a second folder (e.g. an alpha-0.015 run landed twice): refused, naming both
    shutil.copytree(tmp_path / "sweep" / "0", tmp_path / "again" / "0")
    cfg.sweep_dir = [str(tmp_path / "sweep"), str(tmp_path / "again")]
    with pytest.raises(ValueError, match=r"sweep/0 and .*again/0 are both kbddpg alpha 0.015 seed 0"):
        checkpoints(cfg, tmp_path)
    cfg.sweep_dir = str(tmp_path / "sweep")
    cfg.policy = "kan_ddpg"
    with pytest.raises(ValueError, match="policy='kan_ddpg'"):
        checkpoints(cfg, tmp_path)
    cfg.policy, cfg.profiles.full.seeds = "kbddpg", [5]
    with pytest.raises(ValueError, match=r"seeds \[5\]"):
        checkpoints(cfg, tmp_path)


def test_fig7_paired_by_world_matches_a_hand_computation():
    """Per world the mean over seeds minus the reference alpha's, then the mean and 95% interval over worlds."""
    from uav_torchrl.experiments.fig7_alpha import paired_by_world

    per_alpha = {  # alpha -> one coverage tensor per seed over worlds 0, 1
        0.015: [torch.tensor([0.5, 0.4]), torch.tensor([0.7, 0.6])],
        0.03: [torch.tensor([0.2, 0.5]), torch.tensor([0.4, 0.5])],
    }
    paired = paired_by_world(per_alpha, 0.015)
    # world 0: 0.3 - 0.6 = -0.3; world 1: 0.5 - 0.5 = 0.0 -> mean -0.15, s = 0.2121, half = 1.96 s / sqrt(2)
    assert paired[0.03]["mean"] == pytest.approx(-0.15)
    half = 1.959964 * math.sqrt(0.045) / math.sqrt(2)
    assert paired[0.03]["ci_high"] - paired[0.03]["mean"] == pytest.approx(half, rel=1e-5)
    assert paired[0.015]["mean"] == 0.0 and paired[0.03]["n"] == 2


def test_fig7_verdict_needs_both_ends_below_the_peak_paired_by_world():
    """A median peak at 0.015 is a match only if 0.005 and 0.03 lie below it paired by world (interval under 0)."""
    from uav_torchrl.experiments.fig7_alpha import shape_verdict

    alphas = [0.005, 0.01, 0.015, 0.02, 0.03]

    def paired(low_end: float, high_end: float) -> dict:
        return {0.005: {"ci_high": low_end}, 0.01: {"ci_high": 0.1}, 0.03: {"ci_high": high_end}}

    assert shape_verdict(alphas, 0.015, paired(-0.01, -0.002)) == "match"
    assert shape_verdict(alphas, 0.015, paired(-0.01, 0.004)).startswith("partial (both ends")  # flat at one end
    assert shape_verdict(alphas, 0.015, None).startswith("partial (both ends")  # no paired reference
    assert shape_verdict(alphas, 0.01, paired(-0.01, -0.01)) == "partial"  # another inner peak
    assert shape_verdict(alphas, 0.03, paired(-0.01, -0.01)) == "miss"


def test_fig12_start_verdict_counts_a_collision_tie_by_tracking():
    """Inside the safety filter every agent collides ~never: a tie goes to the longer tracking, a loss stays one."""
    from uav_torchrl.experiments.fig11_12_training import better_start

    def res(coll: float, track: float) -> dict:
        return {"collision_first10": {"mean": coll}, "tracking_steps_first10": {"mean": track}}

    assert better_start(res(0.4, 50.0), res(1.0, 0.0), 10)  # the paper's case: fewer collisions
    assert better_start(res(0.0, 300.0), res(0.0, 20.0), 10)  # a tie at 0, longer tracking
    assert not better_start(res(0.0, 20.0), res(0.0, 300.0), 10)  # a tie, shorter tracking
    assert not better_start(res(0.1, 300.0), res(0.0, 20.0), 10)  # more collisions: tracking cannot buy it back
