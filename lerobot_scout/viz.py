"""`scout-viz`: one SCOUT episode in rerun, on an attempt timeline (the clouds that `lerobot-dataset-viz` drops).

Sources: an episode of a LeRobotDataset written by `scout-generate` / `scout-convert` (`--root`), or a recorded
rollout in the rollout format (`--npz`, e.g. what `scout-analyze` writes for every evaluation episode, which also
carries the policy's mixture and the executed actions).

At attempt t the recording holds:
- `world/scene`: the scene cloud the attempt starts from (`environment_state[t, 0]`);
- `world/outcome`: the cloud after the attempt (the next frame's outcome; for the door, scene + flow);
- `world/action/executed`: the executed action as a marker (plus an arrow along its direction for the door),
  green when the attempt succeeded, red otherwise; `world/action/expert`: the expert label `action[t]`;
- `world/policy/means` (rollouts from `scout-analyze` only): the mixture means, sized and coloured by weight;
- scalars `attempt/success`, `attempt/reward`, `episode/hidden_param`.
A dataset does not store the last attempt's executed action or outcome (there is no next frame), so the last
attempt shows scene, expert label and scalars only.

Usage: scout-viz --root DATASET --episode 0 [--save FILE.rrd]      scout-viz --npz EPISODE.npz [--save FILE.rrd]
Without `--save` a rerun viewer is spawned (needs a display); `--save` writes a file for `rerun FILE.rrd`.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lerobot_scout.converters.rollout_format import Episode, RolloutFormatError, load_npz

SCENE_COLOR = (90, 140, 220)
OUTCOME_COLOR = (245, 160, 40)
SUCCESS_COLOR = (40, 200, 80)
FAILURE_COLOR = (230, 50, 50)
EXPERT_COLOR = (250, 250, 250)
POINT_RADIUS_M = 0.003
MARKER_RADIUS_M = 0.015
ARROW_LENGTH_M = 0.12
POSITION_DIMS = 3
# Extra arrays a recorded rollout may carry next to the rollout format's (written by scout-analyze).
ROLLOUT_EXTRAS = ("executed_action", "mixture_means", "mixture_log_weights")


class VizInputError(ValueError):
    """A dataset folder, episode index or file that cannot be shown; the message names it."""


@dataclass
class RecordedEpisode:
    """An episode in the rollout format plus what a recorded rollout adds (absent for dataset episodes)."""

    episode: Episode
    extras: dict[str, np.ndarray] = field(default_factory=dict)

    def executed_action(self, t: int) -> np.ndarray | None:
        """The action executed at attempt t: recorded, or from the next frame's `observation.state`."""
        if "executed_action" in self.extras:
            return self.extras["executed_action"][t]
        a = self.episode.action.shape[1]
        return self.episode.state[t + 1, :a] if t + 1 < self.episode.length else None

    def outcome_cloud(self, t: int) -> np.ndarray | None:
        """The post-attempt cloud of attempt t (for a flow outcome, the scene moved by the flow)."""
        if t + 1 >= self.episode.length:
            return None
        outcome = self.episode.environment_state[t + 1, 1]
        is_flow = self.episode.action.shape[1] == 2 * POSITION_DIMS  # the door, the only task with a flow outcome
        return self.episode.environment_state[t, 0] + outcome if is_flow else outcome


