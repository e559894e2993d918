"""Structured configs: one typed dataclass per config group and entry point, registered in Hydra's ConfigStore.

The dataclasses hold every key's default (the paper's value where the paper gives one) and its range check
(``metadata={"check": ...}``, beside the field); OmegaConf enforces the types. The group files of ``conf/`` start
from these schemas (``defaults: [schema_..., _self_]``) and set only what differs: ``conf/env/paper.yaml`` is the
schema itself, ``conf/env/default.yaml`` lists the keys beyond the paper. The environment's schema is
:class:`uav_torchrl.envs.EnvConfig` (its checks are ``EnvConfig.validate``).

:func:`check_section` turns a plain mapping into a checked one: an unknown key, a value of the wrong type or one
out of range gives one ``ValueError('<key>=<value>: why')``, before any work.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from uav_torchrl.envs import EnvConfig
from uav_torchrl.validation import (
    Check,
    betas,
    boolean,
    cells,
    choice,
    device,
    integer,
    number,
    or_null,
    path_or_null,
    text,
)

#: torch.optim.Adam implementations (``adam=``): fused (one kernel, ~4x faster steps on this CPU), foreach, for_loop
ADAM_IMPLS = ("fused", "foreach", "for_loop")
#: TorchRL loggers a training can write under <run>/logs (``logger=``; episodes.csv is always written)
LOGGERS = ("csv", "tensorboard", "wandb", "none")
#: the actor-critic objective around the same actor and critic (``algo.loss``)
LOSSES = ("ddpg", "td3")
#: hidden activation of the critic (``algo.critic_activation``)
CRITIC_ACTIVATION_NAMES = ("tanh", "relu", "leaky_relu")
#: where KbDDPG's learned correction is held at the prior (``algo.correction_gate``; beyond the paper)
GATE_NAMES = ("none", "search")
#: LeanKAN (vectorised) or pykan's MultKAN itself, the reference (``algo.kan_impl``)
KAN_IMPLS = ("lean", "pykan")
#: policies the evaluation and the rollout fly without a checkpoint (``policy=``)
POLICIES = ("prior", "cpp", "random_walk", "straight", "oracle")
#: evaluate's ``after_sighting``: the policy all episode, or the oracle from the first sighting on
AFTER_SIGHTING = ("policy", "oracle")
#: episode video formats (``video_format=``)
VIDEO_FORMATS = ("mp4", "gif")


def _c(default: Any, check: Check | None = None, factory: Any = None) -> Any:
    """A dataclass field with its default (or default factory) and its range check."""
    meta = {"check": check} if check is not None else {}
    if factory is not None:
        return field(default_factory=factory, metadata=meta)
    return field(default=default, metadata=meta)


# ---------------------------------------------------------------- groups
@dataclass
class StateConfig:
    """``state.*``: the Sec 3.1 state extraction (:func:`uav_torchrl.transforms.make_state_transforms`)."""

    w0: int = _c(1, integer(1))  # W(0): points in the newest window
    d: int = _c(4, integer(1))  # Table 1: window growth every u windows
    u: int = _c(3, integer(1))  # Table 1: windows per size
    num_windows: int = _c(12, integer(1))  # windows I; h_s has 2 I values (12 windows use 84 of 100 points)
    normalise: bool = _c(True, boolean)  # ranges / R, window means / (v * history_length); bearings in radians
    frame: str = _c("world", choice("world", "body"))  # the centred history's axes; body: the UAV's heading frame
    search_flag: bool = _c(False, boolean)  # beyond the paper: a last column `searching`, 1 until the first sighting


@dataclass
class PredictConfig:
    """``predict.*``: the Sec 3.3 GP predictor and its mode switch (Table 1, Sec 4.2)."""

    w: int = _c(20, integer(1))  # input length: observed accelerations fed to the GP (Table 1 w_max = 30)
    m: int = _c(10, integer(1))  # output length: accelerations predicted per GP call
    m_max: int = _c(20, integer(1))  # Table 1: predicted steps before giving up (autoregressive beyond m)
    max_episodes: int = _c(50, integer(1))  # Sec 4.1: episodes of target data kept
    sigma_thresh: float = _c(36.0, number(0, lo_open=True))  # stop when the position variance (cells^2) exceeds this
    lengthscale: float | None = _c(None, or_null(number(0, lo_open=True)))  # RBF length-scale; null = learned
    noise: float | None = _c(None, or_null(number(0, lo_open=True)))  # observation noise variance; null = learned
    learn_subset: int = _c(200, integer(1))  # pairs used to learn the hyper-parameters
    learn_iters: int = _c(20, integer(0))  # Adam steps on the marginal likelihood
    fit_pairs: int = _c(1500, integer(1))  # most recent pairs the GP is conditioned on
    refit_every: int = _c(10, integer(1))  # finished episodes between refits
    accel_window: int = _c(7, integer(3))  # positions per least-squares quadratic giving one acceleration
    velocity_window: int = _c(4, integer(2))  # positions per least-squares line giving a prediction's start velocity
    fallback_steps: int = _c(0, integer(0))  # beyond the paper: constant-velocity steps where the GP cannot plan
    relocalise_steps: int = _c(0, integer(0))  # beyond the paper: the spiral's steps after a prediction ends unseen
    relocalise_spacing: float = _c(20.0, number(0, lo_open=True))  # cells between the spiral's rings


@dataclass
class AlgoConfig:
    """``algo.*`` of every DDPG-family algorithm (Sec 3.5, Table 1)."""

    name: str = MISSING  # ddpg | kan_ddpg | kbddpg | ddpgfd (checked against the known algorithms)
    lr_actor: float = _c(5.0e-4, number(0, 1, lo_open=True))  # Table 1 l_a
    lr_critic: float = _c(2.0e-3, number(0, 1, lo_open=True))  # Table 1 l_c
    betas: list[float] = _c(None, betas, factory=lambda: [0.9, 0.999])  # Table 1 Adam beta
    gamma: float = _c(0.99, number(0, 1, lo_open=True))  # Table 1 discount
    tau: float = _c(0.005, number(0, 1, lo_open=True))  # Table 1 soft update
    critic_cells: list[int] = _c(None, cells, factory=lambda: [512, 512])  # Sec 4.1: 512 hidden units
    critic_activation: str = _c("tanh", choice(*CRITIC_ACTIVATION_NAMES))  # tanh: torchrl MLP's default
    sigma_init: float = _c(0.3, number(0))  # Gaussian exploration noise, annealed ...
    sigma_end: float = _c(0.05, number(0))  # ... to this ...
    annealing_steps: int = _c(20000, integer(1))  # ... over this many frames
    actor_delay_frames: int = _c(0, integer(0))  # critic-only updates for this many frames after the warm-up
    reward_scale: float = _c(1.0, number(0, lo_open=True))  # rewards the critic learns from are x this
    loss: str = _c("ddpg", choice(*LOSSES))  # ddpg (TorchRL DDPGLoss, the paper) | td3 (TorchRL TD3Loss)
    policy_delay: int = _c(1, integer(1))  # actor step every this many critic steps (TD3 uses 2)
    policy_noise: float = _c(0.2, number(0))  # td3 only: target policy smoothing noise (rad/step) ...
    noise_clip: float = _c(0.5, number(0))  # ... clipped at this
    prior_weight: float = _c(0.0, number(0, 1e6))  # beyond the paper: actor loss + w (pi - pi_start)^2


@dataclass
class KanAlgoConfig(AlgoConfig):
    """KbDDPG and KAN-DDPG: the KAN actor (Sec 3.5), with the prior compiled in (KbDDPG)."""

    prior: str = _c("phi_g - 10*phi_o", text)  # Sec 4.1 prior over the state's entries (k_p = 10)
    extra_nodes: int = _c(2, integer(0))  # Sec 4.1: KAN nodes added after embedding the prior
    kan_impl: str = _c("lean", choice(*KAN_IMPLS))  # lean (vectorised LeanKAN) | pykan (the reference, ~7x slower)
    seed: int = _c(0, integer(0))  # KAN / spline initialisation seed (the YAML files give the run seed)
    correction_gate: str = _c("none", choice(*GATE_NAMES))  # beyond the paper: search = the prior until first sighting


@dataclass
class MlpAlgoConfig(AlgoConfig):
    """DDPG: an MLP actor with a tanh head (Sec 4.4 baseline)."""

    actor_cells: list[int] = _c(None, cells, factory=lambda: [256, 256])


@dataclass
class DDPGfDConfig(MlpAlgoConfig):
    """DDPGfD (Sec 4.4): DDPG with demonstrations of the prior policy in the buffer and a behaviour-cloning term."""

    demo_episodes: int = _c(4, integer(1))  # demonstrator episodes stored before training
    demo_ratio: float = _c(0.25, number(0, 1, lo_open=True, hi_open=True))  # share of every batch from them
    bc_weight: float = _c(1.0, number(0))  # weight of the behaviour-cloning loss ||pi(s) - a_demo||^2


@dataclass
class PPOConfig:
    """``algo.*`` of PPO (beyond the paper): TorchRL's ``ClipPPOLoss`` and ``GAE`` over many worlds at once."""

    name: str = "ppo"
    actor: str = _c("mlp", choice("mlp", "kan_prior"))  # mlp: a tanh MLP mean | kan_prior: KbDDPG's KAN as the mean
    prior: str = _c("phi_g - 10*phi_o", text)  # kan_prior: the prior compiled in (Sec 4.1, k_p = 10)
    extra_nodes: int = _c(2, integer(0))  # kan_prior: KAN nodes added after embedding the prior
    seed: int = _c(0, integer(0))  # network initialisation seed (the YAML file gives the run seed)
    actor_cells: list[int] = _c(None, cells, factory=lambda: [128, 128])  # mlp: hidden widths
    critic_cells: list[int] = _c(None, cells, factory=lambda: [128, 128])  # V(s): hidden widths
    init_std: float = _c(0.5, number(0, lo_open=True))  # the Gaussian's starting std (rad per unit time)
    lr: float = _c(3.0e-4, number(0, 1, lo_open=True))  # Adam, actor and critic
    gamma: float = _c(0.99, number(0, 1, lo_open=True))
    gae_lambda: float = _c(0.95, number(0, 1))
    clip_epsilon: float = _c(0.2, number(0, 1, lo_open=True))
    entropy_coeff: float = _c(0.0, number(0))
    critic_coeff: float = _c(0.5, number(0, lo_open=True))
    max_grad_norm: float = _c(0.5, number(0, lo_open=True))
    rollout_steps: int = _c(32, integer(1))  # steps per world per collection: frames per batch = num_envs x this
    epochs: int = _c(4, integer(1))  # passes over each batch
    minibatch_size: int = _c(2048, integer(1))
    reward_scale: float = _c(0.01, number(0, lo_open=True))  # rewards the critic learns from are x this


