"""One episode per world of a batched env under a policy, with per-episode search/track metrics."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import torch
from tensordict import TensorDictBase
from torchrl.envs import EnvBase

from uav_torchrl.envs.search_track_env import wrap_angle
from uav_torchrl.validation import integer_at_least
from uav_torchrl.viz import save_episode_picture, video

#: per-episode metrics returned by :func:`run_batch` (all [num_envs] tensors)
EPISODE_METRICS = (
    "reward",
    "length",
    "collision",
    "coverage",
    "search_success",
    "first_detection",
    "tracking_steps",
    "losses",
    "relocalised",
    "hold_rate",
    "collision_mode",
    "collision_flip",
)

#: a collision is a corner trap (``collision_flip``) when the sensed obstacle's world bearing jumped by more than
#: FLIP_RAD between consecutive steps at least FLIP_MIN times in the FLIP_WINDOW steps before it
FLIP_RAD, FLIP_WINDOW, FLIP_MIN = 0.8, 4, 2


class _FlipCounter:
    """Jumps of the sensed obstacle's world bearing (phi_o + heading) over the last FLIP_WINDOW steps, per world:
    the nearest-cell bearing of the paper flips between the two walls of a corner (docs/study.md)."""

    def __init__(self, n: int) -> None:
        self.recent = torch.zeros((n, FLIP_WINDOW), dtype=torch.bool)
        self.bearing: torch.Tensor | None = None
        self.seen = torch.zeros(n, dtype=torch.bool)

    def update(self, td: TensorDictBase) -> None:
        obs, heading = td.get("obstacle_obs", None), td.get("uav_heading", None)
        if obs is None or heading is None:  # an env without obstacle sensing: nothing flips
            return
        bearing = wrap_angle(obs[:, 1] + heading[:, 0]).cpu()
        seen = td["obstacle_visible"][:, 0].cpu()
        if self.bearing is not None:
            jump = seen & self.seen & (wrap_angle(bearing - self.bearing).abs() > FLIP_RAD)
            self.recent = torch.cat((self.recent[:, 1:], jump[:, None]), dim=1)
        self.bearing, self.seen = bearing, seen

    def trapped(self) -> torch.Tensor:
        return self.recent.sum(dim=1) >= FLIP_MIN


@torch.no_grad()
def run_batch(
    env: EnvBase,
    policy: Callable[[TensorDictBase], TensorDictBase],
    relocalise_window: int = 20,
    picture_dir: Path | None = None,
    pictures: int = 0,
    on_step: Callable[[], None] | None = None,
    video_dir: Path | None = None,
    videos: int = 0,
    video_format: str = "mp4",
) -> dict[str, torch.Tensor]:
    """Reset ``env`` and run every world until its episode ends (finished worlds are masked out).

    Metrics per world: episode ``reward``, ``length``, ``collision``, final ``coverage``,
    ``search_success`` (target seen at least once), ``first_detection`` (step of the first sighting,
    NaN if never; 0 if seen at reset), ``tracking_steps`` (steps with the target visible), ``losses``
    (visible -> not visible events) and ``relocalised`` (losses followed by a new sighting within
    ``relocalise_window`` steps; a loss too close to the episode end to tell is not counted) and
    ``hold_rate`` (the share of the steps from the first sighting to the episode end with the target in view,
    NaN if never seen): tracking steps split into how soon the target is found and how well it is kept.
    For an episode that ends in a collision: ``collision_mode``, the fill transform's mode at the colliding step
    (0 search, 1 track, 2 predict; NaN without a collision or a predictor) and ``collision_flip`` (1 for a
    corner trap: the sensed obstacle bearing flipped, :data:`FLIP_RAD`), else 0.
    Pictures of the first ``pictures`` worlds go to ``picture_dir/episode_<w>.png``, videos of the first
    ``videos`` worlds (one frame per step, from the env's state: :mod:`uav_torchrl.viz.video`) to
    ``video_dir/episode_<w>.<video_format>``.
    """
    integer_at_least("relocalise_window", relocalise_window)
    n, t_max = env.num_envs, env.config.max_steps
    td = env.reset()
    alive = torch.ones(n, dtype=torch.bool)
    filmed = range(min(videos, n)) if video_dir is not None else range(0)
    fill = _predictor_fill(env)
    frames: dict[int, list] = {w: [video.frame(env, w, fill)] for w in filmed}
    vis = td["target_visible"][:, 0].cpu()
    out = {k: torch.zeros(n) for k in EPISODE_METRICS}
    out["first_detection"] = torch.where(vis, 0.0, float("nan"))
    out["collision_mode"] = torch.full((n,), float("nan"))
    flips = _FlipCounter(n)
    since_loss = torch.full((n,), -1, dtype=torch.long)  # steps since the last open loss, -1 if none
    for _ in range(t_max):
        nxt = env.step(policy(td))["next"]
        a = alive.float()
        new_vis = nxt["target_visible"][:, 0].cpu()
        step = nxt["step_count"][:, 0].cpu().float()
        out["reward"] += a * nxt["reward"][:, 0].cpu()
        out["length"] += a
        out["tracking_steps"] += a * new_vis.float()
        first = alive & new_vis & out["first_detection"].isnan()
        out["first_detection"] = torch.where(first, step, out["first_detection"])
        lost = alive & vis & ~new_vis
        out["losses"] += lost.float()
        open_loss = since_loss >= 0
        found = alive & open_loss & new_vis & (since_loss < relocalise_window)
        out["relocalised"] += found.float()
        since_loss = torch.where(found | (open_loss & (since_loss + 1 >= relocalise_window)), -1, since_loss)
        since_loss = torch.where(since_loss >= 0, since_loss + 1, since_loss)
        since_loss = torch.where(lost, 0, since_loss)
        crashed = alive & nxt["terminated"][:, 0].cpu()
        out["collision"] = torch.where(alive, crashed.float(), out["collision"])
        flips.update(td)  # td: the state the colliding action was taken in
        if crashed.any():
            mode = td.get("mode", None)
            if mode is not None:
                out["collision_mode"] = torch.where(crashed, mode[:, 0].cpu().float(), out["collision_mode"])
            out["collision_flip"] = torch.where(crashed, flips.trapped().float(), out["collision_flip"])
        out["coverage"] = torch.where(alive, nxt["coverage"][:, 0].cpu(), out["coverage"])
        done = nxt["done"][:, 0].cpu()
        if picture_dir is not None:
            for w in range(min(pictures, n)):
                if bool(alive[w] & done[w]):
                    save_episode_picture(env, Path(picture_dir) / f"episode_{w}.png", w)
        for w in filmed:
            if bool(alive[w]):  # the frame after this step (the last one shows how the episode ended)
                frames[w].append(video.frame(env, w, fill))
        # losses still open when the episode ends cannot be judged: drop them from the count
        out["losses"] -= (alive & done & (since_loss >= 0)).float()
        alive &= ~done
        vis = new_vis
        td = nxt
        if on_step is not None:
            on_step()
        if not alive.any():
            break
    out["search_success"] = (~out["first_detection"].isnan()).float()
    # steps counted by tracking_steps from the first sighting on: steps f..L, or 1..L if seen at reset (f = 0)
    window = out["length"] - out["first_detection"].clamp(min=1) + 1
    out["hold_rate"] = out["tracking_steps"] / window  # NaN where never seen
    for w in filmed:
        video.write_video(frames[w], Path(video_dir) / f"episode_{w}.{video_format}")
    return out


def _predictor_fill(env: EnvBase):
    """The GP fill transform of a (transformed) env, or None: the videos show its mode and prediction."""
    from uav_torchrl.predict.fill import TargetPredictorFill

    transform = getattr(env, "transform", None)
    parts = list(transform) if hasattr(transform, "__iter__") else [transform]
    return next((t for t in parts if isinstance(t, TargetPredictorFill)), None)
