"""EnvConfig: YAML and dataclass agree; every bad value gives one ValueError naming key and value."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf

from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv

ROOT = Path(__file__).resolve().parent.parent


def test_yaml_matches_dataclass_defaults():
    from_yaml = OmegaConf.to_container(OmegaConf.load(ROOT / "conf" / "env" / "paper.yaml"))
    assert from_yaml == dataclasses.asdict(EnvConfig())


S18_ENV = {"density_patch": 5, "obstacle_bearing_power": 2.0}  # the session-18 default's env keys over the paper's
S36_ENV = {  # the session-36 default's over those
    "k5": 5.0,
    "coverage_patch": True,
    "shield_horizon": 2,
    "sweep_cue": True,
    "sweep_regions": 1,
    "planner_regions": 2,
}
S45_ENV = {"k1": 0.0, "k3": 0.0, "k5": 0.0}  # the default's (session 45) over those: tracking and collision only


def test_default_env_and_predictor_are_the_paper_s_plus_the_study_keys():
    """conf/env/session18.yaml = env=paper + the density patch and the weighted bearing, conf/env/session36.yaml = that
    + the coverage reward and flags, the filter and the one-region sweep cue, conf/env/default.yaml (session 45) = that
    with the search, loss and coverage weights 0; conf/predict/session18.yaml = predict=paper + the constant-velocity
    fallback, default = that + the spiral; as Hydra composes them and as the experiments load them."""
    from uav_torchrl.experiments.common import group_config

    default, paper = _compose("train"), _compose("train", ["env=paper", "predict=paper"])
    s18 = _compose("train", ["env=session18", "predict=session18"])
    s36 = _compose("train", ["env=session36"])
    env, env_paper, env_18, env_36 = (OmegaConf.to_container(c.env) for c in (default, paper, s18, s36))
    assert env_paper == dataclasses.asdict(EnvConfig())
    assert {k: v for k, v in env_18.items() if env_paper[k] != v} == S18_ENV
    assert {k: v for k, v in env_36.items() if env_paper[k] != v} == S18_ENV | S36_ENV
    assert {k: v for k, v in env.items() if env_36[k] != v} == S45_ENV
    beyond = {k: v for k, v in (S18_ENV | S36_ENV | S45_ENV).items() if env_paper[k] != v}  # k5 is the paper's 0 again
    assert {k: v for k, v in env.items() if env_paper[k] != v} == beyond and "k5" not in beyond
    pred, pred_paper, pred_18 = (OmegaConf.to_container(c.predict) for c in (default, paper, s18))
    assert {k: v for k, v in pred_18.items() if pred_paper[k] != v} == {"fallback_steps": 20}
    spiral = {"relocalise_steps": 150, "relocalise_spacing": 15.0}
    assert {k: v for k, v in pred.items() if pred_paper[k] != v} == {"fallback_steps": 20} | spiral
    assert pred_paper["fallback_steps"] == 0
    groups = [("env", "default", env), ("env", "paper", env_paper), ("env", "session18", env_18)]
    groups += [("env", "session36", env_36), ("predict", "default", pred), ("predict", "session18", pred_18)]
    for group, name, composed in groups:
        assert OmegaConf.to_container(group_config(group, name)) == composed


def test_table1_defaults():
    c = EnvConfig()
    assert (c.size, c.uav_speed, c.omega_max, c.fov_radius, c.alpha, c.max_steps) == (125, 3.0, 1.0, 12.0, 0.015, 500)
    assert (c.k1, c.k2, c.k3, c.k4) == (200.0, 5.0, 25.0, 200.0)


def test_accepts_mapping_and_omegaconf():
    assert EnvConfig.from_any({"size": 200}).size == 200
    assert EnvConfig.from_any(OmegaConf.create({"alpha": 0.02}), size=150).alpha == 0.02


@pytest.mark.parametrize(
    "key,value",
    [
        ("size", 0),
        ("size", -5),
        ("size", 23),  # < 2 R = 24
        ("size", 12.5),
        ("alpha", -0.1),
        ("alpha", 1.5),
        ("max_steps", 0),
        ("sigma_g", -1.0),
        ("sigma_o", -0.01),
        ("fov_radius", 0.0),
        ("uav_speed", 0.0),
        ("history_length", 0),
        ("target_p_l", 2.0),
        ("target_controls", []),
        ("target_controls", [[0.0]]),
        ("obstacle_radius", [5.0, 2.0]),
        ("obstacle_radius", [5.0, 80.0]),
        ("num_obstacles", -1),
        ("dt", 0.0),
        ("k3", -25.0),
        ("placement_tries", 0),
    ],
)
def test_bad_values_name_key_and_value(key, value):
    with pytest.raises(ValueError) as err:
        UAVSearchTrackEnv(**{key: value})
    assert f"env.{key}={value!r}" in str(err.value)


def test_unknown_key():
    with pytest.raises(ValueError, match=r"env.colour='red': unknown"):
        UAVSearchTrackEnv(colour="red")


def test_obstacles_that_cannot_fit():
    with pytest.raises(ValueError, match=r"env.num_obstacles=40: could not place"):
        UAVSearchTrackEnv(num_obstacles=40, placement_tries=20)


def test_bad_num_envs():
    with pytest.raises(ValueError, match="num_envs=0"):
        UAVSearchTrackEnv(num_envs=0)


def test_device_key_resolves_and_names_bad_values():
    import torch

    from uav_torchrl.validation import resolve_device

    assert resolve_device("device", "cpu") == torch.device("cpu")
    assert resolve_device("device", "auto").type == ("cuda" if torch.cuda.is_available() else "cpu")
    for bad in ("gpu0", "meta", 3.5):
        with pytest.raises(ValueError, match=r"^device="):
            resolve_device("device", bad)
    if not torch.cuda.is_available():
        with pytest.raises(ValueError, match="CUDA is not available"):
            resolve_device("device", "cuda")


def test_every_algo_yaml_key_has_a_check():
    from uav_torchrl.algos.schema import ALGO_KEYS, validate_algo
    from uav_torchrl.experiments.common import group_config

    root = Path(__file__).resolve().parent.parent / "conf" / "algo"
    seen = set()
    for path in sorted(root.glob("*.yaml")):  # as Hydra composes each (kbddpg.yaml is kbddpg_s18.yaml + 2 keys)
        cfg = OmegaConf.to_container(OmegaConf.merge(group_config("algo", path.stem), {"seed": 0}), resolve=True)
        validate_algo(cfg)  # the shipped configs pass
        seen |= set(cfg)
    assert seen == set(ALGO_KEYS)  # and no check is for a key no config has


@pytest.mark.parametrize(
    "key,value",
    [
        ("gamma", 1.5),
        ("gamma", 0.0),
        ("tau", -0.1),
        ("lr_actor", float("nan")),
        ("extra_nodes", -1),
        ("extra_nodes", 1.5),
        ("critic_cells", [512, 0]),
        ("betas", [0.9, 1.0]),
        ("sigma_init", -1.0),
        ("annealing_steps", 0),
        ("reward_scale", 0.0),
        ("critic_activation", "gelu"),
        ("critic_layer_norm", "maybe"),
        ("action_bound", "soft"),
        ("correction_gate", "always"),
        ("loss", "sac"),
        ("policy_delay", 0),
        ("prior_weight", -1.0),
        ("actor_average", 1.0),
        ("actor_average", -0.1),
        ("demo_ratio", 2.0),
        ("demo_ratio", 1.0),
        ("bc_weight", -1.0),
        ("kan_impl", "fast"),
        ("prior", ""),
        ("no_such_key", 1),
    ],
)
def test_bad_algo_values_are_named(key, value):
    from uav_torchrl.algos.schema import validate_algo

    base = OmegaConf.to_container(
        OmegaConf.merge(OmegaConf.load(Path(__file__).resolve().parent.parent / "conf/algo/ddpgfd.yaml"), {"seed": 0}),
        resolve=True,
    )
    with pytest.raises(ValueError, match=rf"^algo\.{key}="):
        validate_algo({**base, "prior": "phi_g", "extra_nodes": 2, "kan_impl": "lean", key: value})


def _compose(name: str, overrides: Sequence[str] = (), **over):
    """conf/<name>.yaml as Hydra composes it with command-line ``overrides``, then the dotted values ``over`` set."""
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
        cfg = compose(config_name=name, overrides=list(overrides))
    for k, v in over.items():
        OmegaConf.update(cfg, k, v, force_add=True)
    return cfg


@pytest.mark.parametrize(
    "key,value",
    [
        ("policy", "dance"),
        ("episodes", 0),
        ("batch_size", -1),
        ("suite_seed", "x"),
        ("relocalise_window", 0),
        ("k_p", float("nan")),
        ("pictures", -1),
        ("progress", "maybe"),
        ("device", "tpu"),
        ("env.size", -5),
        ("checkpoint", 3),
    ],
)
def test_bad_evaluate_keys_are_named(key, value):
    from uav_torchrl.evaluate import validate

    with pytest.raises(ValueError, match=rf"^{key}="):
        validate(_compose("evaluate", **{key: value}))


@pytest.mark.parametrize(
    "key,value", [("num_envs", 0), ("seed", -1), ("policy", "fly"), ("k_p", -1.0), ("picture", "no")]
)
def test_bad_rollout_keys_are_named(key, value):
    from uav_torchrl.rollout import ROLLOUT_KEYS
    from uav_torchrl.validation import check_keys

    with pytest.raises(ValueError, match=rf"^{key}="):
        check_keys(_compose("rollout", **{key: value}), ROLLOUT_KEYS)


def test_every_experiment_run_key_has_a_check():
    from uav_torchrl.experiments.common import EXPERIMENT_KEYS

    root = Path(__file__).resolve().parent.parent / "conf" / "experiments"
    keys = set()
    for path in root.glob("*.yaml"):
        keys |= {k for k in OmegaConf.load(path) if k not in ("defaults", "hydra", "profile", "profiles")}
    assert keys <= set(EXPERIMENT_KEYS), keys - set(EXPERIMENT_KEYS)


@pytest.mark.parametrize(
    "name,key,value",
    [
        ("experiments/fig8_10_search", "profile", "huge"),
        ("experiments/fig8_10_search", "suite_seed", -1),
        ("experiments/fig8_10_search", "curve_speeds", [0.5, "fast"]),
        ("experiments/fig8_10_search", "checkpoint", 3),
        ("experiments/fig11_12_training", "algos", ["ddpg", "ppo"]),
        ("experiments/fig11_12_training", "smooth", 0),
        ("experiments/fig11_12_training", "sweep_dir", 5),
        ("experiments/fig7_alpha", "algo", "sac"),
        ("experiments/fig13_14_scenarios", "obstacles", [2, -1]),
        ("experiments/fig13_14_scenarios", "sizes", []),
        ("experiments/fig13_14_scenarios", "size_steps", [300, 0]),
        ("experiments/fig9_targets", "seed", "x"),
        ("experiments/diagnose", "episodes", 0),
        ("experiments/diagnose", "k_p", float("nan")),
        ("experiments/report", "strict", "yes"),
        ("experiments/report", "prefer", []),
        ("experiments/report", "root", ""),
    ],
)
def test_bad_experiment_keys_are_named(name, key, value):
    from uav_torchrl.experiments.common import validate_experiment

    with pytest.raises(ValueError, match=rf"^{key}="):
        validate_experiment(_compose(name, **{key: value}))


#: the defaults of sessions 2-17, on which every earlier command (the presets' included) was written and measured
V1 = ["env=paper", "predict=paper", "state=session18", "algo=kbddpg_v1"]


S18 = ["env=session18", "state=session18", "predict=session18", "algo=kbddpg_s18"]


def test_the_session18_default_is_the_session_13_arm():
    """The default of sessions 18-35 (`+preset=session18_default`, or its four groups) composes exactly to the
    eleventh round's arm on the old defaults: its measured numbers (docs/learning.md) are that default's."""
    arm = [*V1, "+preset=density_fallback_bearing", "algo.prior_weight=0.3", "algo.correction_gate=target_or_obstacle"]
    default, old, v1 = _compose("train", ["+preset=session18_default"]), _compose("train", arm), _compose("train", V1)
    assert OmegaConf.to_container(default) == OmegaConf.to_container(old)
    assert OmegaConf.to_container(default) == OmegaConf.to_container(_compose("train", S18))
    assert (v1.algo.gamma, v1.algo.prior_weight, v1.algo.correction_gate, v1.env.density_patch) == (0.99, 1, "none", 0)
    new = (default.algo.gamma, default.algo.prior_weight, default.algo.correction_gate)
    assert new == (0.9, 0.3, "target_or_obstacle")


@pytest.mark.parametrize("algo", ["ddpg", "ddpgfd", "kan_ddpg"])
def test_the_session18_default_keeps_a_baseline_named_on_the_command_line(algo):
    """`algo=A +preset=session18_default` trains baseline A (its own algo keys) in the session-18 env, state and
    predictor: the command line's algo wins over the preset's KbDDPG."""
    from uav_torchrl.train import validate

    cfg = _compose("train", [f"algo={algo}", "+preset=session18_default"])
    validate(cfg)
    plain = _compose("train", [f"algo={algo}", "env=session18", "state=session18", "predict=session18"])
    assert OmegaConf.to_container(cfg) == OmegaConf.to_container(plain)
    assert cfg.algo.name == algo and cfg.env.k5 == 0.0


def test_the_session36_default_is_the_sweep_learned_tracking_arm():
    """The default of sessions 36-44 (`+preset=sweep_learned_tracking`, 5 seeds in docs/learning.md) trains in
    env=session36 and differs from the session-18 default by the study's keys only."""
    from uav_torchrl.train import validate

    arm = _compose("train", ["+preset=sweep_learned_tracking"])
    validate(arm)
    assert OmegaConf.to_container(arm.env) == OmegaConf.to_container(_compose("train", ["env=session36"]).env)
    old = OmegaConf.to_container(_compose("train", ["+preset=session18_default"]))
    new = OmegaConf.to_container(arm)
    changed = {f"{g}.{k}": v for g in new if isinstance(new[g], dict) for k, v in new[g].items() if old[g][k] != v}
    prior = "phi_g - 10*phi_o*target_visible*(1 - sqrt(rho_o)) + 2*phi_s"
    assert changed == {f"env.{k}": v for k, v in S36_ENV.items()} | {
        "predict.relocalise_steps": 150,
        "predict.relocalise_spacing": 15.0,
        "state.search_flag": True,
        "algo.prior": prior,
        "algo.correction_gate": "search",
    }
    assert {k: v for k, v in new.items() if not isinstance(v, dict)} == {
        k: v for k, v in old.items() if not isinstance(v, dict)
    }