#: the algo schema of each algorithm (``algo.name``)
ALGO_SCHEMAS: dict[str, type] = {
    "ddpg": MlpAlgoConfig,
    "ddpgfd": DDPGfDConfig,
    "kan_ddpg": KanAlgoConfig,
    "kbddpg": KanAlgoConfig,
    "ppo": PPOConfig,
}


# ---------------------------------------------------------------- entry points
@dataclass
class RunFolder:
    """Keys every entry point has (its run folder is checked before Hydra writes anything); the default is
    conf/run_folder.yaml's, which the experiments compose too."""

    overwrite: bool = _c(MISSING, boolean)  # true: write into a hydra.run.dir that already holds files


@dataclass
class TrainConfig(RunFolder):
    """``python -m uav_torchrl.train``: the run keys (the groups: env, state, algo, predict)."""

    episodes: int = _c(20, integer(1))  # training episodes (the paper: 100)
    num_envs: int = _c(1, integer(1))  # worlds stepped together (the paper trains one at a time)
    seed: int = _c(0, integer(0))
    frames_per_batch: int = _c(50, integer(1))  # env steps collected between update rounds
    updates_per_frame: float = _c(1.0, number(0, 64))  # gradient updates per collected env step (Algorithm 1: 1)
    batch_size: int = _c(256, integer(1))
    device: str = _c("cpu", device)  # cpu | cuda | cuda:N | auto: env, networks, replay buffer (the GP: CPU)
    adam: str = _c("fused", choice(*ADAM_IMPLS))  # torch.optim.Adam kernel
    buffer_size: int = _c(100_000, integer(1))
    warmup_frames: int = _c(500, integer(0))  # frames collected before the first update
    checkpoint_every: int = _c(10, integer(1))  # episodes between checkpoints (written atomically)
    resume: str | None = _c(None, path_or_null)  # a checkpoint.pt to continue from (same config)
    use_predictor: bool = _c(True, boolean)  # Sec 3.3: the GP fill of the lost target's position
    eval_every: int = _c(5, integer(0))  # episodes between evaluations on the fixed suite (eval.csv); 0 = off
    eval_episodes: int = _c(16, integer(1))  # worlds in that suite
    eval_suite_seed: int = _c(1000, integer(0))  # its seed (uav_torchrl.evaluate's default: the same worlds)
    final_eval_episodes: int = _c(32, integer(0))  # the start and the trained actor on this many suite worlds
    logger: str = _c("csv", choice(*LOGGERS))  # TorchRL logger under <run>/logs
    wandb_online: bool = _c(False, boolean)  # wandb runs offline unless true
    progress: bool = _c(True, boolean)  # tqdm progress bar over episodes
    flush_denormal: bool = _c(True, boolean)  # flush float32 denormals to zero while training (same results)
    env: Any = None
    state: Any = None
    algo: Any = None
    predict: Any = None


