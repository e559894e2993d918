"""Evaluation harness: statistics, metric bookkeeping, fixed suites, outputs and bad input."""

from __future__ import annotations

import json
import math

import pytest
import torch
from conftest import run_module
from tensordict import TensorDict

from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv
from uav_torchrl.envs.search_track_env import wrap_angle
from uav_torchrl.episodes import run_batch
from uav_torchrl.evaluate import evaluate_policy, write_results
from uav_torchrl.policies import make_policy
from uav_torchrl.stats import mean_ci, proportion_ci


def test_wilson_interval_by_hand():
    ci = proportion_ci(5, 10)  # centre 0.5, half-width 1.96 sqrt(0.025 + 0.009604) / 1.38416
    assert ci["mean"] == 0.5
    assert ci["ci_low"] == pytest.approx(0.2366, abs=1e-4) and ci["ci_high"] == pytest.approx(0.7634, abs=1e-4)
    zero = proportion_ci(0, 20)
    assert zero["ci_low"] == pytest.approx(0.0, abs=1e-12) and 0.15 < zero["ci_high"] < 0.17


def test_mean_interval_by_hand_and_nan_dropped():
    ci = mean_ci(torch.tensor([1.0, 2.0, 3.0, 4.0, float("nan")]))
    half = 1.959963984540054 * math.sqrt(5 / 3) / 2  # s = sqrt(5/3), n = 4
    assert ci["n"] == 4 and ci["mean"] == 2.5
    assert ci["ci_high"] - 2.5 == pytest.approx(half)


class ScriptedEnv:
    """Duck-typed env whose target visibility follows a script (one column per world)."""

    def __init__(self, visible: list[list[int]], terminated_at: list[int | None]):
        self.vis = torch.tensor(visible, dtype=torch.bool)  # [T + 1, n], row 0 = reset
        self.num_envs = self.vis.shape[1]
        self.config = EnvConfig(max_steps=self.vis.shape[0] - 1)
        self.term = terminated_at
        self.t = 0

    def _td(self):
        n, t = self.num_envs, self.t
        term = torch.tensor([[x is not None and t >= x] for x in self.term])
        trunc = torch.full((n, 1), t >= self.config.max_steps)
        return TensorDict(
            {
                "target_visible": self.vis[t][:, None],
                "step_count": torch.full((n, 1), t),
                "reward": torch.ones(n, 1),
                "coverage": torch.full((n, 1), t / 100),
                "terminated": term,
                "done": term | trunc,
            },
            batch_size=[n],
        )

    def reset(self):
        self.t = 0
        return self._td()

    def step(self, td):
        self.t += 1
        return TensorDict({"next": self._td()}, batch_size=[self.num_envs])


def test_loss_and_relocalisation_counting_on_scripted_visibility():
    # window 3. world 0: seen at reset, lost at 2, back at 4 (2 steps: relocalised), lost at 6, never back
    # world 1: never seen. world 2: first seen at 3, lost at 5, back at 9 (4 steps > 3: failed),
    #          lost again at 10 with the episode ending at 10: undecidable, not counted
    script = [  # t:  w0 w1 w2
        [1, 0, 0],  # 0
        [1, 0, 0],  # 1
        [0, 0, 0],  # 2
        [0, 0, 1],  # 3
        [1, 0, 1],  # 4
        [1, 0, 0],  # 5
        [0, 0, 0],  # 6
        [0, 0, 0],  # 7
        [0, 0, 0],  # 8
        [0, 0, 1],  # 9
        [0, 0, 0],  # 10
    ]
    m = run_batch(ScriptedEnv(script, [None, None, None]), lambda td: td, relocalise_window=3)
    assert m["losses"].tolist() == [2.0, 0.0, 1.0]
    assert m["relocalised"].tolist() == [1.0, 0.0, 0.0]
    assert m["search_success"].tolist() == [1.0, 0.0, 1.0]
    assert m["first_detection"][0] == 0 and m["first_detection"][2] == 3 and m["first_detection"][1].isnan()
    assert m["tracking_steps"].tolist() == [3.0, 0.0, 3.0]  # steps 1..10 only: the reset is not a step
    assert m["length"].tolist() == [10.0, 10.0, 10.0]
    # hold rate: w0 seen at reset, 3 of steps 1..10 in view; w2 first seen at 3, 3 of steps 3..10 (8 steps)
    assert m["hold_rate"][0] == pytest.approx(0.3) and m["hold_rate"][2] == pytest.approx(3 / 8)
    assert m["hold_rate"][1].isnan()


