"""GP predictor (Sec 3.3): windows, integration, GP fit on a known function, mode machine, I/O."""

from __future__ import annotations

import math

import pytest
import torch
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from tensordict import TensorDict
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import check_env_specs

from uav_torchrl.envs import UAVSearchTrackEnv
from uav_torchrl.predict import (
    PREDICT,
    SEARCH,
    TRACK,
    AccelerationDataset,
    GPAccelerationPredictor,
    TargetPredictorFill,
    integrate,
    second_difference,
    sliding_pairs,
)


def test_sliding_pairs_by_hand():
    # a_t = (t, -t) for t = 0..5, w = 2, m = 1: pairs t = 0..3
    acc = torch.stack([torch.arange(6.0), -torch.arange(6.0)], dim=1)
    x, y = sliding_pairs(acc, 2, 1)
    assert x.tolist() == [[0, 0, 1, -1], [1, -1, 2, -2], [2, -2, 3, -3], [3, -3, 4, -4]]
    assert y.tolist() == [[2, -2], [3, -3], [4, -4], [5, -5]]


def test_windows_with_gaps_are_dropped_and_short_episodes_skipped():
    acc = torch.ones(8, 2)
    acc[3] = float("nan")  # a gap in tracking
    x, y = sliding_pairs(acc, 2, 1)
    # windows start at 0..5; those covering index 3 (starts 1, 2, 3) are dropped
    assert len(x) == 3 and not x.isnan().any() and not y.isnan().any()
    assert sliding_pairs(torch.ones(2, 2), 2, 1)[0].shape == (0, 4)


def test_dataset_keeps_the_most_recent_episodes():
    ds = AccelerationDataset(w=2, m=1, max_episodes=2)
    for k in range(3):
        ds.add_episode(torch.full((5, 2), float(k)))
    assert ds.num_pairs() == 6  # 2 episodes x (5 - (w + m) + 1) pairs
    x, _ = ds.pairs()
    assert set(x[:, 0].tolist()) == {1.0, 2.0}
    ds.add_episode(torch.full((5, 2), float("nan")))  # nothing observed: not stored
    assert len(ds.episodes) == 2
    assert ds.pairs(limit=1)[0].tolist() == [[2.0, 2.0, 2.0, 2.0]]


def test_second_difference_by_hand():
    p = torch.tensor([[0.0, 0.0], [1.0, 0.0], [3.0, 1.0], [6.0, 3.0]])
    a = second_difference(p)
    assert a[:2].isnan().all()
    assert a[2:].tolist() == [[1.0, 1.0], [1.0, 1.0]]


def test_integrate_accelerations_by_hand():
    # p0 = (0, 0), v0 = (1, 0), a = (0, 1) then (0, 1): v1 = (1, 1), p1 = (1, 1); v2 = (1, 2), p2 = (2, 3)
    pos, var = integrate(
        torch.zeros(1, 2),
        torch.tensor([[1.0, 0.0]]),
        torch.tensor([[[0.0, 1.0], [0.0, 1.0]]]),
        torch.full((1, 2, 2), 0.5),
    )
    assert pos.tolist() == [[[1.0, 1.0], [2.0, 3.0]]]
    # var(v) = 0.5, 1.0; var(p) = 0.5, 1.5
    assert var.tolist() == [[0.5, 1.5]]


def test_gp_recovers_a_sinusoid():
    t = torch.arange(2000.0)
    acc = torch.stack([0.2 * torch.sin(0.07 * t), 0.2 * torch.cos(0.05 * t)], dim=1)
    x, y = sliding_pairs(acc[:1600], 20, 10)
    gp = GPAccelerationPredictor(w=20, m=10).fit(x[:1500], y[:1500])
    xq, yq = sliding_pairs(acc[1700:], 20, 10)
    mean, var = gp.predict(xq[:64])
    assert mean.shape == (64, 10, 2) and var.shape == (64, 10, 2)
    assert float((mean.flatten(1) - yq[:64]).abs().max()) < 0.01  # amplitude 0.2
    assert float(var.max()) < 1e-2
    far, far_var = gp.predict(torch.full((1, 40), 5.0))  # far from the data: prior variance
    assert float(far_var.min()) > 10 * float(var.max())