@dataclass
class EvaluateConfig(RunFolder):
    """``python -m uav_torchrl.evaluate``: a policy or a checkpoint on the fixed, seeded suite of worlds."""

    policy: str = _c("prior", choice(*POLICIES))  # the policy flown without a checkpoint
    checkpoint: str | None = _c(None, path_or_null)  # a training checkpoint.pt: its trained actor instead
    episodes: int = _c(100, integer(1))  # episodes (one world each) in the suite
    batch_size: int = _c(128, integer(1))  # worlds stepped together; the suite does not depend on it
    suite_seed: int = _c(1000, integer(0))  # seeds the suite: every policy sees the same worlds
    relocalise_window: int = _c(20, integer(1))  # a loss counts as re-localised if seen again within this
    k_p: float = _c(10.0, number(0))  # the prior policy's avoidance coefficient (Table 1)
    planner_k_p: float = _c(10.0, number(0))  # the coverage planner's avoidance weight (policy=cpp only)
    pictures: int = _c(3, integer(0))  # episode pictures of the first worlds
    video: int = _c(0, integer(0))  # episode videos of the first this many worlds (the video extra)
    video_format: str = _c("mp4", choice(*VIDEO_FORMATS))
    progress: bool = _c(True, boolean)
    after_sighting: str = _c("policy", choice(*AFTER_SIGHTING))  # oracle: a ceiling, the oracle from first sighting
    relocalise_steps: int | None = _c(None, or_null(integer(0)))  # with a checkpoint: its predict.relocalise_steps
    relocalise_spacing: float | None = _c(None, or_null(number(0, lo_open=True)))  # likewise relocalise_spacing
    compare_start: bool = _c(False, boolean)  # with a kbddpg checkpoint: also fly its start, paired
    device: str = _c("cpu", device)
    env: Any = None
    state: Any = None  # (composed by preset=paper only; an evaluation reads a checkpoint's own)
    algo: Any = None
    predict: Any = None


