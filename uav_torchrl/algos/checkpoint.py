"""Training checkpoints (atomic writes, config checks) and the trained agent they hold."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule, TensorDictModuleBase, TensorDictSequential
from torchrl.envs import EnvBase, TransformedEnv

from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv
from uav_torchrl.files import atomic_torch_save
from uav_torchrl.predict import AccelerationDataset, make_fill, make_predictor
from uav_torchrl.transforms import make_state_transforms

CHECKPOINT_FORMAT = 2
#: checkpoint entries that must equal the resuming run's config (the episode count may grow)
CONFIG_SECTIONS = ("algo", "env", "state", "predict")
#: env keys that shape what the actor observes: a trained agent is evaluated with its own values
OBSERVED_ENV_KEYS = (
    "sweep_cue",
    "sweep_regions",
    "density_patch",
    "density_patch_span",
    "coverage_patch",
    "obstacle_bearing_power",
)
#: env keys that change what the UAV flies, not what the actor observes: an evaluation keeps its own values and
#: names any that differ from the training env's (a run trained inside the safety filter is flown without it unless
#: ``env.shield_horizon`` is given)
DYNAMICS_ENV_KEYS = ("shield_horizon",)


def save_checkpoint(path: Path, state: dict[str, Any]) -> None:
    """Write atomically (temp file + rename): an interrupted run never leaves a half-written checkpoint."""
    atomic_torch_save(state, path)


def load_checkpoint(path: str | Path, algo_name: str | None, key: str = "resume") -> dict[str, Any]:
    """A checkpoint written by :func:`uav_torchrl.train.train`; one ValueError naming ``key`` if it is
    unreadable, truncated or (``algo_name`` given) from another algorithm."""
    try:
        state = torch.load(path, weights_only=False, map_location="cpu")  # a GPU run's checkpoint loads anywhere
    except Exception as err:  # truncated, not a torch file, missing
        raise ValueError(f"{key}={str(path)!r}: corrupt or unreadable checkpoint ({err})") from err
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
        raise ValueError(f"{key}={str(path)!r}: not a uav_torchrl training checkpoint (format {CHECKPOINT_FORMAT})")
    required = POLICY_KEYS if state.get("policy_only") else POLICY_KEYS + RESUME_KEYS
    missing = [k for k in required if k not in state]
    if missing:
        raise ValueError(f"{key}={str(path)!r}: damaged checkpoint, missing {missing}")
    if not isinstance(state["config"], Mapping) or not all(s in state["config"] for s in CONFIG_SECTIONS):
        raise ValueError(f"{key}={str(path)!r}: damaged checkpoint, its config lacks {list(CONFIG_SECTIONS)}")
    if algo_name is not None and state["algo"] != algo_name:
        raise ValueError(f"{key}={str(path)!r}: checkpoint of algo {state['algo']!r}, not {algo_name!r}")
    try:  # every section as this version's schemas have it (an unknown key or a bad value is damage)
        check_config_sections(state["config"])
    except ValueError as err:
        raise ValueError(f"{key}={str(path)!r}: its config does not fit this version ({err})") from None
    for section in FINITE_SECTIONS:
        bad = next((name for name, t in _tensors(state.get(section)) if not _finite(name, t)), None)
        if bad is not None:
            raise ValueError(f"{key}={str(path)!r}: non-finite values in {section}{bad} (a diverged or damaged run)")
    return state


def check_config_sections(config: Mapping[str, Any]) -> None:
    """A checkpoint's config sections against the schemas (:mod:`uav_torchrl.config`); predict may be null."""
    from uav_torchrl.config import PredictConfig, StateConfig, algo_schema, check_section

    EnvConfig.from_any(config["env"])
    check_section(StateConfig, config["state"], "state.")
    if config["predict"] is not None:
        check_section(PredictConfig, config["predict"], "predict.")
    check_section(algo_schema(config["algo"]), config["algo"], "algo.")