def load_dataset_episode(root: Path, episode_index: int, repo_id: str | None = None) -> RecordedEpisode:
    """Episode `episode_index` of the LeRobotDataset at `root`, as rollout-format arrays."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    root = Path(root)
    if not (root / "meta" / "info.json").is_file():
        raise VizInputError(f"--root {root}: not a LeRobotDataset folder (no meta/info.json)")
    dataset = LeRobotDataset(repo_id or f"local/{root.name}", root=root)
    if not 0 <= episode_index < dataset.num_episodes:
        raise VizInputError(f"--episode must be in 0..{dataset.num_episodes - 1} for {root}, got {episode_index}")
    meta = dataset.meta.episodes[episode_index]
    frames = [dataset[i] for i in range(meta["dataset_from_index"], meta["dataset_to_index"])]
    stack = lambda key: np.stack([frame[key].numpy() for frame in frames])  # noqa: E731
    episode = Episode(
        environment_state=stack("observation.environment_state"), state=stack("observation.state"),
        action=stack("action"), reward=stack("next.reward").reshape(-1), success=stack("next.success").reshape(-1),
        hidden_param=stack("hidden_param").reshape(-1), task=str(frames[0]["task"]),
    )
    return RecordedEpisode(episode)


def load_recorded_rollout(path: Path) -> RecordedEpisode:
    """A rollout-format `.npz` (validated) and the extra arrays a recorded rollout may carry."""
    episode = load_npz(path)
    with np.load(path, allow_pickle=False) as data:
        extras = {key: data[key] for key in ROLLOUT_EXTRAS if key in data.files}
    for key, value in extras.items():
        if value.shape[0] != episode.length:
            raise VizInputError(f"{path}: key '{key}': expected {episode.length} rows (one per attempt), "
                                f"got shape {value.shape}")
    return RecordedEpisode(episode, extras)


def _log_action(recording, path: str, action: np.ndarray, color: tuple[int, int, int], radius_m: float) -> None:
    import rerun as rr

    recording.log(f"{path}/point", rr.Points3D(action[None, :POSITION_DIMS], colors=[color], radii=radius_m))
    if action.shape[0] > POSITION_DIMS:
        recording.log(f"{path}/direction", rr.Arrows3D(origins=action[None, :POSITION_DIMS],
                                                       vectors=ARROW_LENGTH_M * action[None, POSITION_DIMS:],
                                                       colors=[color]))


def log_episode(recording, recorded: RecordedEpisode) -> None:
    """Log every attempt of `recorded` into a rerun recording stream on the `attempt` timeline."""
    import rerun as rr

    episode = recorded.episode
    recording.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    recording.log("episode/task", rr.TextDocument(episode.task), static=True)
    for t in range(episode.length):
        recording.set_time("attempt", sequence=t)
        success = bool(episode.success[t])
        recording.log("world/scene", rr.Points3D(episode.environment_state[t, 0], colors=[SCENE_COLOR],
                                                 radii=POINT_RADIUS_M))
        outcome = recorded.outcome_cloud(t)
        if outcome is not None:
            recording.log("world/outcome", rr.Points3D(outcome, colors=[OUTCOME_COLOR], radii=POINT_RADIUS_M))
        executed = recorded.executed_action(t)
        if executed is not None:
            _log_action(recording, "world/action/executed", executed, SUCCESS_COLOR if success else FAILURE_COLOR,
                        MARKER_RADIUS_M)
        _log_action(recording, "world/action/expert", episode.action[t], EXPERT_COLOR, MARKER_RADIUS_M / 2)
        if "mixture_means" in recorded.extras:
            weights = np.exp(recorded.extras["mixture_log_weights"][t])
            relative = weights / max(float(weights.max()), 1e-12)
            colors = np.stack([255 * relative, 80 * np.ones_like(relative), 255 * (1 - relative)], -1).astype(np.uint8)
            recording.log("world/policy/means", rr.Points3D(recorded.extras["mixture_means"][t][:, :POSITION_DIMS],
                                                            colors=colors, radii=0.002 + 0.01 * relative))
        recording.log("attempt/success", rr.Scalars(float(success)))
        recording.log("attempt/reward", rr.Scalars(float(episode.reward[t])))
        recording.log("episode/hidden_param", rr.Scalars(float(episode.hidden_param[t])))


def _parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="scout-viz", description="Show a SCOUT episode (clouds, actions, "
                                     "outcomes, success) in rerun on an attempt timeline.")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--root", type=Path, help="a LeRobotDataset folder written by scout-generate/scout-convert")
    source.add_argument("--npz", type=Path, help="a rollout-format episode file (e.g. from scout-analyze)")
    parser.add_argument("--episode", type=int, default=0, help="episode index in --root")
    parser.add_argument("--repo-id", default=None, help="the dataset's repo id (default: local/<root name>)")
    parser.add_argument("--save", type=Path, default=None, help="write FILE.rrd instead of spawning a viewer")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> None:
    """`scout-viz`; user errors are one line on stderr and exit status 2."""
    args = _parse_args(argv)
    try:
        if args.save is not None and args.save.suffix != ".rrd":
            raise VizInputError(f"--save must name a .rrd file, got {args.save}")
        if args.npz is not None:
            if not args.npz.is_file():
                raise VizInputError(f"--npz {args.npz} does not exist")
            recorded = load_recorded_rollout(args.npz)
            name = args.npz.stem
        else:
            recorded = load_dataset_episode(args.root, args.episode, args.repo_id)
            name = f"{args.root.name}_episode_{args.episode}"
    except (VizInputError, RolloutFormatError) as error:
        print(f"scout-viz: error: {error}", file=sys.stderr)
        raise SystemExit(2) from None
    import rerun as rr

    recording = rr.RecordingStream("scout-viz", recording_id=name)
    if args.save is not None:
        args.save.parent.mkdir(parents=True, exist_ok=True)
        recording.save(args.save)
    else:
        recording.spawn()
    log_episode(recording, recorded)
    recording.flush()
    recording.disconnect()
    if args.save is not None:
        print(f"wrote {recorded.episode.length} attempts of {name} to {args.save}; view with: rerun {args.save}")
