"""The learning keys beyond the paper, one key each, and the diagnostics that motivated them."""

from __future__ import annotations

import math

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from tensordict import TensorDict
from test_train import ALGO as TRAIN_ALGO

from uav_torchrl.algos import make_actor, make_critic, make_env, make_loss
from uav_torchrl.algos.diagnostics import (
    compass_r,
    discounted_returns,
    held_out_diagnostics,
    pearson_r,
    prior_action,
)
from uav_torchrl.algos.factory import ActionBound
from uav_torchrl.baselines import PriorPolicy
from uav_torchrl.envs import EnvConfig
from uav_torchrl.training.update import update
from uav_torchrl.transforms import TrajectoryCentering

ALGO = {**TRAIN_ALGO, "critic_cells": [32, 32]}


class _Raw(torch.nn.Module):
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x


def _bound_grad(raw: list[float], upstream: list[float]) -> tuple[torch.Tensor, torch.Tensor, float]:
    x = torch.tensor(raw)[:, None].requires_grad_(True)
    bound = ActionBound(_Raw(), torch.tensor([-1.0]), torch.tensor([1.0]))
    y = bound(x)
    y.backward(torch.tensor(upstream)[:, None])
    return y.detach().squeeze(1), x.grad.squeeze(1), bound.stats["blocked"]


def test_clamp_bound_zeroes_the_gradient_outside_the_range():
    y, g, blocked = _bound_grad([-3.0, 0.5, 2.0, 2.0], [1.0, 1.0, 1.0, -1.0])
    assert torch.equal(y, torch.tensor([-1.0, 0.5, 1.0, 1.0]))
    assert torch.equal(g, torch.tensor([0.0, 1.0, 0.0, 0.0]))
    assert blocked == pytest.approx(0.75)


@settings(max_examples=40, deadline=None)
@given(
    theta=st.floats(-math.pi, math.pi),
    turn=st.floats(-math.pi, math.pi),
    shift=st.tuples(st.floats(-50, 50), st.floats(-50, 50)),
    seed=st.integers(0, 2**16),
)
def test_body_frame_history_is_invariant_to_rotating_and_moving_the_world(theta, turn, shift, seed):
    g = torch.Generator().manual_seed(seed)
    hist = torch.cumsum(torch.randn(1, 10, 2, generator=g, dtype=torch.float64), dim=1)
    rot = torch.tensor([[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]], dtype=torch.float64)
    moved = hist @ rot.T + torch.tensor(shift, dtype=torch.float64)
    body = TrajectoryCentering(frame="body")

    def run(h: torch.Tensor, heading: float) -> torch.Tensor:
        td = TensorDict({"uav_history": h, "uav_heading": torch.tensor([[heading]], dtype=torch.float64)}, [1])
        return body._call(td)["uav_history_centred"]

    assert torch.allclose(run(hist, theta), run(moved, theta + turn), atol=1e-8)


def test_body_frame_puts_the_past_of_a_straight_flight_behind_the_uav():
    theta = 0.7
    steps = torch.arange(5, dtype=torch.float64)[:, None] * torch.tensor([math.cos(theta), math.sin(theta)])
    td = TensorDict({"uav_history": steps[None], "uav_heading": torch.tensor([[theta]], dtype=torch.float64)}, [1])
    out = TrajectoryCentering(frame="body")._call(td)["uav_history_centred"][0]
    assert torch.allclose(out, torch.stack((torch.arange(-4.0, 1.0), torch.zeros(5)), 1).double(), atol=1e-6)
    world = TrajectoryCentering()._call(td.clone())["uav_history_centred"][0]
    assert torch.allclose(world, steps - steps[-1])
    with pytest.raises(ValueError, match="state.frame='north'"):
        TrajectoryCentering(frame="north")


def test_state_frame_key_reaches_the_env_transforms():
    env = make_env(EnvConfig(), {"frame": "body"}, num_envs=2, seed=0)
    assert any(getattr(t, "frame", None) == "body" for t in env.transform)