def test_gp_refuses_bad_input_and_round_trips(tmp_path):
    gp = GPAccelerationPredictor(w=2, m=1)
    with pytest.raises(ValueError, match="NaN"):
        gp.fit(torch.tensor([[float("nan"), 0, 0, 0]]), torch.zeros(1, 2))
    with pytest.raises(RuntimeError, match="before fit"):
        gp.predict(torch.zeros(1, 4))
    x = torch.randn(50, 4)
    y = torch.randn(50, 2)
    gp.fit(x, y)
    gp.save(tmp_path / "gp.pt")
    back = GPAccelerationPredictor.load(tmp_path / "gp.pt")
    assert torch.allclose(back.predict(x[:5])[0], gp.predict(x[:5])[0])
    (tmp_path / "bad.pt").write_bytes((tmp_path / "gp.pt").read_bytes()[:100])  # truncated
    with pytest.raises(ValueError, match="corrupt"):
        GPAccelerationPredictor.load(tmp_path / "bad.pt")
    with pytest.raises(ValueError, match="w=2, m=1"):
        GPAccelerationPredictor(w=3, m=1).load_state_dict(gp.state_dict())


def test_gp_state_leaves_the_cholesky_factor_out_and_reloads_bit_for_bit():
    """The N x N factor is recomputed on load: the state is ~N/40 times smaller, the predictions identical,
    and a state written with the factor (an older format) still loads."""
    gp = GPAccelerationPredictor(w=3, m=2, learn_iters=5).fit(torch.randn(300, 6), torch.randn(300, 4))
    state = gp.state_dict()
    assert "chol" not in state
    back = GPAccelerationPredictor(w=3, m=2)
    back.load_state_dict(state)
    xq = torch.randn(7, 6)
    for a, b in zip(back.predict(xq), gp.predict(xq), strict=True):
        assert torch.equal(a, b)
    old = GPAccelerationPredictor(w=3, m=2)
    old.load_state_dict({**state, "chol": gp._chol})
    assert torch.equal(old.predict(xq)[1], gp.predict(xq)[1])
    with pytest.raises(ValueError, match="inconsistent"):
        old.load_state_dict({**state, "chol": gp._chol[:5]})


@pytest.mark.parametrize("kw,key", [({"w": 0}, "w"), ({"m": -1}, "m"), ({"lengthscale": -1.0}, "lengthscale")])
def test_bad_predictor_parameters_are_named(kw, key):
    with pytest.raises(ValueError, match=f"predict.{key}="):
        GPAccelerationPredictor(**kw)


def test_bad_fill_parameters_are_named():
    gp, ds = GPAccelerationPredictor(), AccelerationDataset()
    with pytest.raises(ValueError, match="predict.sigma_thresh=0"):
        TargetPredictorFill(gp, ds, sigma_thresh=0)
    with pytest.raises(ValueError, match="predict.max_episodes=0"):
        AccelerationDataset(max_episodes=0)


class ConstantGP(GPAccelerationPredictor):
    """A 'fitted' predictor returning zero accelerations with a chosen variance (scripted tests)."""

    def __init__(self, var: float = 0.01, **kw):
        super().__init__(**kw)
        self.var = var
        self._x = torch.zeros(1, 2 * self.w)

    def predict(self, xq):
        b = xq.shape[0]
        return torch.zeros(b, self.m, 2), torch.full((b, self.m, 2), self.var)


def scripted_td(visible, step, target_xy, uav=(50.0, 50.0)):
    """One-world TensorDict as the env would emit it, the target at ``target_xy`` when visible."""
    rel = torch.tensor(target_xy) - torch.tensor(uav)
    obs = torch.tensor([[rel.norm(), math.atan2(rel[1], rel[0])]]) if visible else torch.tensor([[12.0, 0.0]])
    return TensorDict(
        {
            "target_obs": obs,
            "target_visible": torch.tensor([[visible]]),
            "uav_position": torch.tensor([uav]),
            "uav_heading": torch.zeros(1, 1),
            "step_count": torch.tensor([[step]]),
        },
        batch_size=[1],
    )