def test_paired_comparison_pairs_undefined_metrics_over_worlds_both_defined():
    from uav_torchrl.evaluate import COMPARE_FIELDS, paired_comparison

    nan = float("nan")
    a = {k: torch.tensor([1.0, 2.0, 3.0]) for k in COMPARE_FIELDS}
    b = {k: torch.tensor([2.0, 2.0, 5.0]) for k in COMPARE_FIELDS}
    a["first_detection"], b["first_detection"] = torch.tensor([10.0, nan, 30.0]), torch.tensor([4.0, 7.0, nan])
    out = paired_comparison(a, b, 3, 0)
    fd = out["first_detection"]
    assert fd["start"]["mean"] == 20.0 and fd["trained"]["mean"] == 5.5  # each side over its own finds
    assert fd["difference"]["mean"] == -6.0 and fd["difference"]["n"] == 1  # world 0 only: 4 - 10
    assert out["tracking_steps"]["difference"]["mean"] == pytest.approx(1.0)


def test_finished_worlds_are_masked():
    script = [[1, 1]] + [[0, 1]] * 6
    m = run_batch(ScriptedEnv(script, [2, None]), lambda td: td)
    assert m["length"].tolist() == [2.0, 6.0]
    assert m["collision"].tolist() == [1.0, 0.0]
    assert m["reward"].tolist() == [2.0, 6.0]
    assert m["coverage"].tolist() == pytest.approx([0.02, 0.06])


def test_suite_is_the_same_for_every_policy():
    cfg = EnvConfig(max_steps=60)

    def target_paths(name):
        env = UAVSearchTrackEnv(cfg, num_envs=6, seed=77)
        pol = make_policy(name, cfg)
        td = env.reset()
        paths = [td["target_position"]]
        for _ in range(60):
            td = env.step(pol(td))["next"]
            paths.append(td["target_position"])
        return torch.stack(paths)

    assert torch.equal(target_paths("prior"), target_paths("cpp"))
    assert torch.equal(target_paths("prior"), target_paths("random_walk"))


def test_evaluate_policy_batches_and_outputs(tmp_path):
    cfg = EnvConfig(max_steps=50, size=80)
    summary, data = evaluate_policy("prior", cfg, episodes=5, batch_size=2, suite_seed=3)
    assert data["reward"].shape == (5,)
    summary2, data2 = evaluate_policy("prior", cfg, episodes=5, batch_size=2, suite_seed=3)
    assert torch.equal(data["reward"], data2["reward"])
    write_results(tmp_path, "prior", {"episodes": 5}, summary, data)
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert set(saved["metrics"]) >= {"coverage", "collision_rate", "relocalisation_rate", "tracking_steps"}
    lines = (tmp_path / "episodes.csv").read_text().splitlines()
    assert len(lines) == 6 and lines[0].startswith("episode,reward")
    assert not list(tmp_path.glob("*.tmp"))


@pytest.mark.parametrize(
    "kw,msg",
    [
        ({"episodes": 0}, "episodes=0"),
        ({"batch_size": -1}, "batch_size=-1"),
        ({"policy_name": "teleport"}, "policy='teleport'"),
    ],
)
def test_bad_input_is_named(kw, msg):
    args = {"policy_name": "prior", "env_config": EnvConfig(), **kw}
    with pytest.raises(ValueError, match=msg):
        evaluate_policy(**args)