def test_the_default_is_the_tracking_reward_arm():
    """The default since session 45 composes exactly to +preset=tracking_reward (5 seeds in docs/learning.md): the
    session-36 default with the search, loss and coverage weights 0, and nothing else."""
    from uav_torchrl.train import validate

    default = _compose("train")
    validate(default)
    assert OmegaConf.to_container(default) == OmegaConf.to_container(_compose("train", ["+preset=tracking_reward"]))
    old = OmegaConf.to_container(_compose("train", ["+preset=sweep_learned_tracking"]))
    new = OmegaConf.to_container(default)
    changed = {f"{g}.{k}": v for g in new if isinstance(new[g], dict) for k, v in new[g].items() if old[g][k] != v}
    assert changed == {f"env.{k}": v for k, v in S45_ENV.items()}
    assert {k: v for k, v in new.items() if not isinstance(v, dict)} == {
        k: v for k, v in old.items() if not isinstance(v, dict)
    }


@pytest.mark.parametrize("algo", ["ddpg", "ddpgfd", "kan_ddpg"])
def test_baselines_share_the_default_s_generic_changes(algo):
    """The baselines train in the same env / predictor with the same discount as the default KbDDPG (issue 12)."""
    kb, other = _compose("train"), _compose("train", [f"algo={algo}"])
    assert other.env == kb.env and other.predict == kb.predict
    assert (other.algo.gamma, other.algo.reward_scale, other.algo.critic_activation) == (0.9, 0.05, "relu")


