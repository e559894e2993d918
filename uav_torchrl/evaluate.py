"""Evaluate a policy on a fixed, seeded suite of worlds with 95% confidence intervals (Sec 4.3).

``python -m uav_torchrl.evaluate policy=prior|cpp|random_walk episodes=100 env.size=125`` (or
``checkpoint=outputs/train/.../checkpoint.pt`` for a trained actor) writes
``metrics.json``, ``episodes.csv`` and episode pictures to the Hydra output folder and prints a table.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import hydra
import torch
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from uav_torchrl.algos import TrainedAgent, agent_from_checkpoint
from uav_torchrl.algos.checkpoint import agent_from_state, load_checkpoint
from uav_torchrl.baselines import OracleAfterSighting
from uav_torchrl.config import EvaluateConfig, run_keys
from uav_torchrl.envs import EnvConfig, UAVSearchTrackEnv
from uav_torchrl.episodes import EPISODE_METRICS, run_batch
from uav_torchrl.files import atomic_write, write_json
from uav_torchrl.policies import make_policy
from uav_torchrl.schema import plain_config, validate_config
from uav_torchrl.stats import mean_ci, proportion_ci
from uav_torchrl.validation import (
    integer_at_least,
    resolve_device,
    text,
)

CONF_DIR = str(Path(__file__).resolve().parent.parent / "conf")


def suite_world_seed(suite_seed: int, world: int) -> int:
    """The seed of world ``world`` of suite ``suite_seed``: the world depends on these two numbers only."""
    return int(suite_seed) * 1_000_003 + int(world)


def evaluate_policy(
    policy_name: str,
    env_config: EnvConfig,
    episodes: int = 100,
    batch_size: int = 128,
    suite_seed: int = 1000,
    relocalise_window: int = 20,
    k_p: float = 10.0,
    picture_dir: Path | None = None,
    pictures: int = 0,
    progress: bool = False,
    checkpoint: str | None = None,
    agent: TrainedAgent | None = None,
    device: str | torch.device | None = None,
    videos: int = 0,
    video_format: str = "mp4",
    after_sighting: str = "policy",
    planner_k_p: float = 10.0,
) -> tuple[dict[str, dict[str, float]], dict[str, torch.Tensor]]:
    """Run ``episodes`` episodes of ``policy_name``; returns (summary with 95% CIs, per-episode metrics).

    World i of the suite has its own random stream seeded ``suite_world_seed(suite_seed, i)`` (map, start,
    target path, sensing noise, the random walk's turns): the suite is the same for any ``batch_size``, and
    the first k worlds of a larger suite are the k-world suite, so policies are compared on the same worlds.
    A trained ``agent`` (or the one in ``checkpoint``) runs behind the
    state extraction and GP fill it was trained with. ``after_sighting="oracle"``: from each episode's first
    sighting on, the oracle (true target bearing, ``k_p``) flies instead (:class:`OracleAfterSighting`, a ceiling).
    ``planner_k_p`` is the coverage planner's avoidance weight (``policy_name="cpp"``).
    """
    episodes, batch_size = integer_at_least("episodes", episodes), integer_at_least("batch_size", batch_size)
    EVALUATE_KEYS["k_p"]("k_p", k_p)
    EVALUATE_KEYS["planner_k_p"]("planner_k_p", planner_k_p)
    EVALUATE_KEYS["after_sighting"]("after_sighting", after_sighting)
    # a bad checkpoint or an unknown name fails before any work; a trained actor is stateless and
    # loaded once, the named baselines are built per batch (the random walk is seeded per batch)
    if checkpoint is not None:  # the experiments' path: name a training filter this evaluation does not fly
        agent = agent_from_checkpoint(checkpoint, env_config)
        for note in agent.dynamics_notes(env_config):
            print(note)
    if device is None:  # a trained agent runs where its actor is (training's own device); baselines on the CPU
        tensors = itertools.chain(agent.actor.parameters(), agent.actor.buffers()) if agent is not None else iter(())
        device = next((t.device for t in tensors), torch.device("cpu"))
    elif agent is not None:
        agent.actor.to(device)
    if agent is not None:  # the trained agent's own search-cue keys (its state needs them)
        env_config = agent.env_config(env_config)
    trained = agent.policy(env_config) if agent is not None else None
    if trained is None:
        make_policy(policy_name, env_config)
    per: dict[str, list[torch.Tensor]] = {k: [] for k in EPISODE_METRICS}
    batches = math.ceil(episodes / batch_size)
    bar = tqdm(total=batches * env_config.max_steps, disable=not progress, desc=f"evaluate {policy_name}")
    for b in range(batches):
        n = min(batch_size, episodes - b * batch_size)
        seeds = [suite_world_seed(suite_seed, b * batch_size + j) for j in range(n)]
        env = UAVSearchTrackEnv(env_config, num_envs=n, seed=suite_seed + b, device=device, world_seeds=seeds)
        if agent is not None:
            env = agent.wrap(env)
        if trained is not None:
            policy = trained
        else:
            policy = make_policy(
                policy_name, env_config, k_p=k_p, seed=suite_seed + b, world_seeds=seeds, planner_k_p=planner_k_p
            )
        if after_sighting == "oracle":
            policy = OracleAfterSighting(policy, make_policy("oracle", env_config, k_p=k_p))
        m = run_batch(
            env,
            policy,
            relocalise_window,
            picture_dir if b == 0 else None,
            pictures,
            on_step=lambda: bar.update(1),
            video_dir=picture_dir if b == 0 and videos else None,
            videos=videos,
            video_format=video_format,
        )
        bar.update((b + 1) * env_config.max_steps - bar.n)  # batches may end before T
        for k, v in m.items():
            per[k].append(v)
    bar.close()
    data = {k: torch.cat(v) for k, v in per.items()}
    summary = {
        "coverage": mean_ci(data["coverage"]),
        "search_success_rate": proportion_ci(float(data["search_success"].sum()), episodes),
        "first_detection_step": mean_ci(data["first_detection"]),
        "tracking_steps": mean_ci(data["tracking_steps"]),
        "hold_rate": mean_ci(data["hold_rate"]),
        "collision_rate": proportion_ci(float(data["collision"].sum()), episodes),
        "corner_trap_rate": proportion_ci(float(data["collision_flip"].sum()), episodes),  # collisions after flips
        "relocalisation_rate": proportion_ci(float(data["relocalised"].sum()), float(data["losses"].sum())),
        "episode_reward": mean_ci(data["reward"]),
        "episode_length": mean_ci(data["length"]),
    }
    return summary, data


def write_results(out: Path, policy: str, config: dict[str, Any], summary: dict, data: dict[str, torch.Tensor]) -> None:
    """``metrics.json`` (config + summary) and ``episodes.csv`` (one row per episode) in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "metrics.json", {"policy": policy, "config": config, "metrics": summary})
    rows = [",".join(["episode", *EPISODE_METRICS])]
    for i in range(len(data["reward"])):
        rows.append(",".join([str(i)] + [f"{float(data[k][i]):.6g}" for k in EPISODE_METRICS]))
    atomic_write(out / "episodes.csv", "\n".join(rows) + "\n")


