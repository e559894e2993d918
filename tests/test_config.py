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


def test_the_paper_group_files_are_their_schemas():
    """env=paper, state=paper and predict=paper are the schemas' defaults (the paper's values), nothing else."""
    from uav_torchrl.config import PredictConfig, StateConfig

    paper = _compose("train", ["preset=paper"])
    for group, schema in (("env", EnvConfig), ("state", StateConfig), ("predict", PredictConfig)):
        assert OmegaConf.to_container(OmegaConf.load(ROOT / "conf" / group / "paper.yaml")) == {
            "defaults": ["schema", "_self_"]
        }
        assert OmegaConf.to_container(paper[group]) == dataclasses.asdict(schema()), group


#: the keys where the default set-up differs from the paper's, group by group: each is beyond the paper
BEYOND_THE_PAPER = {
    "env": {
        "k1": 0.0,
        "k3": 0.0,
        "sweep_cue": True,
        "sweep_regions": 1,
        "planner_regions": 2,
        "density_patch": 5,
        "coverage_patch": True,
        "obstacle_bearing_power": 2.0,
        "shield_horizon": 2,
    },
    "state": {"frame": "body", "search_flag": True},
    "predict": {"fallback_steps": 20, "relocalise_steps": 150, "relocalise_spacing": 15.0},
    "algo": {
        "prior": "phi_g - 10*phi_o*target_visible*(1 - sqrt(rho_o)) + 2*phi_s",
        "gamma": 0.9,
        "reward_scale": 0.05,
        "critic_activation": "relu",
        "correction_gate": "search",
        "prior_weight": 0.3,
    },
}


def test_the_default_is_the_paper_plus_its_named_keys_and_preset_paper_is_the_paper():
    """Two flat set-ups: `python -m uav_torchrl.train` (the default) and `preset=paper` (the paper as written) differ
    exactly in the keys of BEYOND_THE_PAPER; each default group file lists just those (over its schema)."""
    default, paper = _compose("train"), _compose("train", ["preset=paper"])
    assert OmegaConf.to_container(paper.env) == dataclasses.asdict(EnvConfig())
    for group, keys in BEYOND_THE_PAPER.items():
        a, b = (OmegaConf.to_container(c[group], resolve=True) for c in (default, paper))
        assert set(a) == set(b), group
        assert {k: v for k, v in a.items() if b[k] != v} == keys, group
        assert all(b[k] != v for k, v in keys.items()), group
    a, b = OmegaConf.to_container(default), OmegaConf.to_container(paper)
    assert {k: v for k, v in a.items() if k not in BEYOND_THE_PAPER} == {
        k: v for k, v in b.items() if k not in BEYOND_THE_PAPER
    }
    for group, name in (("env", "default"), ("state", "default"), ("predict", "default"), ("algo", "kbddpg")):
        own = OmegaConf.to_container(OmegaConf.load(ROOT / "conf" / group / f"{name}.yaml"))
        own.pop("defaults")  # each default file sets exactly its keys beyond the paper (and the algo's name, seed)
        assert set(own) - {"name", "seed", "actor_delay_frames"} == set(BEYOND_THE_PAPER[group]), group
    named = {"env": "paper", "state": "paper", "predict": "paper", "algo": "kbddpg_paper"}
    assert OmegaConf.to_container(_compose("train", [f"{g}={n}" for g, n in named.items()])) == b


def test_no_config_composes_another_of_its_group_or_is_named_for_a_time():
    import re

    for path in sorted((ROOT / "conf").glob("*/*.yaml")):
        cfg = OmegaConf.load(path)
        parents = [str(p) for p in cfg.get("defaults", []) if isinstance(p, str)]
        assert not [p for p in parents if (path.parent / f"{p}.yaml").exists()], path
        if path.parent.name != "experiments":  # (named for the paper's figures)
            assert not re.search(r"\d", path.stem), path  # a time or version (a date, a run number, v1) has digits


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