#: what only resuming needs beyond :data:`POLICY_KEYS` (a policy-only export drops these)
RESUME_KEYS = ("loss", "opt_actor", "opt_critic", "buffer", "noise", "gp_data", "gp_since_fit", "rng", "env_rng")
#: checkpoint sections whose floating-point tensors must all be finite (networks, optimiser moments, replay data,
#: the GP); the GP data and an episode in progress hold NaN by design (unused steps), so they are not checked
FINITE_SECTIONS = ("actor", "loss", "opt_actor", "opt_critic", "buffer", "demos", "predictor")


def _tensors(value: Any, name: str = "") -> Iterator[tuple[str, torch.Tensor]]:
    """Every tensor in a nested checkpoint entry (dicts, lists, TensorDicts), with its dotted name."""
    if isinstance(value, torch.Tensor):
        yield name, value
    elif isinstance(value, TensorDictBase):
        for k, v in value.items(include_nested=True, leaves_only=True):
            yield f"{name}.{k}", v
    elif isinstance(value, Mapping):
        for k, v in value.items():
            yield from _tensors(v, f"{name}.{k}")
    elif isinstance(value, list | tuple):
        for i, v in enumerate(value):
            yield from _tensors(v, f"{name}[{i}]")


def _finite(name: str, t: torch.Tensor) -> bool:
    """Finite, or not a float, or a GPyTorch constraint's bound (an upper bound may be +inf)."""
    return not t.is_floating_point() or name.endswith("_bound") or bool(torch.isfinite(t).all())


#: what a trained agent needs (:func:`agent_from_state`; its config, logs and GP): a policy-only export keeps these
#: and drops what only resuming needs (replay buffers, optimisers, critic and targets, noise and RNG states)
POLICY_KEYS = ("format", "algo", "config", "rows", "evals", "frames", "updates", "actor", "predictor")


def policy_only(state: Mapping[str, Any]) -> dict[str, Any]:
    """A training checkpoint reduced to its agent (~0.8 MB instead of ~40 MB after 100 episodes): evaluate, explain
    and the figure scripts read it like the full file; resuming or reading the critic refuses it by name."""
    slim = {**{k: state.get(k) for k in POLICY_KEYS}, "policy_only": True}
    if isinstance(slim["predictor"], Mapping):  # a state written in an older format holds the GP's N x N factor
        slim["predictor"] = {k: v for k, v in slim["predictor"].items() if k != "chol"}
    return slim


def refuse_policy_only(state: Mapping[str, Any], path: str | Path, key: str, needs: str) -> None:
    """One ValueError naming ``key`` if ``state`` is a :func:`policy_only` export (it has no ``needs``)."""
    if state.get("policy_only"):
        raise ValueError(
            f"{key}={str(path)!r}: a policy-only checkpoint (uav_torchrl.export_policy) holds no {needs}; "
            "pass the training run's checkpoint.pt"
        )


def buffer_state(buffer) -> dict[str, Any]:
    """A replay buffer's filled part (storage order), its write cursor and sampler state: what an exact
    resume needs, without the unused (uninitialised) capacity ``state_dict()`` would also store."""
    sd = buffer.state_dict()
    n = len(buffer)
    return {
        "compact": True,
        "data": buffer[:n].clone() if n else None,
        "writer": sd["_writer"],
        "sampler": sd["_sampler"],
    }


def load_buffer_state(buffer, state: Mapping[str, Any]) -> None:
    """Refill a fresh buffer from :func:`buffer_state` (or from a full ``state_dict()`` of older checkpoints)."""
    if not state.get("compact"):
        buffer.load_state_dict(state)
        return
    if state["data"] is not None:
        buffer.extend(state["data"])  # slots 0 .. n-1 in the saved order
    buffer._writer.load_state_dict(dict(state["writer"]))  # the cursor where the next frame goes (it may wrap)
    buffer._sampler.load_state_dict(dict(state["sampler"]))


def _first_difference(prefix: str, saved: Any, now: Any) -> tuple[str, Any, Any] | None:
    if isinstance(saved, Mapping) and isinstance(now, Mapping):
        for k in sorted(set(saved) | set(now), key=str):
            diff = _first_difference(f"{prefix}.{k}", saved.get(k), now.get(k))
            if diff is not None:
                return diff
        return None
    return None if saved == now else (prefix, saved, now)