def format_table(policy: str, summary: dict[str, dict[str, float]]) -> str:
    """A plain-text table: metric, mean and the 95% interval."""
    lines = [f"policy={policy}", f"  {'metric':22s} {'mean':>10s}   95% CI"]
    for key, s in summary.items():
        lines.append(f"  {key:22s} {s['mean']:10.3f}   [{s['ci_low']:.3f}, {s['ci_high']:.3f}]  n={s['n']}")
    return "\n".join(lines)


#: metrics compared by the end-of-run evaluation of the starting and the trained actor
COMPARE_FIELDS = (
    "tracking_steps",
    "search_success",
    "first_detection",
    "hold_rate",
    "coverage",
    "collision",
    "reward",
)


def compare_to_start(
    start: TrainedAgent, trained: TrainedAgent, env_config: EnvConfig, episodes: int, suite_seed: int
) -> dict[str, dict[str, Any]]:
    """Both actors on the same fixed suite (uav_torchrl.evaluate), compared by :func:`paired_comparison`."""
    _, a = evaluate_policy("start", env_config, episodes, suite_seed=suite_seed, agent=start)
    _, b = evaluate_policy("trained", env_config, episodes, suite_seed=suite_seed, agent=trained)
    return paired_comparison(a, b, episodes, suite_seed)