def test_density_search_preset_sets_its_two_keys_over_the_defaults():
    from uav_torchrl.train import validate

    plain, preset = _compose("train", V1), _compose("train", [*V1, "+preset=density_search"])
    paper = _compose("train", [*V1, "+preset=density_search", "algo=kbddpg_paper"])
    assert (plain.env.density_patch, plain.algo.gamma) == (0, 0.99)
    assert (preset.env.density_patch, preset.algo.gamma) == (5, 0.9)
    assert paper.algo.gamma == 0.9 and paper.algo.name == "kbddpg"  # the preset applies over any algo
    validate(preset)
    rest = {k: v for k, v in OmegaConf.to_container(preset).items() if k not in ("env", "algo")}
    assert rest == {k: v for k, v in OmegaConf.to_container(plain).items() if k not in ("env", "algo")}


PRESETS = {  # conf/preset: each sets exactly these keys over the defaults they were written on (V1)
    "density_fallback": {"env.density_patch": 5, "algo.gamma": 0.9, "predict.fallback_steps": 20},
    "density_fallback_bearing": {
        "env.density_patch": 5,
        "env.obstacle_bearing_power": 2.0,
        "algo.gamma": 0.9,
        "predict.fallback_steps": 20,
    },
}


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_fallback_presets_set_exactly_their_keys_over_the_defaults(name):
    from uav_torchrl.train import validate

    plain, preset = _compose("train", V1), _compose("train", [*V1, f"+preset={name}"])
    validate(preset)
    a, b = OmegaConf.to_container(plain), OmegaConf.to_container(preset)
    for dotted, value in PRESETS[name].items():
        group, key = dotted.split(".")
        assert a[group][key] != value  # the preset changes it ...
        a[group][key] = value
    assert a == b  # ... and nothing else