def run_script(fill, visibility):
    """Target moving +0.5 x per step; returns (mode, predicted, target_obs) per step."""
    fill._alloc(1, 200, torch.device("cpu"))
    out = []
    for t, v in enumerate(visibility):
        td = fill._call(scripted_td(bool(v), t, (45.0 + 0.5 * t, 50.0)))
        out.append((int(td["mode"]), bool(td["target_predicted"]), td["target_obs"][0].clone()))
    return out


def test_mode_machine_track_lose_predict_and_reacquire():
    fill = TargetPredictorFill(
        ConstantGP(w=4, m=3), AccelerationDataset(w=4, m=3), accel_window=3, m_max=5, learn=False
    )
    vis = [0, 0] + [1] * 8 + [0, 0, 0] + [1]
    out = run_script(fill, vis)
    modes = [o[0] for o in out]
    assert modes[:2] == [SEARCH, SEARCH] and modes[2:10] == [TRACK] * 8
    assert modes[10:13] == [PREDICT] * 3 and modes[13] == TRACK
    # constant velocity +0.5 x from the line fit: at step 10 the target is predicted at x = 45 + 5 = 50
    rho, phi = out[10][2].tolist()
    assert rho == pytest.approx(0.0, abs=1e-4)
    rho12, phi12 = out[12][2].tolist()
    assert rho12 == pytest.approx(1.0, abs=1e-4) and phi12 == pytest.approx(0.0, abs=1e-4)


def test_mode_machine_gives_up_after_m_max_steps_and_on_variance():
    fill = TargetPredictorFill(
        ConstantGP(w=4, m=3), AccelerationDataset(w=4, m=3), accel_window=3, m_max=5, learn=False
    )
    out = run_script(fill, [1] * 8 + [0] * 8)
    assert [o[0] for o in out[8:]] == [PREDICT] * 5 + [SEARCH] * 3
    noisy = TargetPredictorFill(
        ConstantGP(var=5.0, w=4, m=3),
        AccelerationDataset(w=4, m=3),
        accel_window=3,
        m_max=5,
        sigma_thresh=20.0,
        learn=False,
    )
    out = run_script(noisy, [1] * 8 + [0] * 8)
    # position variance: cumsum(cumsum(5)) = 5, 15, 30: the third predicted step exceeds 20
    assert [o[0] for o in out[8:12]] == [PREDICT, PREDICT, SEARCH, SEARCH]


def test_no_training_data_means_no_prediction():
    fill = TargetPredictorFill(
        GPAccelerationPredictor(w=4, m=3), AccelerationDataset(w=4, m=3), accel_window=3, learn=False
    )
    out = run_script(fill, [1] * 8 + [0] * 3)
    assert [o[0] for o in out[8:]] == [SEARCH] * 3 and not any(o[1] for o in out)


def test_short_track_cannot_be_predicted():
    fill = TargetPredictorFill(ConstantGP(w=4, m=3), AccelerationDataset(w=4, m=3), accel_window=3, learn=False)
    out = run_script(fill, [1, 1, 1, 0, 0])  # fewer than w + 2 tracked steps
    assert [o[0] for o in out[3:]] == [SEARCH, SEARCH]


def test_fallback_predicts_a_short_track_at_constant_velocity():
    """predict.fallback_steps: positions 45, 45.5, 46 seen (velocity_window 4 holds 3 of them), then lost."""
    fill = TargetPredictorFill(
        ConstantGP(w=4, m=3), AccelerationDataset(w=4, m=3), accel_window=3, m_max=5, fallback_steps=3, learn=False
    )
    out = run_script(fill, [1, 1, 1, 0, 0, 0, 0, 0])
    assert [o[0] for o in out[3:]] == [PREDICT] * 3 + [SEARCH] * 2
    assert all(o[1] for o in out[3:6]) and not any(o[1] for o in out[6:])
    for t, x in zip((3, 4, 5), (46.5, 47.0, 47.5), strict=True):  # the line through the seen points, continued
        rho, phi = out[t][2].tolist()
        assert rho == pytest.approx(50.0 - x, abs=1e-4) and abs(phi) == pytest.approx(math.pi, abs=1e-4)


