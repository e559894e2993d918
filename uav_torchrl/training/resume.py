"""Checkpoints of a training run and exact resume: everything a killed run needs to go on as if it never stopped."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import torch

from uav_torchrl.algos import check_same_config, load_checkpoint, save_checkpoint
from uav_torchrl.algos.checkpoint import CHECKPOINT_FORMAT, buffer_state, load_buffer_state, refuse_policy_only
from uav_torchrl.predict import AccelerationDataset

if TYPE_CHECKING:
    from uav_torchrl.training.run import Run


def restore(run: Run, path: str) -> dict[str, Any]:
    """Load a checkpoint into ``run`` (networks, targets, optimisers, buffers, noise, GP, logs, counters);
    returns it: the global RNG and the GP data are set after the collector exists (:func:`train`)."""
    state = load_checkpoint(path, str(run.algo.name))
    refuse_policy_only(state, path, "resume", "replay buffer, optimisers or critic to resume from")
    check_same_config(state, run.config, path)
    try:
        run.loss.load_state_dict(state["loss"])
        run.opt_actor.load_state_dict(state["opt_actor"])
        run.opt_critic.load_state_dict(state["opt_critic"])
        load_buffer_state(run.buffer, state["buffer"])
        if run.demos is not None:
            load_buffer_state(run.demos, state["demos"])
        run.explore[1].load_state_dict(state["noise"])
        if run.fill is not None:
            run.fill.predictor.load_state_dict(state["predictor"])
            state["gp_dataset"] = AccelerationDataset.from_state_dict(state["gp_data"])
    except (RuntimeError, KeyError, ValueError, TypeError) as err:
        raise ValueError(f"resume={path!r}: checkpoint does not fit this config ({err})") from err
    run.rows, run.evals = list(state["rows"]), list(state["evals"])
    run.frames, run.updates = int(state["frames"]), state["updates"]
    if len(run.rows) > int(run.cfg.episodes):
        raise ValueError(f"episodes={run.cfg.episodes}: the checkpoint {path!r} already holds {len(run.rows)} episodes")
    # the env generator as it was before the reset that drew the worlds in play at the checkpoint: the collector's
    # first reset draws them again; the saved episodes in progress then replace them (a checkpoint without them:
    # those episodes restart)
    run.env.base_env._generator.set_state(state.get("env_rng_before_reset", state["env_rng"]))
    run.update_carry = float(state.get("update_carry", 0.0))
    clock = state.get("clock")
    if clock is not None:
        run.clock = {k: float(clock[k]) for k in run.clock}
        run.wall_before, run.policy_before = float(clock["wall_s"]), float(clock["policy_s"])
        run.timed_from_episode = int(clock.get("timed_from_episode", 1))
    else:  # written before timing was checkpointed: timing.json covers only the episodes run from here
        run.timed_from_episode = len(run.rows) + 1
    return state


def collection_state(run: Run) -> dict[str, Any]:
    """What the episodes in progress need to go on exactly after a resume (written between collection batches):
    the collector's carried observation, every world's state and the env's generators, the GP fill's episodes,
    the per-world reward and tracking sums, and the update diagnostics not yet logged."""
    fill = run.fill
    return {
        "carrier": run.collector._carrier.clone(),  # TorchRL keeps the next step's input here between batches
        "env": run.env.base_env.world_state(),
        "fill": fill.episode_state() if fill is not None else None,
        "ret": run.ret.clone(),
        "track": run.track.clone(),
        "losses": dict(run.losses),
        "diag_sum": dict(run.diag_sum),
        "diag_n": run.diag_n,
    }


def load_collection_state(run: Run, state: dict[str, Any]) -> None:
    """Put :func:`collection_state` back into a freshly built run whose collector has made its first reset."""
    device = run.ret.device
    run.collector._carrier = state["carrier"].to(device)
    run.env.base_env.load_world_state(state["env"])
    if run.fill is not None:
        run.fill.load_episode_state(state["fill"])
    run.ret, run.track = state["ret"].to(device), state["track"].to(device)
    run.losses, run.diag_sum, run.diag_n = dict(state["losses"]), dict(state["diag_sum"]), int(state["diag_n"])


def save_run(run: Run) -> None:
    """``checkpoint.pt``: everything :func:`restore` reads, written atomically between collection batches."""
    fill, env = run.fill, run.env
    save_checkpoint(
        run.out / "checkpoint.pt",
        {
            "format": CHECKPOINT_FORMAT,
            "algo": str(run.algo.name),
            "config": run.config,
            "rows": run.rows,
            "evals": run.evals,
            "frames": run.frames,
            "updates": run.updates,
            "actor": run.actor.state_dict(),
            "loss": run.loss.state_dict(),
            "opt_actor": run.opt_actor.state_dict(),
            "opt_critic": run.opt_critic.state_dict(),
            "buffer": buffer_state(run.buffer),
            "demos": buffer_state(run.demos) if run.demos is not None else None,
            "noise": run.explore[1].state_dict(),
            "predictor": fill.predictor.state_dict() if fill is not None else None,
            "gp_data": fill.dataset.state_dict() if fill is not None else None,
            "gp_since_fit": fill._since_fit if fill is not None else 0,
            "rng": torch.get_rng_state(),
            "cuda_rng": torch.cuda.get_rng_state_all() if torch.cuda.is_available() else None,
            "collection": collection_state(run),
            "env_rng": env.base_env._generator.get_state(),
            "env_rng_before_reset": env.base_env.rng_before_reset,
            "update_carry": run.update_carry,
            "clock": {
                **run.clock,
                "wall_s": run.wall(),
                "policy_s": run.policy_clock.seconds,
                "timed_from_episode": run.timed_from_episode,
            },
        },
    )


def resume_collection(run: Run, state: dict[str, Any]) -> None:
    """The rest of :func:`restore`, once the collector exists (its construction resets the env, committing empty
    GP episodes, and probes the policy, drawing exploration noise): the RNG streams, the GP data and the episodes
    in progress (a checkpoint without them: those episodes restart in the worlds the collector drew)."""
    torch.set_rng_state(state["rng"])
    if state.get("cuda_rng") is not None and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda_rng"])
    if run.fill is not None:
        run.fill.dataset, run.fill._since_fit = state["gp_dataset"], int(state["gp_since_fit"])
    if state.get("collection") is not None:
        load_collection_state(run, state["collection"])
