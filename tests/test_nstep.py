"""n-step transitions (algo.n_step): sums, windows and the critic's TD target by hand."""

from __future__ import annotations

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from tensordict import TensorDict
from test_learning_keys import ALGO

from uav_torchrl.algos import make_actor, make_critic, make_env, make_loss
from uav_torchrl.algos.nstep import STEPS_KEY, n_step_transitions
from uav_torchrl.baselines import PriorPolicy
from uav_torchrl.envs import EnvConfig


def _batch(rewards: list[list[float]], terminated: list[list[bool]], truncated: list[list[bool]]) -> TensorDict:
    r = torch.tensor(rewards)[..., None]
    term, trunc = torch.tensor(terminated)[..., None], torch.tensor(truncated)[..., None]
    w, t = r.shape[:2]
    obs = torch.arange(w * t, dtype=torch.float).reshape(w, t, 1)
    nxt = {"obs": obs + 1000, "reward": r, "terminated": term, "truncated": trunc, "done": term | trunc}
    return TensorDict({"obs": obs, "next": TensorDict(nxt, [w, t])}, [w, t])


def test_three_step_windows_by_hand():
    # world 0 collides at t = 2 (terminated); world 1 is truncated at t = 3; the batch ends at t = 4
    data = _batch(
        [[1.0, 2.0, 3.0, 4.0, 5.0], [10.0, 20.0, 30.0, 40.0, 50.0]],
        [[False, False, True, False, False], [False] * 5],
        [[False] * 5, [False, False, False, True, False]],
    )
    g = 0.5
    out = n_step_transitions(data, g, 3)
    want_r = [
        [1 + g * 2 + g * g * 3, 2 + g * 3, 3, 4 + g * 5, 5],
        [10 + g * 20 + g * g * 30, 20 + g * 30 + g * g * 40, 30 + g * 40, 40, 50],
    ]
    assert torch.allclose(out["next", "reward"].squeeze(-1), torch.tensor(want_r))
    assert out[STEPS_KEY].squeeze(-1).tolist() == [[3, 2, 1, 2, 1], [3, 3, 2, 1, 1]]
    # the window's last step gives the next observation and every done flag: a window ending in the
    # collision is terminal (TorchRL's MultiStep keeps step t's flag here and would bootstrap from it)
    assert out["next", "obs"].squeeze(-1).tolist() == [[1002, 1002, 1002, 1004, 1004], [1007, 1008, 1008, 1008, 1009]]
    assert out["next", "terminated"].squeeze(-1).tolist() == [[True, True, True, False, False], [False] * 5]
    assert out["next", "truncated"].squeeze(-1).tolist() == [[False] * 5, [False, True, True, True, False]]
    assert torch.equal(out["obs"], data["obs"]) and torch.equal(data["next", "reward"][0, :, 0], torch.arange(1.0, 6.0))


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 3), st.integers(1, 12), st.integers(1, 6), st.floats(0.1, 1.0), st.integers(0, 10_000))
def test_n_step_sums_equal_a_loop(worlds, steps, n, gamma, seed):
    gen = torch.Generator().manual_seed(seed)
    r = torch.randn(worlds, steps, generator=gen)
    term = torch.rand(worlds, steps, generator=gen) < 0.15
    trunc = torch.rand(worlds, steps, generator=gen) < 0.1
    out = n_step_transitions(_batch(r.tolist(), term.tolist(), trunc.tolist()), gamma, n)
    for w in range(worlds):
        for t in range(steps):
            total, k = 0.0, 0
            while k < n and t + k < steps:  # plain loop: add, stop after a done step
                total += gamma**k * float(r[w, t + k])
                k += 1
                if term[w, t + k - 1] or trunc[w, t + k - 1]:
                    break
            assert float(out[STEPS_KEY][w, t]) == k
            assert abs(float(out["next", "reward"][w, t]) - total) < 1e-4
            assert bool(out["next", "terminated"][w, t]) == bool(term[w, t + k - 1])


def test_one_step_is_the_identity_and_bad_n_is_named():
    data = _batch([[1.0, 2.0]], [[False, True]], [[False, False]])
    out = n_step_transitions(data, 0.9, 1)
    assert torch.equal(out["next", "reward"], data["next", "reward"]) and out[STEPS_KEY].eq(1).all()
    with pytest.raises(ValueError, match="algo.n_step=0"):
        n_step_transitions(data, 0.9, 0)


def test_critic_target_is_the_n_step_return_plus_discounted_bootstrap():
    env = make_env(EnvConfig(max_steps=30), None, num_envs=2, seed=0)
    data = env.rollout(30, PriorPolicy(), break_when_any_done=False)
    gamma, n = 0.9, 4
    batch = n_step_transitions(data, gamma, n).reshape(-1)
    actor, critic = make_actor(ALGO, env), make_critic(ALGO, env)
    loss, _ = make_loss(actor, critic, gamma, 0.005)
    target = loss.value_estimator.value_estimate(batch.clone(), target_params=loss._cached_target_params)
    with torch.no_grad():  # by hand: the target actor and critic at the window's last next state
        nxt = batch["next"].clone()
        nxt = loss.actor_network(nxt)  # target nets start equal to the online ones
        q_next = loss.value_network(nxt)["state_action_value"]
    k = batch[STEPS_KEY]
    hand = batch["next", "reward"] + gamma**k * (~batch["next", "terminated"]).float() * q_next
    assert torch.allclose(target.reshape(-1), hand.reshape(-1), atol=1e-5)
    assert (k > 1).any() and (k < n).any()


def test_n_step_key_reaches_the_buffer(tmp_path):
    from test_train import cfg_for

    from uav_torchrl.train import train

    over = {"episodes": 1, "env.max_steps": 30, "warmup_frames": 10, "batch_size": 8, "frames_per_batch": 10}
    over |= {"algo.n_step": 3, "eval_every": 0, "final_eval_episodes": 0, "progress": False}
    train(cfg_for(**over), tmp_path)
    stored = torch.load(tmp_path / "checkpoint.pt", weights_only=False)["buffer"]["data"]
    k = stored[STEPS_KEY].squeeze(-1)
    assert k.max() == 3 and k.min() >= 1 and len(k) == 30  # one batch of 10 ends with a 2- and a 1-step window