def test_fallback_from_one_sighting_stands_still_and_works_without_a_fitted_gp():
    fill = TargetPredictorFill(
        GPAccelerationPredictor(w=4, m=3), AccelerationDataset(w=4, m=3), accel_window=3, fallback_steps=2, learn=False
    )
    out = run_script(fill, [0, 0, 1, 0, 0, 0])  # seen once, at x = 46
    assert [o[0] for o in out[3:]] == [PREDICT, PREDICT, SEARCH]
    assert [o[2][0].item() for o in out[3:5]] == pytest.approx([4.0, 4.0], abs=1e-4)


def test_fallback_leaves_gp_plans_alone():
    kw = {"accel_window": 3, "m_max": 5, "learn": False}
    plain = TargetPredictorFill(ConstantGP(w=4, m=3), AccelerationDataset(w=4, m=3), **kw)
    paper = run_script(plain, [1] * 8 + [0] * 8)
    fb = TargetPredictorFill(ConstantGP(w=4, m=3), AccelerationDataset(w=4, m=3), fallback_steps=2, **kw)
    out = run_script(fb, [1] * 8 + [0] * 8)
    assert [o[0] for o in out] == [o[0] for o in paper]  # five GP steps, not two fallback steps
    assert all(torch.equal(a[2], b[2]) for a, b in zip(out, paper, strict=True))


@settings(max_examples=40, deadline=None)
@given(
    start=st.tuples(st.floats(-50, 50), st.floats(-50, 50)),
    vel=st.tuples(st.floats(-2, 2), st.floats(-2, 2)),
    seen=st.lists(st.booleans(), min_size=4, max_size=4).filter(lambda v: v[-1]),
)
def test_fallback_continues_any_noise_free_line_through_the_seen_points(start, vel, seen):
    """Positions p_j = start + j vel at the seen steps among the last four (the newest always seen): the plan
    is p_{t-1} + k vel for k = 1.. when two or more were seen, p_{t-1} held when only one was."""
    gp, data = ConstantGP(w=4, m=3), AccelerationDataset(w=4, m=3)
    fill = TargetPredictorFill(gp, data, accel_window=3, m_max=6, fallback_steps=6)
    fill._alloc(1, 50, torch.device("cpu"))
    s0, v = torch.tensor(start), torch.tensor(vel)
    for j, on in enumerate(seen):  # hist[:, -5:-1] = p_{t-4} .. p_{t-1}; hist[:, -1] = now (lost)
        fill.hist[0, -5 + j] = s0 + j * v if on else float("nan")
    fill._fallback(torch.tensor([0]))
    last = s0 + 3 * v
    k = torch.arange(1, 7, dtype=torch.float32)[:, None]
    expected = last + k * v if sum(seen) >= 2 else last.expand(6, 2)
    torch.testing.assert_close(fill.plan[0], expected, atol=1e-3, rtol=1e-4)
    assert (fill.plan_var[0] == 0).all()


def test_bad_fallback_steps_are_named():
    gp, ds = GPAccelerationPredictor(), AccelerationDataset()
    with pytest.raises(ValueError, match="predict.fallback_steps=21: at most m_max = 20"):
        TargetPredictorFill(gp, ds, m_max=20, fallback_steps=21)
    with pytest.raises(ValueError, match="predict.fallback_steps=-1"):
        TargetPredictorFill(gp, ds, fallback_steps=-1)


@pytest.mark.parametrize("num_envs", [1, 8])
def test_fill_env_specs(num_envs):
    env = UAVSearchTrackEnv(num_envs=num_envs, seed=0)
    check_env_specs(TransformedEnv(env, TargetPredictorFill(GPAccelerationPredictor(), AccelerationDataset())))


