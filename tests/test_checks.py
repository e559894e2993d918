"""The reusable api_test / seed_test on the env, env variants and the transformed env."""

from __future__ import annotations

import pytest
from torchrl.envs import TransformedEnv

from uav_torchrl.envs import UAVSearchTrackEnv, api_test, seed_test
from uav_torchrl.predict import AccelerationDataset, GPAccelerationPredictor, TargetPredictorFill
from uav_torchrl.transforms import make_state_transforms


@pytest.mark.parametrize(
    "overrides",
    [
        {},
        {"num_obstacles": 0, "num_occlusions": 0},
        {"size": 60, "num_obstacles": 1, "max_steps": 20},
        {"action_accel": True},
    ],
)
def test_api_and_seeds_for_env_variants(overrides):
    api_test(UAVSearchTrackEnv(num_envs=4, seed=0, **overrides))
    seed_test(lambda seed: UAVSearchTrackEnv(num_envs=4, seed=seed, **overrides))


def test_api_and_seeds_for_the_full_state_pipeline():
    def make(seed):
        base = UAVSearchTrackEnv(num_envs=4, seed=seed, max_steps=40)
        fill = TargetPredictorFill(GPAccelerationPredictor(), AccelerationDataset(), learn=False)
        return TransformedEnv(base, make_state_transforms(base.config, predictor_fill=fill))

    api_test(make(0))
    seed_test(make)


def test_api_test_catches_a_broken_reward():
    class Broken(UAVSearchTrackEnv):
        def _step(self, tensordict):
            out = super()._step(tensordict)
            out.set("reward", out["reward"] + 1.0)
            return out

    with pytest.raises(AssertionError, match="reward_terms"):
        api_test(Broken(num_envs=2, seed=0))