def test_reward_scale_multiplies_the_rewards_the_critic_sees():
    env = make_env(EnvConfig(max_steps=20), None, num_envs=4, seed=0)
    batch = env.rollout(20, PriorPolicy(), break_when_any_done=False).reshape(-1)
    seen = []

    actor, critic = make_actor(ALGO, env), make_critic(ALGO, env)
    loss, updater = make_loss(actor, critic, 0.99, 0.005)
    value_loss = loss.loss_value

    def spy(td):  # what the value loss (the critic's target) reads
        seen.append(td.get(("next", "reward")).clone())
        return value_loss(td)

    loss.loss_value = spy
    opt_a = torch.optim.Adam(loss.actor_network_params.flatten_keys().values(), lr=1e-3)
    opt_c = torch.optim.Adam(loss.value_network_params.flatten_keys().values(), lr=1e-3)
    out = update(loss, updater, opt_a, opt_c, batch.clone(), None, 0.0, reward_scale=0.1)
    assert torch.allclose(seen[0], 0.1 * batch.get(("next", "reward")))
    assert set(out) >= {"q_pred", "q_target", "actor_grad_norm", "zero_grad_share"}
    assert out["actor_grad_norm"] > 0 and 0.0 <= out["zero_grad_share"] <= 1.0


@pytest.mark.parametrize(
    "key,value,layer",
    [
        ("critic_activation", "relu", torch.nn.ReLU),
        ("critic_activation", "leaky_relu", torch.nn.LeakyReLU),
    ],
)
def test_critic_keys_change_the_critic(key, value, layer):
    env = make_env(EnvConfig(), None, num_envs=2, seed=0)
    assert not any(isinstance(m, layer) for m in make_critic(ALGO, env).modules())
    assert any(isinstance(m, layer) for m in make_critic({**ALGO, key: value}, env).modules())


def test_bad_critic_activation_is_named():
    env = make_env(EnvConfig(), None, num_envs=2, seed=0)
    with pytest.raises(ValueError, match="algo.critic_activation='gelu'"):
        make_critic({**ALGO, "critic_activation": "gelu"}, env)