def test_fill_partial_resets_commit_data_and_refit():
    from uav_torchrl.baselines import PriorPolicy

    env = UAVSearchTrackEnv(num_envs=8, seed=0, max_steps=80)
    fill = TargetPredictorFill(GPAccelerationPredictor(learn_iters=2), AccelerationDataset(), refit_every=4)
    tenv = TransformedEnv(env, fill)
    r = tenv.rollout(400, PriorPolicy(), break_when_any_done=False)  # worlds end at 80 steps or on collision
    assert set(r["next", "mode"].unique().tolist()) <= {SEARCH, TRACK, PREDICT}
    assert len(fill.dataset.episodes) > 0  # finished episodes were committed at their resets
    x, y = fill.dataset.pairs()
    assert len(x) > 0 and not x.isnan().any() and not y.isnan().any()
    assert fill.predictor.fitted  # refitted between episodes
    tracked = r["next", "mode"] == TRACK
    assert torch.equal(tracked, r["next", "target_visible"])


def test_state_pipeline_with_predictor_fill():
    from uav_torchrl.transforms import make_state_transforms

    env = UAVSearchTrackEnv(num_envs=4, seed=0)
    fill = TargetPredictorFill(GPAccelerationPredictor(), AccelerationDataset())
    tenv = TransformedEnv(env, make_state_transforms(env.config, predictor_fill=fill))
    check_env_specs(tenv)
    td = tenv.reset()
    assert torch.equal(td["policy_observation"][:, -1].bool(), td["target_known"][:, 0])


@pytest.mark.slow
def test_table2_quick_profile_runs(tmp_path):
    import json
    import os
    import subprocess
    import sys

    cmd = [
        sys.executable,
        "-m",
        "uav_torchrl.experiments.prediction",
        "profiles.quick.events=64",
        "profiles.quick.sizes=[0,50]",
        f"hydra.run.dir={tmp_path}",
    ]
    out = subprocess.run(
        cmd, cwd=tmp_path, capture_output=True, text=True, timeout=600, env=dict(os.environ, MPLBACKEND="Agg")
    )
    assert out.returncode == 0, out.stderr
    rows = json.loads((tmp_path / "table2.json").read_text())["rows"]
    assert [r["samples"] for r in rows] == [0, 50]
    assert rows[0]["predicted_steps"] == 0 and rows[1]["predicted_steps"] > 0  # 0 samples: no prediction
    assert (tmp_path / "table2.md").exists()


def test_quadratic_acceleration_filter():
    from uav_torchrl.predict.fill import quadratic_accel_filter

    assert quadratic_accel_filter(3).tolist() == [1.0, -2.0, 1.0]  # the plain second difference
    c = quadratic_accel_filter(7)
    t = torch.arange(7.0)
    for a in (0.0, 0.3, -1.2):  # exact on any quadratic path, whatever its offset and velocity
        assert float((c * (2.0 - 0.7 * t + 0.5 * a * t * t)).sum()) == pytest.approx(a, abs=1e-5)
    # white position noise of variance s^2 becomes s^2 * sum c^2: 6 for the second difference, 0.0476 for 7
    assert float((c * c).sum()) == pytest.approx(1 / 21, rel=1e-4)


def _scripted_fill(**kw) -> TargetPredictorFill:
    """The scripted tests' fill: a constant-velocity 'GP', m_max = 5, no learning; ``kw`` adds keys."""
    return TargetPredictorFill(
        ConstantGP(w=4, m=3), AccelerationDataset(w=4, m=3), accel_window=3, m_max=5, learn=False, **kw
    )


def _spiral_goals(anchor, uav, heading, spacing, v, steps):
    """The spiral of predict.relocalise_steps by its definition, step by step in plain math: rings ``spacing`` apart
    from half a spacing out, started at the UAV's angle round ``anchor``, turning its way, the goal 2 v ahead."""
    b = spacing / (2 * math.pi)
    rel = (uav[0] - anchor[0], uav[1] - anchor[1])
    theta0 = math.atan2(rel[1], rel[0])
    spin = 1.0 if rel[0] * math.sin(heading) - rel[1] * math.cos(heading) >= 0 else -1.0
    turned, goals = 0.0, []
    for _ in range(steps):
        angle = turned + 2 * v / max(spacing / 2 + b * turned, 1.0)
        r = spacing / 2 + b * angle
        goals.append((anchor[0] + r * math.cos(theta0 + spin * angle), anchor[1] + r * math.sin(theta0 + spin * angle)))
        turned += v / (spacing / 2 + b * turned)
    return goals