def check_same_config(state: Mapping[str, Any], config: Mapping[str, Any], path: str, key: str = "resume") -> None:
    """One ValueError naming the first config key whose value differs from the checkpoint's."""
    for section in CONFIG_SECTIONS:
        diff = _first_difference(section, state["config"].get(section), config.get(section))
        if diff is not None:
            name, saved, now = diff
            raise ValueError(f"{key}={path!r}: checkpoint was trained with {name}={saved!r}, this run has {now!r}")


@dataclass
class TrainedAgent:
    """A trained actor behind the state extraction (and GP fill) it was trained with."""

    actor: TensorDictModule
    state_config: Mapping[str, Any] | None
    predict: Mapping[str, Any] | None = None  # conf/predict keys; None = trained without the predictor
    predictor_state: Mapping[str, Any] | None = None
    observed_env: Mapping[str, Any] | None = None  # OBSERVED_ENV_KEYS of the training env
    algo: Mapping[str, Any] | None = None  # the checkpoint's algo keys as trained (its start is built from them)
    dynamics_env: Mapping[str, Any] | None = None  # DYNAMICS_ENV_KEYS of the training env

    def env_config(self, env_config: EnvConfig) -> EnvConfig:
        """``env_config`` with the training env's observation keys (the search cue), so the state fits the actor."""
        return EnvConfig.from_any(env_config, **dict(self.observed_env or {}))

    def dynamics_notes(self, env_config: EnvConfig) -> list[str]:
        """One line per DYNAMICS_ENV_KEYS value of the training env that ``env_config`` does not share."""
        trained = dict(self.dynamics_env or {})
        return [
            f"note: the agent was trained with env.{k}={v!r}; this evaluation flies env.{k}={getattr(env_config, k)!r}"
            for k, v in trained.items()
            if getattr(env_config, k) != v
        ]

    def wrap(self, env: UAVSearchTrackEnv) -> EnvBase:
        """``env`` with the GP fill transform when the agent was trained with it (learning off)."""
        if self.predict is None:
            return env
        p = self.predict
        predictor = make_predictor(p)
        if self.predictor_state is not None:
            predictor.load_state_dict(dict(self.predictor_state))
        return TransformedEnv(env, make_fill(predictor, AccelerationDataset(p["w"], p["m"]), p, learn=False))

    def policy(self, env_config: EnvConfig) -> TensorDictModuleBase:
        """State transforms followed by the actor, for the env returned by :meth:`wrap`."""
        transforms = make_state_transforms(env_config, self.state_config, predicted=self.predict is not None)
        return TensorDictSequential(transforms, self.actor)

    def state_names(self, env_config: EnvConfig) -> list[str]:
        """The column names of the policy state this agent reads, from its own state extraction (not the width)."""
        return make_state_transforms(self.env_config(env_config), self.state_config)[-1].feature_names


def agent_from_checkpoint(path: str, env_config: EnvConfig) -> TrainedAgent:
    """The trained agent of a training checkpoint; one ValueError naming ``checkpoint`` if it does not fit."""
    return agent_from_state(load_checkpoint(path, None, key="checkpoint"), path, env_config)


def agent_from_state(state: Mapping[str, Any], path: str, env_config: EnvConfig) -> TrainedAgent:
    """:func:`agent_from_checkpoint` of a checkpoint already read by ``load_checkpoint`` (``path`` names it in
    errors): callers that also need its critic or log read the file once."""
    from uav_torchrl.algos.factory import make_actor, make_env

    cfg = dict(state["config"])
    trained_env = EnvConfig.from_any(cfg["env"])
    observed = {k: getattr(trained_env, k) for k in OBSERVED_ENV_KEYS}
    env = make_env(EnvConfig.from_any(env_config, **observed), cfg["state"], num_envs=1, seed=0)  # specs only
    actor = make_actor(cfg["algo"], env)
    try:
        actor.load_state_dict(state["actor"])
    except RuntimeError as err:
        raise ValueError(f"checkpoint={path!r}: the actor does not fit this env ({err})") from err
    predict = cfg["predict"] if state.get("predictor") is not None else None
    dynamics = {k: getattr(trained_env, k) for k in DYNAMICS_ENV_KEYS}
    return TrainedAgent(actor, cfg["state"], predict, state["predictor"], observed, dict(cfg["algo"]), dynamics)