@dataclass
class RolloutConfig(RunFolder):
    """``python -m uav_torchrl.rollout``: the batched env under a simple policy, metrics and a picture."""

    num_envs: int = _c(16, integer(1))  # worlds stepped together; one episode each
    seed: int = _c(0, integer(0))
    policy: str = _c("prior", choice(*POLICIES))
    k_p: float = _c(10.0, number(0))  # Table 1 avoidance coefficient of the prior policy
    picture: bool = _c(True, boolean)  # save episode_0.png of world 0
    env: Any = None
    state: Any = None  # (composed by preset=paper only)
    algo: Any = None
    predict: Any = None


@dataclass
class ExplainConfig(RunFolder):
    """``python -m uav_torchrl.explain``: a trained KAN actor read back as a formula."""

    checkpoint: str | None = _c(None, path_or_null)  # a training checkpoint.pt of a kbddpg or kan_ddpg run
    episodes: int = _c(100, integer(1))  # fixed-suite worlds on which the actor and its formula are both flown
    suite_seed: int = _c(1000, integer(0))
    fit_worlds: int = _c(16, integer(1))  # worlds whose states fit the edges; as many more check the agreement
    weight_simple: float = _c(0.8, number(0.0, 1.0))  # pykan suggest_symbolic's complexity weight per edge
    env: Any = None
    state: Any = None  # (composed by preset=paper only)
    algo: Any = None
    predict: Any = None


