"""``state.search_flag`` and ``algo.correction_gate=search`` (beyond the paper): the prior is held until the
episode's first sighting, so training cannot change the search, only what follows it."""

from __future__ import annotations

import pytest
import torch
from conftest import flag_inputs, perturbed_gate_rollout
from test_train import ALGO

from uav_torchrl.algos import make_actor, make_env
from uav_torchrl.baselines import PriorPolicy
from uav_torchrl.envs import EnvConfig
from uav_torchrl.transforms import PolicyObservation, feature_names_for, make_state_transforms, state_feature_names

GATE = {**ALGO, "correction_gate": "search"}


def test_searching_column_is_one_only_before_the_first_sighting():
    td = flag_inputs(u=torch.tensor([[11], [10], [0]]))  # never seen (> 10) / lost 10 steps ago / in view
    keys = ("h", "o", "g", "ov", "tv", "u")
    obs = PolicyObservation(1, in_keys=keys, search_flag=True, never_seen_after=10)
    state = obs(td.clone())["policy_observation"]
    plain = PolicyObservation(1, in_keys=keys[:5])(td.clone())["policy_observation"]
    assert obs.feature_names == state_feature_names(1) + ["searching"]
    assert feature_names_for(9, searching=True) == obs.feature_names
    assert state[:, -1].tolist() == [1.0, 0.0, 0.0]
    torch.testing.assert_close(state[:, :-1], plain)  # nothing else changes


def test_searching_flag_matches_a_plain_loop_over_sightings():
    cfg = EnvConfig(max_steps=150)
    env = make_env(cfg, {"search_flag": True}, num_envs=16, seed=4)
    td = env.rollout(150, PriorPolicy(), break_when_any_done=False)
    vis = torch.cat((td["target_visible"][:, :1, 0], td["next", "target_visible"][..., 0]), dim=1)
    flag = torch.cat((td["policy_observation"][:, :1, -1], td["next", "policy_observation"][..., -1]), dim=1)
    assert vis.any() and not vis[:, 0].all()
    for w in range(vis.shape[0]):
        seen = False
        for t in range(vis.shape[1]):
            seen = seen or bool(vis[w, t])
            assert float(flag[w, t]) == (0.0 if seen else 1.0), (w, t)


def test_gate_without_the_flag_and_a_bad_flag_name_their_keys():
    env = make_env(EnvConfig(max_steps=20), None, num_envs=2, seed=0)
    with pytest.raises(ValueError, match=r"^algo.correction_gate='search': .*state.search_flag=true"):
        make_actor(GATE, env)
    with pytest.raises(ValueError, match=r"^never_seen_after=0: state.search_flag needs the env's max_steps"):
        PolicyObservation(1, in_keys=("h", "o", "g", "ov", "tv", "u"), search_flag=True)
    with pytest.raises(ValueError, match=r"^state.search_flag='yes'"):
        make_state_transforms(EnvConfig(), {"search_flag": "yes"})


def test_search_gate_holds_only_the_search():
    td, obs, out, pi0 = perturbed_gate_rollout({"search_flag": True}, GATE, 200)
    searching, obstacle, known = obs[:, -1] > 0.5, obs[:, 28] > 0.5, obs[:, 29] > 0.5
    assert searching.any()
    torch.testing.assert_close(out[searching], pi0[searching], atol=1e-5, rtol=0)
    for after in (known & ~obstacle, known & obstacle, ~known & obstacle & ~searching):  # after the first sighting
        assert after.any() and not torch.allclose(out[after], pi0[after], atol=1e-2)