def test_coverage_reward_preset_sets_its_two_keys_over_the_default():
    """+preset=coverage_reward (session 23) is the session-18 default with env.k5=5 and env.coverage_patch=true, the arm
    trained as `seed=S env.k5=5 env.coverage_patch=true` in docs/learning.md, and nothing else."""
    from uav_torchrl.train import validate

    plain, preset = _compose("train", ["+preset=session18_default"]), _compose("train", ["+preset=coverage_reward"])
    validate(preset)
    assert OmegaConf.to_container(preset) == OmegaConf.to_container(
        _compose("train", ["+preset=session18_default", "env.k5=5.0", "env.coverage_patch=true"])
    )
    assert (plain.env.k5, plain.env.coverage_patch) == (0.0, False)
    assert (preset.env.k5, preset.env.coverage_patch) == (5.0, True)


def test_coverage_pursuit_preset_is_coverage_reward_with_the_filter_and_the_pursuit_prior():
    """+preset=coverage_pursuit (session 32) is the arm trained as `+preset=coverage_reward env.shield_horizon=2
    "algo.prior='phi_g-10*phi_o+10*phi_o*target_visible*sqrt(rho_o)'"` in docs/learning.md, and nothing else."""
    from uav_torchrl.train import validate

    preset = _compose("train", ["+preset=coverage_pursuit"])
    validate(preset)
    prior = "phi_g - 10*phi_o + 10*phi_o*target_visible*sqrt(rho_o)"
    assert OmegaConf.to_container(preset) == OmegaConf.to_container(
        _compose("train", ["+preset=coverage_reward", "env.shield_horizon=2", f"algo.prior='{prior}'"])
    )
    assert (preset.env.k5, preset.env.coverage_patch, preset.env.shield_horizon) == (5.0, True, 2)
    assert preset.algo.prior == prior != _compose("train").algo.prior