#: the entry points' schemas (the ConfigStore names their YAML files start from)
ENTRY_SCHEMAS: dict[str, type] = {
    "train": TrainConfig,
    "evaluate": EvaluateConfig,
    "rollout": RolloutConfig,
    "explain": ExplainConfig,
}
#: the groups' schemas: the ConfigStore names that the group files start from
GROUP_SCHEMAS: dict[tuple[str, str], type] = {
    ("env", "schema"): EnvConfig,
    ("state", "schema"): StateConfig,
    ("predict", "schema"): PredictConfig,
    ("algo", "schema_kan"): KanAlgoConfig,
    ("algo", "schema_mlp"): MlpAlgoConfig,
    ("algo", "schema_ddpgfd"): DDPGfDConfig,
    ("algo", "schema_ppo"): PPOConfig,
}


def register() -> None:
    """Store every schema in Hydra's ConfigStore (idempotent; each entry point calls it before composing)."""
    cs = ConfigStore.instance()
    for (group, name), node in GROUP_SCHEMAS.items():
        cs.store(group=group, name=name, node=node)
    store_schemas(ENTRY_SCHEMAS)


def store_schemas(schemas: Mapping[str, type]) -> None:
    """Store each schema in Hydra's ConfigStore as ``<name>_schema`` (a primary config's first default)."""
    cs = ConfigStore.instance()
    for name, node in schemas.items():
        cs.store(name=f"{name}_schema", node=node)


register()


def run_keys(schema: type) -> dict[str, Check]:
    """The range check of every run key of an entry point's schema (its groups left out)."""
    return {f.name: f.metadata["check"] for f in dataclasses.fields(schema) if "check" in f.metadata}


def check_section(schema: type, values: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``values`` checked against ``schema``: each key known, each value of its type and range; returns the values
    with the schema's defaults filled in. One ValueError ``'<prefix><key>=<value>: why'`` for the first bad key."""
    if isinstance(values, DictConfig):  # plain lists and dicts for the checks
        values = OmegaConf.to_container(values, resolve=True)  # type: ignore[assignment]
    known = {f.name: f for f in dataclasses.fields(schema)}
    for key, value in values.items():
        if key not in known:
            raise ValueError(f"{prefix}{key}={value!r}: unknown key (known: {sorted(known)})")
        check = known[key].metadata.get("check")
        if check is not None:
            check(f"{prefix}{key}", value)
    try:
        typed = OmegaConf.merge(OmegaConf.structured(schema), dict(values))
    except OmegaConfBaseException as err:
        key = str(getattr(err, "key", "") or "")
        value = values.get(key)
        kind = known[key].type if key in known else "its type"
        raise ValueError(f"{prefix}{key}={value!r}: must be of type {kind}") from None
    out = OmegaConf.to_container(typed, resolve=True, throw_on_missing=False)
    missing = [k for k, v in out.items() if v == "???"]
    if missing:
        raise ValueError(f"{prefix}{missing[0]}=???: must be given")
    return out  # type: ignore[return-value]


def algo_config(algo: Mapping[str, Any]) -> dict[str, Any]:
    """``algo`` checked against its algorithm's schema, the keys left out at the schema's defaults (the paper's)."""
    return check_section(algo_schema(algo), algo, "algo.")


def algo_schema(algo: Mapping[str, Any]) -> type:
    """The schema of ``algo`` by its ``name``; one ValueError for an unknown algorithm."""
    name = algo.get("name")
    if name not in ALGO_SCHEMAS:
        raise ValueError(f"algo.name={name!r}: unknown algorithm, expected one of {tuple(ALGO_SCHEMAS)}")
    return ALGO_SCHEMAS[str(name)]
