"""``target_unseen_steps`` (env) and ``state.flag_hold`` (the target flag held after a loss; beyond the paper)."""

from __future__ import annotations

import pytest
import torch
from conftest import flag_inputs, perturbed_gate_rollout
from test_train import ALGO

from uav_torchrl.algos.factory import ActionBound
from uav_torchrl.baselines import PriorPolicy
from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv
from uav_torchrl.transforms import PolicyObservation, make_state_transforms


def test_unseen_steps_count_from_the_last_sighting_by_hand():
    cfg = EnvConfig(max_steps=150)
    env = UAVSearchTrackEnv(cfg, num_envs=24, seed=5)
    td = env.rollout(150, PriorPolicy(), break_when_any_done=False)
    vis = torch.cat((td["target_visible"][:, :1, 0], td["next", "target_visible"][..., 0]), dim=1)
    got = torch.cat((td["target_unseen_steps"][:, :1, 0], td["next", "target_unseen_steps"][..., 0]), dim=1)
    assert vis.any() and (~vis).any()
    for w in range(vis.shape[0]):  # a plain loop: 0 in view, +1 after, never seen = max_steps + 1
        count = 0 if vis[w, 0] else cfg.max_steps + 1
        for t in range(vis.shape[1]):
            if t > 0:
                count = 0 if vis[w, t] else min(count + 1, cfg.max_steps + 1)
            assert int(got[w, t]) == count, (w, t)


def test_flag_hold_keeps_the_target_flag_on_for_k_steps_after_a_loss():
    unseen = torch.tensor([[0], [3], [4]])
    td = flag_inputs(u=unseen)
    td["tv"] = torch.tensor([[True], [False], [False]])
    keys = ("h", "o", "g", "ov", "tv", "u")
    held = PolicyObservation(1, in_keys=keys, flag_hold=3)(td.clone())["policy_observation"]
    plain = PolicyObservation(1, in_keys=keys[:5])(td.clone())["policy_observation"]
    assert held[:, 7].tolist() == [1.0, 1.0, 0.0]  # seen now / lost 3 steps ago / 4 steps ago
    assert plain[:, 7].tolist() == [1.0, 0.0, 0.0]
    torch.testing.assert_close(held[:, :7], plain[:, :7])  # nothing else changes
    with pytest.raises(ValueError, match=r"^state.flag_hold=-1"):
        make_state_transforms(EnvConfig(), {"flag_hold": -1})


def test_gate_with_flag_hold_flies_the_prior_for_k_steps_after_a_loss():
    td, obs, out, pi0 = perturbed_gate_rollout({"flag_hold": 10}, {**ALGO, "correction_gate": "target"}, 120)
    unseen = td["target_unseen_steps"].reshape(-1)
    assert obs.shape[-1] == 30
    recent = (unseen >= 1) & (unseen <= 10)
    assert recent.any()
    torch.testing.assert_close(out[recent], pi0[recent], atol=1e-5, rtol=0)  # lost, but within the hold
    late = unseen > 10
    assert not torch.allclose(out[late], pi0[late], atol=1e-2)  # after the hold the correction is back


@pytest.mark.slow
def test_hold_prior_gates_a_trained_checkpoint_at_evaluation(tmp_path):
    from conftest import run_module

    from uav_torchrl.algos import agent_from_checkpoint
    from uav_torchrl.algos.checkpoint import agent_from_state
    from uav_torchrl.evaluate import evaluate_policy

    short = ["episodes=1", "env.max_steps=40", "warmup_frames=16", "final_eval_episodes=0", "eval_every=0"]
    for algo in ("kbddpg", "ddpg"):
        (tmp_path / algo).mkdir()
        extra = [
            "env=paper",
            "predict=paper",
            "state.search_flag=false",
        ]  # the 30 state columns of the body-frame state
        extra += ["algo.actor_delay_frames=0", "batch_size=16"]
        extra += ["algo.correction_gate=none"] if algo == "kbddpg" else []  # trained ungated: hold_prior adds the gate
        extra += ["algo.prior='phi_g - 10*phi_o'"] if algo == "kbddpg" else []  # a prior the 30 columns can feed
        assert run_module("uav_torchrl.train", f"algo={algo}", *extra, *short, cwd=tmp_path / algo).returncode == 0
    ck = str(tmp_path / "kbddpg" / "checkpoint.pt")
    agent = agent_from_checkpoint(ck, EnvConfig(max_steps=60), hold_prior=5)
    assert agent.state_config["flag_hold"] == 5
    (bound,) = [m for m in agent.actor.modules() if isinstance(m, ActionBound)]
    assert bound.start is not None and bound.gate_columns == (29,)  # the target flag column
    state = torch.load(ck, weights_only=False)
    state["config"]["algo"]["correction_gate"] = "target_or_obstacle"  # as if trained with both gates
    both = agent_from_state(state, ck, EnvConfig(max_steps=60), hold_prior=5)
    (both_bound,) = [m for m in both.actor.modules() if isinstance(m, ActionBound)]
    assert set(both_bound.gate_columns) == {28, 29}  # the obstacle gate is kept beside the target one
    summary, _ = evaluate_policy("checkpoint", EnvConfig(max_steps=60), 2, suite_seed=3, agent=agent)
    assert summary["tracking_steps"]["n"] == 2
    with pytest.raises(ValueError, match=r"^hold_prior=5: needs a kbddpg checkpoint"):
        agent_from_checkpoint(str(tmp_path / "ddpg" / "checkpoint.pt"), EnvConfig(max_steps=60), hold_prior=5)
    out = run_module("uav_torchrl.evaluate", "hold_prior=3", "episodes=1", cwd=tmp_path)
    assert out.returncode != 0 and "hold_prior=3: needs checkpoint=PATH" in out.stderr


def test_all_optional_in_keys_together_land_in_their_columns():
    """search cue, density patch and target_unseen_steps at once: each read from its own in-key."""
    td = flag_inputs(s=torch.full((3, 1), 0.5), d=torch.arange(12.0).reshape(3, 4), u=torch.tensor([[9], [1], [9]]))
    keys = ("h", "o", "g", "ov", "tv", "s", "d", "u")
    state = PolicyObservation(1, in_keys=keys, density_cells=4, flag_hold=2)(td)["policy_observation"]
    assert state.shape == (3, 2 + 6 + 1 + 4)
    assert state[:, 7].tolist() == [0.0, 1.0, 1.0]  # world 1: lost 1 step ago (held); world 2: in view
    assert state[:, 8].tolist() == [0.5, 0.0, 0.0]  # phi_s only in free flight (the held flag counts)
    torch.testing.assert_close(state[:, 9:], td["d"])
