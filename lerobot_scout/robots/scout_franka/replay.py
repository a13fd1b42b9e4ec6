"""Recordings of real (or simulated) attempts and the `replay` backend that serves them.

A recording (written by `scout-record`) is a folder:

    recording.json                    task, action_dim, num_points, the backend that made it, fps
    episodes/episode_000000.npz       one instance per file, in the rollout format (lerobot_scout.converters):
                                      `action` is the action *executed* at each frame
    final/episode_000000.npz          `environment_state` (2, N, 3) and `state` (A + 1,): the observation after
                                      the episode's last attempt, which the rollout format has no frame for

`scout-convert --input REC/episodes --root DATA` turns it into a LeRobotDataset. Frame t+1 of an episode holds the
outcome of attempt t (interaction contract), the final observation that of the last attempt, so every recorded
attempt can be served with its outcome.

Modes: `recorded` serves attempt t at the t-th call whatever is commanded and logs the distance between the
commanded and the recorded action (a pipeline and latency check); `nearest` serves the episode's recorded attempt
whose point (first three action values) is nearest to the commanded one, and refuses beyond `nearest_tolerance_m`.
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lerobot_scout.converters.rollout_format import Episode, RolloutFormatError, load_npz
from lerobot_scout.robots.scout_franka.backend import AttemptBackend, AttemptResult
from lerobot_scout.robots.scout_franka.config_scout_franka import ScoutFrankaConfig
from lerobot_scout.robots.scout_franka.primitives import Step

logger = logging.getLogger(__name__)

RECORDING_FORMAT = "scout_franka_recording/v1"
METADATA_FILE = "recording.json"


class OutOfToleranceError(ValueError):
    """`nearest` mode: no recorded attempt is within `nearest_tolerance_m` of the command."""


@dataclass
class RecordedEpisode:
    episode: Episode
    final_environment_state: np.ndarray  # (2, N, 3)
    final_state: np.ndarray  # (A + 1,)

    def observation_after(self, attempt: int) -> tuple[np.ndarray, np.ndarray]:
        """(environment_state, state) observed after recorded attempt `attempt`."""
        if attempt + 1 < self.episode.length:
            return self.episode.environment_state[attempt + 1], self.episode.state[attempt + 1]
        return self.final_environment_state, self.final_state


def episode_name(index: int) -> str:
    return f"episode_{index:06d}.npz"


def save_recorded_episode(root: Path, index: int, episode: Episode, final_environment_state: np.ndarray,
                          final_state: np.ndarray) -> None:
    """Write one episode and its final observation into the recording folder `root`."""
    (root / "episodes").mkdir(parents=True, exist_ok=True)
    (root / "final").mkdir(parents=True, exist_ok=True)
    episode.save_npz(root / "episodes" / episode_name(index))
    np.savez(root / "final" / episode_name(index), environment_state=final_environment_state.astype(np.float32),
             state=final_state.astype(np.float32))


def write_metadata(root: Path, task: str, action_dim: int, num_points: int, backend: str, fps: int,
                   num_episodes: int) -> None:
    (root / METADATA_FILE).write_text(json.dumps({
        "format": RECORDING_FORMAT, "task": task, "action_dim": action_dim, "num_points": num_points,
        "backend": backend, "fps": fps, "num_episodes": num_episodes}, indent=2) + "\n")


def load_recording(root: Path) -> tuple[dict, list[RecordedEpisode]]:
    """Read and validate a recording folder; errors name the file and the key."""
    root = Path(root)
    metadata_path = root / METADATA_FILE
    if not metadata_path.is_file():
        raise FileNotFoundError(f"robot config 'recording_dir': {root} is not a scout_franka recording "
                                f"(no {METADATA_FILE})")
    metadata = json.loads(metadata_path.read_text())
    if metadata.get("format") != RECORDING_FORMAT:
        raise RolloutFormatError(f"{metadata_path}: key 'format': expected {RECORDING_FORMAT!r}, "
                                 f"got {metadata.get('format')!r}")
    episodes = []
    for path in sorted((root / "episodes").glob("*.npz")):
        episode = load_npz(path)
        final_path = root / "final" / path.name
        if not final_path.is_file():
            raise RolloutFormatError(f"{final_path}: missing (the observation after the last attempt of {path})")
        with np.load(final_path, allow_pickle=False) as final:
            environment_state, state = final["environment_state"], final["state"]
        if environment_state.shape != episode.environment_state.shape[1:] or state.shape != episode.state.shape[1:]:
            raise RolloutFormatError(f"{final_path}: keys 'environment_state'/'state': shapes "
                                     f"{environment_state.shape}/{state.shape} do not match the episode's frames")
        episodes.append(RecordedEpisode(episode, environment_state, state))
    if len(episodes) != metadata.get("num_episodes"):
        raise RolloutFormatError(f"{metadata_path}: key 'num_episodes' says {metadata.get('num_episodes')}, "
                                 f"found {len(episodes)} episode files in {root / 'episodes'}")
    return metadata, episodes


class ReplayBackend(AttemptBackend):
    fixed_point_order = True

    def __init__(self, config: ScoutFrankaConfig) -> None:
        self.config = config
        self.episodes: list[RecordedEpisode] = []
        self.commanded_distances_m: list[float] = []  # every attempt's |command - served| (position part)
        self._current: RecordedEpisode | None = None
        self._attempt = 0
        self._connected = False

    @property
    def is_connected(self) -> bool:
        return self._connected

    def connect(self) -> None:
        if self.config.recording_dir is None:
            raise ValueError("robot config 'recording_dir': the replay backend needs a recording folder "
                             "(made by scout-record), got None")
        metadata, self.episodes = load_recording(Path(self.config.recording_dir))
        if metadata["task"] != self.config.task:
            raise ValueError(f"robot config 'task': {self.config.task!r}, but {self.config.recording_dir} records "
                             f"task {metadata['task']!r}")
        if metadata["num_points"] < self.config.num_points:
            raise ValueError(f"robot config 'num_points': {self.config.num_points} is more than the "
                             f"{metadata['num_points']} points per cloud of {self.config.recording_dir}")
        self._connected = True

    def disconnect(self) -> None:
        self._connected = False
        self._current = None

    @property
    def num_episodes(self) -> int:
        return len(self.episodes)

    @property
    def attempts_left(self) -> int | None:
        if self.config.replay_mode == "nearest" or self._current is None:
            return None
        return self._current.episode.length - self._attempt

    def start_episode(self, episode_index: int | None, hidden_param: float | None) -> tuple[np.ndarray, float]:
        self.require_connected()
        if episode_index is None or not 0 <= episode_index < len(self.episodes):
            raise IndexError(f"episode_index must be in [0, {len(self.episodes)}) for {self.config.recording_dir}, "
                             f"got {episode_index}")
        self._current = self.episodes[episode_index]
        self._attempt = 0
        episode = self._current.episode
        return episode.environment_state[0, 0], float(episode.hidden_param[0])

    def attempt(self, action: np.ndarray, plan: list[Step]) -> AttemptResult:
        self.require_connected()
        if self._current is None:
            raise RuntimeError("start_episode() before attempt()")
        episode = self._current.episode
        recorded_points = episode.action[:, :3]
        distances = np.linalg.norm(recorded_points - np.asarray(action)[:3], axis=1)
        if self.config.replay_mode == "recorded":
            if self._attempt >= episode.length:
                raise IndexError(f"the recorded episode has only {episode.length} attempts")
            served = self._attempt
        else:
            served = int(np.argmin(distances))
            if distances[served] > self.config.nearest_tolerance_m:
                raise OutOfToleranceError(
                    f"nearest replay: the recorded attempt nearest to the commanded point "
                    f"{np.round(action[:3], 4).tolist()} is {distances[served]:.4f} m away, more than "
                    f"nearest_tolerance_m={self.config.nearest_tolerance_m} m")
        self._attempt += 1
        distance = float(distances[served])
        self.commanded_distances_m.append(distance)
        logger.info("replay (%s): served recorded attempt %d, %.4f m from the command", self.config.replay_mode,
                    served, distance)
        environment_state, _ = self._current.observation_after(served)
        return AttemptResult(executed_action=episode.action[served].copy(), outcome=environment_state[1],
                             scene=environment_state[0], is_success=bool(episode.success[served]),
                             hidden_param=float(episode.hidden_param[served]),
                             details={"served_attempt": served, "commanded_distance_m": distance})