def paired_comparison(
    a: dict[str, torch.Tensor], b: dict[str, torch.Tensor], episodes: int, suite_seed: int
) -> dict[str, dict[str, Any]]:
    """Per-episode metrics of the start (``a``) and the trained actor (``b``) on the same suite worlds: per
    metric the mean and 95% interval of each and of the paired per-world difference (trained - start), and
    a verdict line on tracking steps and collisions (``helped`` needs the difference's interval above 0
    and no more collisions). ``first_detection`` and ``hold_rate`` are undefined where the target was never
    seen: each side's mean is over its own finds, the difference over the worlds where both found it."""
    out: dict[str, dict[str, Any]] = {}
    for k in COMPARE_FIELDS:
        out[k] = {"start": mean_ci(a[k]), "trained": mean_ci(b[k]), "difference": mean_ci(b[k] - a[k])}
    track, coll = out["tracking_steps"]["difference"], out["collision"]["difference"]
    if track["ci_low"] > 0 and coll["mean"] <= 0:
        verdict = "helped"
    elif track["ci_high"] < 0 or coll["ci_low"] > 0:
        verdict = "hurt"
    else:
        verdict = "no clear difference"
    out["verdict"] = {
        "text": f"training {verdict}: tracking steps {track['mean']:+.1f} [{track['ci_low']:+.1f}, "
        f"{track['ci_high']:+.1f}], collision rate {coll['mean']:+.3f} (paired over {episodes} suite worlds, "
        f"seed {suite_seed})",
        "helped": verdict == "helped",
    }
    return out


def start_agent_from_checkpoint(
    path: str, env_config: EnvConfig, trained: TrainedAgent | None = None, algo: Mapping[str, Any] | None = None
) -> TrainedAgent:
    """The agent a KbDDPG or PPO checkpoint started from, behind the checkpoint's GP, for a paired comparison:
    KbDDPG's prior compiled into a fresh KAN actor (its extra nodes start at zero output, so it is the prior
    exactly); PPO's policy as built from its ``algo.seed`` (the KAN prior, or the MLP's initial weights).
    ``trained`` / ``algo``: the checkpoint's agent and algo config when the caller has already read them
    (each saves a load of the whole checkpoint, replay buffer included)."""
    from uav_torchrl.algos.checkpoint import load_checkpoint
    from uav_torchrl.algos.factory import make_actor, make_env

    if trained is None:
        trained = agent_from_checkpoint(path, env_config)
    if algo is None:  # a TrainedAgent from agent_from_checkpoint carries it; read the file only otherwise
        algo = (
            trained.algo
            if trained.algo is not None
            else load_checkpoint(path, None, key="checkpoint")["config"]["algo"]
        )
    if algo["name"] not in ("kbddpg", "ppo"):
        raise ValueError(
            f"compare_start=true: needs a kbddpg or ppo checkpoint (a start to rebuild), got {algo['name']!r}"
        )
    shell = make_env(trained.env_config(env_config), trained.state_config, num_envs=1, seed=0)
    return dataclasses.replace(trained, actor=make_actor(algo, shell))


#: the run keys of the evaluation and their checks (uav_torchrl.config.EvaluateConfig)
EVALUATE_KEYS = run_keys(EvaluateConfig)
#: evaluate keys that override a checkpoint's own ``predict`` keys (the fill's, not the GP's): null = as trained
PREDICT_OVERRIDES = ("relocalise_steps", "relocalise_spacing")


def validate(cfg: Mapping[str, Any] | DictConfig) -> None:
    """One ValueError naming the first bad key, before any work (an unknown env key included)."""
    c = plain_config(cfg)
    validate_config(c, EVALUATE_KEYS if not c["checkpoint"] else {**EVALUATE_KEYS, "policy": text})
    if c["compare_start"] and not c["checkpoint"]:
        raise ValueError("compare_start=True: needs checkpoint=PATH (a kbddpg training checkpoint)")
    default_planner_k_p = EvaluateConfig.planner_k_p  # type: ignore[attr-defined]
    if c["planner_k_p"] != default_planner_k_p and (c["checkpoint"] or c["policy"] != "cpp"):
        raise ValueError(f"planner_k_p={c['planner_k_p']}: only policy=cpp (the coverage planner) reads it")
    for key in PREDICT_OVERRIDES:
        if c[key] is not None and not c["checkpoint"]:
            raise ValueError(f"{key}={c[key]}: needs checkpoint=PATH (a checkpoint trained with the predictor)")