def test_every_config_key_has_a_check():
    """Every field of every schema but the algorithm's name (checked against the known algorithms) has its check."""
    from uav_torchrl.config import ENTRY_SCHEMAS, GROUP_SCHEMAS

    for schema in [*ENTRY_SCHEMAS.values(), *GROUP_SCHEMAS.values()]:
        if schema is EnvConfig:
            continue  # EnvConfig.validate checks every key (tests/test_bad_inputs.py)
        unchecked = [f.name for f in dataclasses.fields(schema) if "check" not in f.metadata]
        assert set(unchecked) <= {"name", "env", "state", "algo", "predict"}, (schema.__name__, unchecked)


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
        ("correction_gate", "always"),
        ("loss", "sac"),
        ("policy_delay", 0),
        ("prior_weight", -1.0),
        ("demo_ratio", 2.0),
        ("demo_ratio", 1.0),
        ("bc_weight", -1.0),
        ("kan_impl", "fast"),
        ("prior", ""),
        ("actor_cells", []),
        ("no_such_key", 1),
    ],
)
def test_bad_algo_values_are_named(key, value):
    from uav_torchrl.config import DDPGfDConfig, KanAlgoConfig, check_section

    schema = KanAlgoConfig if key in ("extra_nodes", "kan_impl", "prior", "correction_gate") else DDPGfDConfig
    with pytest.raises(ValueError, match=rf"^algo\.{key}="):
        check_section(schema, {"name": "kbddpg", key: value}, "algo.")


def _compose(name: str, overrides: Sequence[str] = (), **over):
    """conf/<name>.yaml as Hydra composes it with command-line ``overrides``, then the dotted values ``over`` set."""
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
        cfg = compose(config_name=name, overrides=list(overrides))
    if not over:
        return cfg
    plain = OmegaConf.create(OmegaConf.to_container(cfg, resolve=True))  # untyped: a bad value reaches the check
    for k, v in over.items():
        OmegaConf.update(plain, k, v, force_add=True)
    return OmegaConf.to_container(plain)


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
        ("experiments/fig11_12_training", "algos", ["ddpg", "sac"]),
        ("experiments/fig11_12_training", "smooth", 0),
        ("experiments/fig11_12_training", "sweep_dir", 5),
        ("experiments/fig7_alpha", "policy", "sac"),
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


@pytest.mark.parametrize("algo", ["ddpg", "ddpgfd", "kan_ddpg"])
def test_baselines_share_the_default_s_generic_changes(algo):
    """The baselines train in the same env / predictor with the same discount as the default KbDDPG."""
    kb, other = _compose("train"), _compose("train", [f"algo={algo}"])
    assert other.env == kb.env and other.predict == kb.predict
    assert (other.algo.gamma, other.algo.reward_scale, other.algo.critic_activation) == (0.9, 0.05, "relu")


def test_the_default_reward_pays_only_tracking_and_collision():
    """The default env's reward is r2 + r4 (k1 = k3 = k5 = 0): stepped, it is k2 x visible - k4 x collision."""
    from uav_torchrl.envs.search_track_env import REWARD_TERMS
    from uav_torchrl.train import validate

    preset = _compose("train")
    validate(preset)
    assert (preset.env.k1, preset.env.k3, preset.env.k5) == (0.0, 0.0, 0.0)
    env = UAVSearchTrackEnv(preset.env, num_envs=8, seed=3)  # stepped: the reward is k2 x visible - k4 x collision
    torch.manual_seed(0)  # rand_action draws from the global generator
    nxt = env.rollout(150, break_when_any_done=False)["next"]  # random turn rates, finished worlds reset
    want = 5.0 * nxt["target_visible"].float() - 200.0 * nxt["terminated"].float()
    assert torch.allclose(nxt["reward"], want)
    for k in REWARD_TERMS:
        assert k in ("tracking", "collision") or float(nxt["reward_terms", k].abs().sum()) == 0.0
    seen, lost = nxt["target_visible"].sum(), nxt["target_unseen_steps"].eq(1).sum()
    assert seen > 0 and lost > 0  # the rollout saw the target and lost it, so both zeroed terms would have paid