def test_discounted_returns_by_hand():
    r = torch.tensor([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
    alive = torch.tensor([[True, True], [True, True], [True, False]])  # world 1 ends after step 1
    g = discounted_returns(r, alive, 0.5)
    expect = torch.tensor([[1 + 0.5 * 3 + 0.25 * 5, 2 + 0.5 * 4], [3 + 0.5 * 5, 4.0], [5.0, 0.0]])
    assert torch.allclose(g, expect)


def test_pearson_r_against_hand_values():
    x = torch.tensor([1.0, 2.0, 3.0, 4.0])
    assert pearson_r(x, 2 * x) == pytest.approx(1.0) and pearson_r(x, 5 - x) == pytest.approx(-1.0)
    # deviations (-1.5, -0.5, 0.5, 1.5) against (0.5, -0.5, -0.5, 0.5): covariance 0
    assert pearson_r(x, torch.tensor([1.0, 0.0, 0.0, 1.0])) == pytest.approx(0.0, abs=1e-12)
    # (-1.5, -0.5, 0.5, 1.5) . (-1, 0, 0, 1) = 3, norms sqrt(5) and sqrt(2): 3 / sqrt(10)
    assert pearson_r(x, torch.tensor([0.0, 1.0, 1.0, 2.0])) == pytest.approx(3 / math.sqrt(10))
    assert math.isnan(pearson_r(x, torch.ones(4))) and math.isnan(pearson_r(x[:3], x[:3]))


def test_compass_r_sees_a_heading_dependence_and_no_other():
    heading = torch.linspace(-math.pi, math.pi, 200)
    assert compass_r(0.3 * torch.sin(heading) - 0.1, heading) == pytest.approx(1.0, abs=1e-9)
    noise = torch.randn(4000, generator=torch.Generator().manual_seed(0))
    assert compass_r(noise, torch.rand(4000, generator=torch.Generator().manual_seed(1)) * 6.28) < 0.06


def test_prior_action_reads_the_policy_state_like_the_prior_policy():
    env = make_env(EnvConfig(), None, num_envs=32, seed=4)
    td = env.reset()
    for _ in range(8):
        td = env.step(PriorPolicy()(td))["next"]
    assert torch.allclose(prior_action(td["policy_observation"], 12, 10.0, 1.0), PriorPolicy()(td)["action"])


@pytest.mark.slow
def test_held_out_diagnostics_of_the_untrained_kbddpg_actor():
    from uav_torchrl.algos import TrainedAgent

    cfg = EnvConfig(max_steps=60)
    env = make_env(cfg, None, num_envs=1, seed=0)
    actor, critic = make_actor(ALGO, env), make_critic(ALGO, env)
    d = held_out_diagnostics(actor, critic, TrainedAgent(actor, None), cfg, episodes=4, seed=5)
    assert d["policy_shift"] == pytest.approx(0.0, abs=1e-6)  # the untrained actor is the prior
    assert -1.0 <= d["critic_corr"] <= 1.0 and math.isfinite(d["critic_bias"])
    assert d["bound_blocked_share"] == pytest.approx(d["prior_saturated_share"])  # clamp blocks every saturated state
    assert math.isnan(d["correction_cue_r"])  # no search cue in the state: nothing to follow


def test_td3_loss_key_builds_two_critics_and_sync_critic_copies_the_first():
    from torchrl.objectives import TD3Loss

    from uav_torchrl.algos.factory import critic_params, sync_critic

    env = make_env(EnvConfig(max_steps=20), None, num_envs=4, seed=0)
    actor, critic = make_actor(ALGO, env), make_critic(ALGO, env)
    loss, updater = make_loss(actor, critic, 0.99, 0.005, "td3")
    assert isinstance(loss, TD3Loss) and critic_params(loss).batch_size == torch.Size([2])
    batch = env.rollout(20, PriorPolicy(), break_when_any_done=False).reshape(-1)
    opt_a = torch.optim.Adam(loss.actor_network_params.flatten_keys().values(), lr=1e-2)
    opt_c = torch.optim.Adam(critic_params(loss).flatten_keys().values(), lr=1e-2)
    out = update(loss, updater, opt_a, opt_c, batch.clone(), None, 0.0)
    assert math.isfinite(out["loss_value"]) and math.isfinite(out["q_pred"])
    first = critic_params(loss)[0].flatten_keys()
    assert not all(torch.equal(p, first[k]) for k, p in TensorDict.from_module(critic).flatten_keys().items())
    sync_critic(loss, critic)
    assert all(torch.equal(p, first[k]) for k, p in TensorDict.from_module(critic).flatten_keys().items())
    with pytest.raises(ValueError, match="algo.loss='sac'"):
        make_loss(actor, critic, 0.99, 0.005, "sac")


def test_prior_weight_pulls_the_actor_back_to_its_start():
    import copy

    env = make_env(EnvConfig(max_steps=20), None, num_envs=8, seed=0)
    actor, critic = make_actor(ALGO, env), make_critic(ALGO, env)
    start = copy.deepcopy(actor)
    loss, updater = make_loss(actor, critic, 0.99, 0.005)
    batch = env.rollout(20, PriorPolicy(), break_when_any_done=False).reshape(-1)
    torch.manual_seed(0)
    with torch.no_grad():  # move the actor away from the prior
        for p in actor.parameters():
            p.add_(0.5 * torch.randn_like(p))

    def gap() -> float:
        with torch.no_grad():
            obs = batch.select("policy_observation")
            return float(((actor(obs.clone())["action"] - start(obs.clone())["action"]) ** 2).mean())

    before = gap()
    opt_a = torch.optim.Adam(loss.actor_network_params.flatten_keys().values(), lr=1e-2)
    opt_c = torch.optim.Adam(loss.value_network_params.flatten_keys().values(), lr=1e-3)
    for _ in range(30):
        update(loss, updater, opt_a, opt_c, batch.clone(), None, 0.0, anchor=start, anchor_weight=100.0)
    assert before > 0.01 and gap() < 0.5 * before


def test_learning_study_table_by_hand(tmp_path):
    import json

    from uav_torchrl.experiments.learning_study import study

    def job(folder, seed, start, trained):
        (folder / ".hydra").mkdir(parents=True)
        (folder / ".hydra" / "config.yaml").write_text(f"seed: {seed}\nepisodes: 40\n")
        (folder / ".hydra" / "overrides.yaml").write_text(f"- seed={seed}\n- episodes=40\n- state.frame=body\n")
        res = {}
        for k in ("tracking_steps", "search_success", "coverage", "collision", "reward"):
            res[k] = {
                p: {"mean": v, "ci_low": v, "ci_high": v, "n": 32}
                for p, v in (("start", start), ("trained", trained), ("difference", trained - start))
            }
        res["verdict"] = {"text": "", "helped": trained > start}
        (folder / "before_after.json").write_text(json.dumps(res))

    job(tmp_path / "body" / "0", 0, 100.0, 130.0)
    job(tmp_path / "body" / "1", 1, 110.0, 120.0)
    (tmp_path / "empty").mkdir()
    rows = study(tmp_path)
    assert len(rows) == 1 and rows[0]["seeds"] == [0, 1] and rows[0]["helped"] == 2
    diff = rows[0]["tracking_steps"]["difference"]
    assert diff["mean"] == pytest.approx(20.0)
    assert diff["ci_high"] - diff["mean"] == pytest.approx(12.706 * math.sqrt(200.0) / math.sqrt(2), rel=1e-4)
    assert "| body |" in (tmp_path / "study.md").read_text()
    with pytest.raises(ValueError, match="study_dir="):
        study(tmp_path / "empty")


@pytest.mark.slow
def test_fractional_updates_per_frame_and_the_before_after_comparison(tmp_path):
    import json

    from test_train import cfg_for

    from uav_torchrl.train import train

    over = {"env.max_steps": 40, "env.num_obstacles": 0, "warmup_frames": 20, "batch_size": 16, "frames_per_batch": 10}
    over.update({"eval_every": 0, "progress": False, "logger": "none", "episodes": 2, "updates_per_frame": 0.5})
    over.update({"final_eval_episodes": 3, "algo.actor_delay_frames": 0, "use_predictor": False})
    train(cfg_for(**over), tmp_path)
    timing = json.loads((tmp_path / "timing.json").read_text())
    # updates start once the buffer holds 20 frames (after the 2nd batch of 10): 0.5 per frame from then on
    assert timing["updates"] == (timing["frames"] - 10) // 2
    result = json.loads((tmp_path / "before_after.json").read_text())
    assert result["tracking_steps"]["start"]["n"] == 3 and result["verdict"]["text"].startswith("training ")
    diff = result["tracking_steps"]["difference"]["mean"]
    assert diff == pytest.approx(
        result["tracking_steps"]["trained"]["mean"] - result["tracking_steps"]["start"]["mean"]
    )


@pytest.mark.slow
def test_optuna_sweep_maximises_the_suite_objective(tmp_path):
    import subprocess
    import sys

    import yaml

    cmd = [sys.executable, "-m", "uav_torchrl.train", "--multirun", "hydra/sweeper=optuna"]
    cmd += ["hydra.sweeper.n_trials=2", "hydra.sweeper.direction=maximize", "hydra.sweeper.sampler.seed=0"]
    cmd += ["algo.prior_weight=interval(0.1,10)", "episodes=1", "env.max_steps=30", "warmup_frames=20"]
    cmd += ["batch_size=16", "frames_per_batch=10", "eval_every=0", "final_eval_episodes=2", "progress=false"]
    cmd += ["logger=none", f"hydra.sweep.dir={tmp_path}"]
    out = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    best = yaml.safe_load((tmp_path / "optimization_results.yaml").read_text())
    assert 0.1 <= best["best_params"]["algo.prior_weight"] <= 10
    assert sorted(p.name for p in tmp_path.iterdir() if p.is_dir()) == ["0", "1"]
    assert all((tmp_path / j / "before_after.json").exists() for j in ("0", "1"))


def test_update_reuses_the_actor_loss_action_and_skips_the_actor_while_delayed():
    from uav_torchrl.algos.factory import capture_actions, loss_parts

    env = make_env(EnvConfig(max_steps=20), None, num_envs=4, seed=0)
    batch = env.rollout(20, PriorPolicy(), break_when_any_done=False).reshape(-1)
    actor, critic = make_actor(ALGO, env), make_critic(ALGO, env)
    loss, updater = make_loss(actor, critic, 0.99, 0.005)
    with capture_actions(loss.actor_network) as seen:
        loss_parts(loss).actor(batch.clone())
    assert len(seen) == 1 and seen[0].requires_grad
    torch.testing.assert_close(seen[0].detach(), actor(batch.clone())["action"].detach())
    opt_a = torch.optim.Adam(loss.actor_network_params.flatten_keys().values(), lr=1e-2)
    opt_c = torch.optim.Adam(loss.value_network_params.flatten_keys().values(), lr=1e-2)
    before = [p.detach().clone() for p in loss.actor_network_params.flatten_keys().values()]
    out = update(loss, updater, opt_a, opt_c, batch.clone(), None, 0.0, train_actor=False)
    after = list(loss.actor_network_params.flatten_keys().values())
    assert all(torch.equal(a, b) for a, b in zip(before, after, strict=True))
    assert math.isnan(out["loss_actor"]) and math.isnan(out["actor_grad_norm"]) and not math.isnan(out["loss_value"])


def test_correction_gate_outputs_the_prior_exactly_while_its_flag_is_on():
    env = make_env(EnvConfig(max_steps=20), {"search_flag": True}, num_envs=8, seed=0)
    actor = make_actor({**ALGO, "correction_gate": "search"}, env)
    (bound,) = [m for m in actor.modules() if isinstance(m, ActionBound)]
    assert not any("_start" in k for k in actor.state_dict())  # the frozen reference is not trained or saved
    batch = env.rollout(20, PriorPolicy(), break_when_any_done=False).reshape(-1)
    obs = batch["policy_observation"].clone()
    obs[::2, -1], obs[1::2, -1] = 1.0, 0.0  # the searching flag (the last column) on in every other row
    torch.manual_seed(0)
    with torch.no_grad():  # the trained correction: move the KAN away from the prior
        for p in actor.parameters():
            p.add_(0.1 * torch.randn_like(p))
    pi0 = prior_action(obs, 12, 10.0, 1.0)
    x = obs.clone().requires_grad_(True)
    out = bound(x)
    assert torch.allclose(out[::2], pi0[::2], atol=1e-5)  # flag on: the prior, whatever the net learnt
    ungated = ActionBound(bound.net, bound.low, bound.high)(obs)
    assert torch.equal(out[1::2].detach(), ungated[1::2]) and not torch.allclose(ungated[1::2], pi0[1::2], atol=1e-2)
    out.sum().backward()
    grads = [p.grad for p in bound.net.parameters() if p.grad is not None]
    assert grads and any(float(g.abs().sum()) > 0 for g in grads)
    bound.net.zero_grad()
    bound(obs[::2].clone()).sum().backward()  # only gated rows: no gradient reaches the net
    assert all(p.grad is None or float(p.grad.abs().sum()) == 0 for p in bound.net.parameters())
    bound.to(torch.float64)  # .to() / casts reach the unregistered reference too (a GPU run moves it)
    assert all(p.dtype == torch.float64 for p in bound.start.parameters())
    torch.testing.assert_close(bound(obs.double())[::2], pi0[::2].double(), atol=1e-5, rtol=0)


def test_correction_gate_is_kbddpg_only_and_named():
    env = make_env(EnvConfig(max_steps=20), None, num_envs=2, seed=0)
    with pytest.raises(ValueError, match="algo.correction_gate='search': only KbDDPG"):
        make_actor({**ALGO, "name": "kan_ddpg", "correction_gate": "search"}, env)
    with pytest.raises(ValueError, match="algo.correction_gate='always'"):
        make_actor({**ALGO, "correction_gate": "always"}, env)


@pytest.mark.parametrize("kind", ["ddpg", "td3"])
def test_fused_soft_update_equals_torchrls_soft_update(kind):
    """FusedSoftUpdate (one _foreach_lerp_ over every target/source pair) moves every target parameter exactly
    as TorchRL's SoftUpdate does (Table 1's tau), also after a source parameter's storage was replaced."""
    import copy

    from torchrl.objectives import SoftUpdate

    from uav_torchrl.algos.losses import FusedSoftUpdate

    env = make_env(EnvConfig(max_steps=20), None, num_envs=2, seed=0)
    torch.manual_seed(0)
    actor, critic = make_actor(ALGO, env), make_critic(ALGO, env)
    ours, fused = make_loss(actor, critic, 0.99, 0.05, kind)
    theirs = copy.deepcopy(ours)
    assert isinstance(fused, FusedSoftUpdate)
    reference = SoftUpdate(theirs, tau=0.05)

    def targets(loss):
        return {k: v.clone() for k, v in TensorDict.from_module(loss).flatten_keys().items() if "target_" in k}

    def perturb(loss, seed):
        g = torch.Generator().manual_seed(seed)
        with torch.no_grad():
            for name in ("actor_network_params", "value_network_params", "qvalue_network_params"):
                params = getattr(loss, name, None)
                if params is not None:
                    for p in params.flatten_keys().values():
                        if p.requires_grad:
                            p.add_(torch.randn(p.shape, generator=g))

    before = targets(ours)
    for step in range(3):
        perturb(ours, step), perturb(theirs, step)
        fused.step(), reference.step()
        if step == 0:  # a source whose storage is replaced (as .to() would): the fused update follows it
            p = next(v for v in ours.actor_network_params.flatten_keys().values() if v.requires_grad)
            q = next(v for v in theirs.actor_network_params.flatten_keys().values() if v.requires_grad)
            p.data, q.data = p.data.clone(), q.data.clone()
    after_ours, after_theirs = targets(ours), targets(theirs)
    assert after_ours.keys() == after_theirs.keys()
    assert all(torch.equal(after_ours[k], after_theirs[k]) for k in after_ours)
    assert any(not torch.equal(after_ours[k], before[k]) for k in after_ours)  # the targets did move


def _hand_built_critic(activation: str, layer: int, n_off: int):
    """A small critic with zero weights, hidden biases +1 and the first ``n_off`` biases of hidden ``layer`` -1
    (those units are below 0 on every state), and 50 random (state, action) pairs to count them on."""
    env = make_env(EnvConfig(max_steps=20), None, num_envs=2, seed=0)
    critic = make_critic({**ALGO, "critic_activation": activation}, env)
    linears = [m for m in critic.modules() if isinstance(m, torch.nn.Linear)]
    with torch.no_grad():
        for lin in linears:
            lin.weight.zero_()
        for lin in linears[:2]:
            lin.bias.fill_(1.0)
        linears[layer].bias[:n_off] = -1.0
    obs = torch.randn(50, env.observation_spec["policy_observation"].shape[-1])
    act = torch.rand(50, 1) * 2 - 1
    return critic, env, obs, act


def test_dead_unit_share_counts_relu_units_off_on_every_state():
    """critic_dead_units: with zero weights, layer 1 biases +1 and 8 of layer 2's 32 biases -1, exactly 8 of the
    64 hidden units are 0 on every state; a tanh critic (the paper's) has none to count (NaN)."""
    from uav_torchrl.algos.diagnostics import dead_unit_share

    critic, env, obs, act = _hand_built_critic("relu", layer=1, n_off=8)
    assert dead_unit_share(critic, obs, act) == pytest.approx(8 / 64)
    tanh = make_critic({**ALGO, "critic_activation": "tanh"}, env)
    assert math.isnan(dead_unit_share(tanh, obs, act))


def test_dead_unit_share_of_a_leaky_critic_counts_units_below_zero_everywhere():
    """A leaky ReLU never outputs exactly 0: the units counted are those below 0 on every state (here 5 of
    layer 1's biases -1 with zero weights: 5 of 64), and a leaky unit still passes a gradient (slope 0.01)."""
    from uav_torchrl.algos.diagnostics import dead_unit_share

    critic, _, obs, act = _hand_built_critic("leaky_relu", layer=0, n_off=5)
    assert dead_unit_share(critic, obs, act) == pytest.approx(5 / 64)
    leaky = next(m for m in critic.modules() if isinstance(m, torch.nn.LeakyReLU))
    x = torch.tensor([-2.0], requires_grad=True)
    leaky(x).sum().backward()
    assert float(x.grad) == pytest.approx(0.01)


@pytest.mark.parametrize("argv", [["somedir"], ["study_dir=x", "extra=1"], []])
def test_learning_study_main_usage(argv):
    """A bare word (a forgotten ``study_dir=``), an unknown key or no key gets the usage line, not a ValueError."""
    from uav_torchrl.experiments.learning_study import main

    with pytest.raises(SystemExit, match="usage: python -m uav_torchrl.experiments.learning_study"):
        main(argv)