@pytest.mark.slow
@pytest.mark.parametrize("policy", ["cpp", "random_walk", "prior"])
def test_evaluate_entry_point(tmp_path, policy):
    out = run_module("uav_torchrl.evaluate", f"policy={policy}", "episodes=8", "env.max_steps=100", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "collision_rate" in out.stdout and "95% CI" in out.stdout
    assert (tmp_path / "metrics.json").exists() and (tmp_path / "episode_0.png").exists()


@pytest.mark.slow
def test_evaluate_entry_point_rejects_bad_episodes(tmp_path):
    out = run_module("uav_torchrl.evaluate", "episodes=0", cwd=tmp_path)
    assert out.returncode != 0 and "episodes=0" in out.stderr
    assert not (tmp_path / "metrics.json").exists()


@pytest.mark.parametrize("k_p", [float("nan"), -1.0, float("inf")])
def test_bad_prior_gain_is_named(k_p):
    from uav_torchrl.envs import EnvConfig
    from uav_torchrl.evaluate import evaluate_policy

    with pytest.raises(ValueError, match=r"^k_p="):
        evaluate_policy("prior", EnvConfig(max_steps=5), episodes=1, k_p=k_p)


@pytest.mark.parametrize("policy", ["prior", "random_walk"])
def test_suite_worlds_do_not_depend_on_batch_size_or_suite_length(policy):
    from uav_torchrl.envs import EnvConfig
    from uav_torchrl.evaluate import evaluate_policy

    cfg = EnvConfig(max_steps=60, sigma_g=0.05)
    runs = {bs: evaluate_policy(policy, cfg, episodes=6, batch_size=bs, suite_seed=7)[1] for bs in (6, 4, 1)}
    short = evaluate_policy(policy, cfg, episodes=3, batch_size=2, suite_seed=7)[1]
    for key in ("reward", "coverage", "tracking_steps", "collision", "length"):
        torch.testing.assert_close(runs[6][key], runs[4][key], equal_nan=True)
        torch.testing.assert_close(runs[6][key], runs[1][key], equal_nan=True)
        torch.testing.assert_close(runs[6][key][:3], short[key], equal_nan=True)  # a prefix is the smaller suite
    other = evaluate_policy(policy, cfg, episodes=6, batch_size=6, suite_seed=8)[1]
    assert not torch.equal(runs[6]["reward"], other["reward"])  # and the suite seed does change the worlds


@pytest.mark.parametrize("fmt", ["mp4", "gif"])
def test_evaluate_writes_videos_that_read_back(tmp_path, fmt):
    import imageio.v2 as imageio

    from uav_torchrl.envs import EnvConfig
    from uav_torchrl.evaluate import evaluate_policy
    from uav_torchrl.viz.video import BAR

    cfg = EnvConfig(max_steps=30)
    _, data = evaluate_policy("cpp", cfg, episodes=3, picture_dir=tmp_path, videos=2, video_format=fmt)
    assert sorted(p.name for p in tmp_path.glob(f"*.{fmt}")) == [f"episode_0.{fmt}", f"episode_1.{fmt}"]
    for w in range(2):
        frames = imageio.mimread(tmp_path / f"episode_{w}.{fmt}", memtest=False)
        assert len(frames) == int(data["length"][w]) + 1  # the reset frame and one per step
        h, width = frames[0].shape[:2]
        side, bar = cfg.size * 3, BAR * 3  # scale 3; MP4 pads to 16-pixel blocks
        assert (h, width) == (
            (side + bar, side) if fmt == "gif" else (-(-(side + bar) // 16) * 16, -(-side // 16) * 16)
        )


def test_compare_start_reproduces_the_training_before_after(tmp_path, monkeypatch):
    import json

    from test_train import cfg_for

    from uav_torchrl.algos import agent_from_checkpoint
    from uav_torchrl.envs import EnvConfig
    from uav_torchrl.evaluate import compare_to_start, start_agent_from_checkpoint
    from uav_torchrl.train import train

    over = {"episodes": 1, "env.max_steps": 40, "warmup_frames": 10, "batch_size": 8, "frames_per_batch": 10}
    over |= {"eval_every": 0, "final_eval_episodes": 3, "eval_suite_seed": 7, "progress": False}
    over |= {"algo.actor_delay_frames": 0}
    cfg = cfg_for(**over)
    train(cfg, tmp_path)
    env_config = EnvConfig.from_any(cfg.env)  # the training env (the default's filter and coverage reward)
    ck = str(tmp_path / "checkpoint.pt")
    again = compare_to_start(
        start_agent_from_checkpoint(ck, env_config), agent_from_checkpoint(ck, env_config), env_config, 3, 7
    )
    logged = json.loads((tmp_path / "before_after.json").read_text())
    for k in ("tracking_steps", "reward"):
        for part in ("start", "trained"):
            assert again[k][part]["mean"] == pytest.approx(logged[k][part]["mean"], abs=1e-4)
    # the start of an agent read by agent_from_checkpoint needs no second read of the checkpoint
    import uav_torchrl.algos.checkpoint as checkpoint_module

    agent = agent_from_checkpoint(ck, env_config)
    assert agent.algo is not None and agent.algo["name"] == "kbddpg"

    def no_read(*args, **kwargs):
        raise AssertionError("checkpoint read twice")

    monkeypatch.setattr(checkpoint_module, "load_checkpoint", no_read)
    start = start_agent_from_checkpoint(ck, env_config, agent)
    assert start.actor is not agent.actor


def test_compare_start_needs_a_checkpoint():
    from test_config import _compose

    from uav_torchrl.evaluate import validate

    with pytest.raises(ValueError, match=r"^compare_start=True: needs checkpoint"):
        validate(_compose("evaluate", compare_start=True))


class ObstacleScriptedEnv(ScriptedEnv):
    """ScriptedEnv whose sensed obstacle (world bearing ``bearing[t][w]``, None = not in view) and fill mode follow
    a script; the UAV's heading turns by 0.3 rad per step, so phi_o = bearing - heading changes even when the
    obstacle's world bearing does not."""

    def __init__(self, bearing, mode, terminated_at):
        super().__init__([[0] * len(bearing[0])] * len(bearing), terminated_at)
        self.bearing, self.mode = bearing, torch.tensor(mode, dtype=torch.long)

    def _td(self):
        td = super()._td()
        t, n = self.t, self.num_envs
        heading = torch.full((n,), 0.3 * t)
        seen = torch.tensor([b is not None for b in self.bearing[t]])
        world = torch.tensor([b if b is not None else 0.0 for b in self.bearing[t]])
        td["uav_heading"] = heading[:, None]
        td["obstacle_visible"] = seen[:, None]
        td["obstacle_obs"] = torch.stack((torch.full((n,), 5.0), wrap_angle(world - heading)), dim=1)
        td["mode"] = self.mode[t][:, None]
        return td


def test_collision_mode_and_corner_traps_by_hand():
    """World 0 flips between east (0) and north (1.57) and collides at step 5 (in track mode): a corner trap.
    World 1 collides at step 5 with a steady bearing: not one. World 2 flips and never collides: 0. World 3 flips
    once (not enough) and collides at 5 in predict mode."""
    e, n_ = 0.0, 1.57
    bearing = [  # decision states t = 0 .. 5; the collision happens on the step from t = 4
        [e, 1.0, e, e],
        [n_, 1.0, n_, e],
        [e, 1.1, e, e],
        [n_, 1.0, n_, e],
        [e, 1.0, e, n_],
        [n_, 1.0, n_, n_],
    ]
    mode = [[0, 0, 0, 2], [1, 0, 0, 2], [1, 0, 0, 2], [1, 0, 0, 2], [1, 0, 0, 2], [1, 0, 0, 2]]
    m = run_batch(ObstacleScriptedEnv(bearing, mode, [5, 5, None, 5]), lambda td: td)
    assert m["collision"].tolist() == [1.0, 1.0, 0.0, 1.0]
    assert m["collision_flip"].tolist() == [1.0, 0.0, 0.0, 0.0]
    assert m["collision_mode"][0] == 1 and m["collision_mode"][1] == 0 and m["collision_mode"][3] == 2
    assert m["collision_mode"][2].isnan()


def test_an_agent_trained_inside_the_filter_is_named_when_flown_without_it(tmp_path, capsys):
    """env.shield_horizon is a dynamics key, not an observed one: the evaluation keeps its own value and says so."""
    from test_train import cfg_for

    from uav_torchrl.algos import agent_from_checkpoint
    from uav_torchrl.envs import EnvConfig
    from uav_torchrl.train import train

    over = {"episodes": 1, "env.max_steps": 20, "warmup_frames": 10, "batch_size": 8, "frames_per_batch": 10}
    over |= {"eval_every": 0, "final_eval_episodes": 0, "progress": False, "env.shield_horizon": 2}
    train(cfg_for(**over), tmp_path)
    ck = str(tmp_path / "checkpoint.pt")
    without = EnvConfig(max_steps=20)
    agent = agent_from_checkpoint(ck, without)
    assert agent.dynamics_env == {"shield_horizon": 2}
    assert agent.dynamics_notes(without) == [
        "note: the agent was trained with env.shield_horizon=2; this evaluation flies env.shield_horizon=0"
    ]
    assert agent.dynamics_notes(EnvConfig(max_steps=20, shield_horizon=2)) == []
    # the experiments evaluate a checkpoint through evaluate_policy: it names the difference too
    from uav_torchrl.evaluate import evaluate_policy

    capsys.readouterr()
    evaluate_policy("checkpoint", without, episodes=1, checkpoint=ck)
    assert "note: the agent was trained with env.shield_horizon=2" in capsys.readouterr().out
    evaluate_policy("checkpoint", EnvConfig(max_steps=20, shield_horizon=2), episodes=1, checkpoint=ck)
    assert "note:" not in capsys.readouterr().out


def test_relocalise_overrides_reach_the_checkpoints_predictor_and_need_one(tmp_path):
    """evaluate relocalise_steps / relocalise_spacing: the checkpoint's fill flies them, every other predict key and
    the GP's fit as trained; null leaves the agent as it is; without a checkpoint, or a predictor, a named error."""
    from test_config import _compose
    from test_train import cfg_for

    from uav_torchrl.algos import agent_from_checkpoint
    from uav_torchrl.evaluate import validate, with_predict_overrides
    from uav_torchrl.predict import TargetPredictorFill
    from uav_torchrl.train import train

    over = {"episodes": 1, "env.max_steps": 20, "warmup_frames": 10, "batch_size": 8, "frames_per_batch": 10}
    over |= {"eval_every": 0, "final_eval_episodes": 0, "progress": False}
    train(cfg_for(**over), tmp_path)
    env_config = EnvConfig(max_steps=20)
    agent = agent_from_checkpoint(str(tmp_path / "checkpoint.pt"), env_config)
    assert with_predict_overrides(agent, {"relocalise_steps": None, "relocalise_spacing": None}) is agent
    spiral = with_predict_overrides(agent, {"relocalise_steps": 150, "relocalise_spacing": None})
    assert spiral.predict == {**agent.predict, "relocalise_steps": 150}
    assert spiral.predictor_state is agent.predictor_state and spiral.actor is agent.actor
    fill = spiral.wrap(UAVSearchTrackEnv(env_config, num_envs=1)).transform
    assert isinstance(fill, TargetPredictorFill)
    assert (fill.relocalise_steps, fill.relocalise_spacing) == (150, agent.predict.get("relocalise_spacing", 20.0))
    import dataclasses

    with pytest.raises(ValueError, match=r"^relocalise_steps=150: the checkpoint was trained without the predictor"):
        with_predict_overrides(dataclasses.replace(agent, predict=None), {"relocalise_steps": 150})
    with pytest.raises(ValueError, match=r"^relocalise_spacing=15.0: needs checkpoint"):
        validate(_compose("evaluate", relocalise_spacing=15.0))


def test_planner_k_p_sets_only_the_coverage_planners_avoidance():
    """evaluate planner_k_p: policy=cpp flies CoveragePathPlanner(k_p=planner_k_p); k_p stays the prior's
    and the oracle's; any other policy (or a checkpoint) is a named error rather than a silent no-op."""
    from test_config import _compose

    from uav_torchrl.baselines import CoveragePathPlanner
    from uav_torchrl.evaluate import suite_world_seed, validate

    cfg = EnvConfig(max_steps=120, shield_horizon=3)
    _, paper = evaluate_policy("cpp", cfg, episodes=6, suite_seed=11)
    _, prior_gain = evaluate_policy("cpp", cfg, episodes=6, suite_seed=11, k_p=0.0)
    _, filter_only = evaluate_policy("cpp", cfg, episodes=6, suite_seed=11, planner_k_p=0.0)
    assert torch.equal(paper["coverage"], prior_gain["coverage"])  # k_p is not the planner's
    assert not torch.equal(paper["coverage"], filter_only["coverage"])
    # by hand: the same worlds flown by CoveragePathPlanner(k_p=0)
    env = UAVSearchTrackEnv(cfg, num_envs=6, seed=11, world_seeds=[suite_world_seed(11, j) for j in range(6)])
    by_hand = run_batch(env, CoveragePathPlanner(cfg, k_p=0.0), 20)
    torch.testing.assert_close(by_hand["coverage"], filter_only["coverage"])
    with pytest.raises(ValueError, match=r"^planner_k_p=0.0: only policy=cpp"):
        validate(_compose("evaluate", planner_k_p=0.0))  # policy=prior
    validate(_compose("evaluate", planner_k_p=0.0, policy="cpp"))