def test_coverage_relocalise_preset_is_coverage_pursuit_with_the_spiral():
    """+preset=coverage_relocalise (session 33) is `+preset=coverage_pursuit predict.relocalise_steps=150
    predict.relocalise_spacing=15.0` of docs/learning.md, and nothing else."""
    from uav_torchrl.train import validate

    preset = _compose("train", ["+preset=coverage_relocalise"])
    validate(preset)
    assert OmegaConf.to_container(preset) == OmegaConf.to_container(
        _compose(
            "train",
            ["+preset=coverage_pursuit", "predict.relocalise_steps=150", "predict.relocalise_spacing=15.0"],
        )
    )
    assert (preset.predict.relocalise_steps, preset.env.shield_horizon) == (150, 2)
    assert _compose("train", ["+preset=session18_default"]).predict.relocalise_steps == 0


def test_sweep_relocalise_preset_is_the_trained_arm_of_session_34():
    """+preset=sweep_relocalise (session 34) is the arm trained in docs/learning.md as `+preset=coverage_relocalise
    env.sweep_cue=true env.sweep_regions=1 "algo.prior='phi_g - 10*phi_o*target_visible*(1 - sqrt(rho_o)) +
    2*phi_s'" state.search_flag=true algo.correction_gate=target_obstacle_search`, and nothing else."""
    from uav_torchrl.train import validate

    preset = _compose("train", ["+preset=sweep_relocalise"])
    validate(preset)
    prior = "phi_g - 10*phi_o*target_visible*(1 - sqrt(rho_o)) + 2*phi_s"
    arm = [
        "+preset=coverage_relocalise",
        "env.sweep_cue=true",
        "env.sweep_regions=1",
        f"algo.prior='{prior}'",
        "state.search_flag=true",
        "algo.correction_gate=target_obstacle_search",
    ]
    assert OmegaConf.to_container(preset) == OmegaConf.to_container(_compose("train", arm))
    assert (preset.env.sweep_regions, preset.algo.correction_gate) == (1, "target_obstacle_search")
    assert _compose("train", ["+preset=session18_default"]).env.sweep_regions == 2