def with_predict_overrides(agent: TrainedAgent, overrides: Mapping[str, Any]) -> TrainedAgent:
    """``agent`` with the non-null ``overrides`` of its ``predict`` keys (evaluate's ``relocalise_*``); the GP's fit
    and the actor are unchanged. A checkpoint trained without the predictor has none to override: a ValueError."""
    over = {k: v for k, v in overrides.items() if v is not None}
    if not over:
        return agent
    if agent.predict is None:
        key = next(iter(over))
        raise ValueError(f"{key}={over[key]}: the checkpoint was trained without the predictor (use_predictor=false)")
    return dataclasses.replace(agent, predict={**agent.predict, **over})


def env_as_trained(trained_env: Mapping[str, Any], cfg_env: Mapping[str, Any], overrides: list[str]) -> EnvConfig:
    """The env an evaluation of a checkpoint flies: the one it was trained in, with the ``env.<key>=`` values this
    command sets; ``env=<option>`` on the command line flies that option (the paper's, say) instead."""
    keys = [o.lstrip("+~").split("=", 1)[0] for o in overrides]
    if "env" in keys:
        return EnvConfig.from_any(cfg_env)
    named = {k.removeprefix("env."): cfg_env[k.removeprefix("env.")] for k in keys if k.startswith("env.")}
    return EnvConfig.from_any(trained_env, **named)


@hydra.main(version_base=None, config_path=CONF_DIR, config_name="evaluate")
def main(cfg: DictConfig) -> dict[str, Any]:
    """Hydra entry point (see module docstring)."""
    validate(cfg)
    hydra_cfg = hydra.core.hydra_config.HydraConfig.get()
    out = Path(hydra_cfg.runtime.output_dir)
    env_config = EnvConfig.from_any(cfg.env)
    name = "checkpoint" if cfg.checkpoint else str(cfg.policy)
    after = str(cfg.after_sighting)
    agent = None
    if cfg.checkpoint:  # flown in the env it was trained in, but for what this command sets
        state = load_checkpoint(str(cfg.checkpoint), None, key="checkpoint")
        env_config = env_as_trained(state["config"]["env"], cfg.env, list(hydra_cfg.overrides.task))
        print("env: as the checkpoint was trained, with the env keys of this command (env=NAME flies that env)")
        agent = agent_from_state(state, str(cfg.checkpoint), env_config)
        agent = with_predict_overrides(agent, {k: cfg[k] for k in PREDICT_OVERRIDES})
    for note in agent.dynamics_notes(env_config) if agent is not None else []:
        print(note)
    device = resolve_device("device", cfg.device)
    summary, data = evaluate_policy(
        name,
        env_config,
        episodes=cfg.episodes,
        batch_size=cfg.batch_size,
        suite_seed=int(cfg.suite_seed),
        relocalise_window=cfg.relocalise_window,
        k_p=float(cfg.k_p),
        picture_dir=out,
        pictures=int(cfg.pictures),
        progress=bool(cfg.progress),
        agent=agent,
        device=device,
        videos=int(cfg.video),
        video_format=str(cfg.video_format),
        after_sighting=after,
        planner_k_p=float(cfg.planner_k_p),
    )
    config = {**OmegaConf.to_container(cfg, resolve=True), "env": dataclasses.asdict(env_config)}  # the env flown
    write_results(out, name, config, summary, data)
    print(format_table(name, summary))
    written = "metrics.json and episodes.csv"
    if cfg.compare_start:  # the same suite for the start (the prior) and the trained actor, paired
        start = start_agent_from_checkpoint(str(cfg.checkpoint), env_config, agent)
        start_summary, start_data = evaluate_policy(
            "start",
            env_config,
            cfg.episodes,
            cfg.batch_size,
            suite_seed=int(cfg.suite_seed),
            k_p=float(cfg.k_p),
            agent=start,
            device=device,
            after_sighting=after,
        )  # the trained side is the evaluation above: same worlds for any batch_size
        result = paired_comparison(start_data, data, int(cfg.episodes), int(cfg.suite_seed))
        write_results(out / "start", "start", config, start_summary, start_data)
        write_json(out / "before_after.json", result)
        for k in COMPARE_FIELDS:
            d = result[k]["difference"]
            print(
                f"  start -> trained {k:15s} {result[k]['start']['mean']:9.3f} -> {result[k]['trained']['mean']:9.3f}"
                f"  (paired {d['mean']:+.3f} [{d['ci_low']:+.3f}, {d['ci_high']:+.3f}])"
            )
        print(f"  {result['verdict']['text']}")
        written += ", before_after.json and start/ (the start actor's metrics.json and episodes.csv)"
    print(f"wrote {out}/{written}")
    return summary


if __name__ == "__main__":
    main()