def test_relocalise_flies_a_spiral_round_the_last_prediction_for_n_steps_then_searches():
    """predict.relocalise_steps: the target (x = 45 + 0.5 t) is tracked 8 steps, predicted 5 (m_max) at +0.5 x
    per step to x = 51, then the bearing of the spiral round (51, 50) for N = 4 steps, then search."""
    fill = _scripted_fill(relocalise_steps=4, relocalise_spacing=15.0)
    out = run_script(fill, [1] * 8 + [0] * 12)
    assert [o[0] for o in out[8:]] == [PREDICT] * 9 + [SEARCH] * 3
    assert all(o[1] for o in out[8:17]) and not any(o[1] for o in out[17:])
    expected = _spiral_goals((51.0, 50.0), (50.0, 50.0), 0.0, 15.0, 3.0, 4)
    for (rho, phi), (gx, gy) in zip((o[2].tolist() for o in out[13:17]), expected, strict=True):
        assert 50.0 + rho * math.cos(phi) == pytest.approx(gx, abs=1e-3)  # the UAV at (50, 50), heading 0
        assert 50.0 + rho * math.sin(phi) == pytest.approx(gy, abs=1e-3)
    radii = [math.hypot(gx - 51.0, gy - 50.0) for gx, gy in expected]
    assert radii[0] > 7.5 and radii == sorted(radii)  # outward from half a spacing
    plain = run_script(_scripted_fill(), [1] * 8 + [0] * 12)  # relocalise_steps = 0 (the paper): search at once
    assert [o[0] for o in plain[8:]] == [PREDICT] * 5 + [SEARCH] * 7


def test_relocalise_stops_at_a_sighting_and_a_new_loss_is_predicted_not_spiralled():
    fill = _scripted_fill(relocalise_steps=50)
    vis = [1] * 8 + [0] * 8 + [1] * 8 + [0] * 3
    modes = [o[0] for o in run_script(fill, vis)]
    assert modes[13:16] == [PREDICT] * 3  # the spiral
    assert modes[16:24] == [TRACK] * 8
    assert modes[24:] == [PREDICT] * 3 and int(fill.reloc_left[0]) == 0  # the GP's plan again


@settings(max_examples=30, deadline=None)
@given(
    anchor=st.tuples(st.floats(20, 100), st.floats(20, 100)),
    uav=st.tuples(st.floats(20, 100), st.floats(20, 100)),
    heading=st.floats(-math.pi, math.pi),
    spacing=st.floats(5.0, 24.0),
)
def test_relocalise_spiral_matches_its_definition_for_any_start(anchor, uav, heading, spacing):
    rel = (uav[0] - anchor[0], uav[1] - anchor[1])
    assume(abs(rel[0] * math.sin(heading) - rel[1] * math.cos(heading)) > 1e-3)  # the sense is a tie on the line
    fill = TargetPredictorFill(
        ConstantGP(w=4, m=3),
        AccelerationDataset(w=4, m=3),
        accel_window=3,
        relocalise_steps=5,
        relocalise_spacing=spacing,
    )
    fill._alloc(1, 50, torch.device("cpu"))
    w = torch.tensor([0])
    fill._start_spiral(w, torch.tensor([anchor]), torch.tensor([uav]), torch.tensor([heading]))
    for gx, gy in _spiral_goals(anchor, uav, heading, spacing, 3.0, 5):
        got = fill._spiral_point(w, 6.0)[0]
        assert got.tolist() == pytest.approx([gx, gy], abs=1e-3)
        fill.turned[w] += 3.0 / (spacing / 2 + spacing / (2 * math.pi) * fill.turned[w])


def test_bad_relocalise_keys_are_named():
    gp, ds = ConstantGP(w=4, m=3), AccelerationDataset(w=4, m=3)
    with pytest.raises(ValueError, match="predict.relocalise_steps=-1"):
        TargetPredictorFill(gp, ds, accel_window=3, relocalise_steps=-1)
    with pytest.raises(ValueError, match="predict.relocalise_spacing=0"):
        TargetPredictorFill(gp, ds, accel_window=3, relocalise_spacing=0.0)