def test_sweep_learned_tracking_preset_is_sweep_relocalise_with_the_search_gate():
    """+preset=sweep_learned_tracking (session 36) is the arm trained in docs/learning.md as `+preset=sweep_relocalise
    algo.correction_gate=search`, and nothing else."""
    from uav_torchrl.train import validate

    preset = _compose("train", ["+preset=sweep_learned_tracking"])
    validate(preset)
    arm = _compose("train", ["+preset=sweep_relocalise", "algo.correction_gate=search", "env.planner_regions=2"])
    assert OmegaConf.to_container(preset) == OmegaConf.to_container(arm)
    held = _compose("train", ["+preset=sweep_relocalise"])
    assert preset.algo.correction_gate == "search" != held.algo.correction_gate


def test_tracking_reward_preset_is_the_default_arm_with_only_the_tracking_and_collision_terms():
    """+preset=tracking_reward (session 44) is the arm trained in docs/learning.md as `env.k1=0 env.k3=0 env.k5=0` on
    +preset=sweep_learned_tracking, and nothing else; its reward terms are then tracking and collision only."""
    from uav_torchrl.envs.search_track_env import REWARD_TERMS
    from uav_torchrl.train import validate

    preset = _compose("train", ["+preset=tracking_reward"])
    validate(preset)
    arm = _compose("train", ["+preset=sweep_learned_tracking", "env.k1=0.0", "env.k3=0.0", "env.k5=0.0"])
    assert OmegaConf.to_container(preset) == OmegaConf.to_container(arm)
    base = _compose("train", ["+preset=sweep_learned_tracking"])
    assert (base.env.k1, base.env.k3, base.env.k5) == (200.0, 25.0, 5.0)
    env = UAVSearchTrackEnv(preset.env, num_envs=8, seed=3)  # stepped: the reward is k2 x visible - k4 x collision
    torch.manual_seed(0)  # rand_action draws from the global generator
    nxt = env.rollout(150, break_when_any_done=False)["next"]  # random turn rates, finished worlds reset
    want = 5.0 * nxt["target_visible"].float() - 200.0 * nxt["terminated"].float()
    assert torch.allclose(nxt["reward"], want)
    for k in REWARD_TERMS:
        assert k in ("tracking", "collision") or float(nxt["reward_terms", k].abs().sum()) == 0.0
    seen, lost = nxt["target_visible"].sum(), nxt["target_unseen_steps"].eq(1).sum()
    assert seen > 0 and lost > 0  # the rollout saw the target and lost it, so both zeroed terms would have paid
