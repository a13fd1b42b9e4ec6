"""Episodes in the rollout format -> a LeRobotDataset (v3.0) on disk, written aside and moved into place.

The dataset is built in a hidden sibling folder and renamed to `root` only after `finalize()`, so an error or
an interrupted run never leaves a folder at `root` that looks complete.
"""

from __future__ import annotations

import logging
import os
import shutil
from collections.abc import Iterable
from pathlib import Path

import numpy as np
from tqdm import tqdm

from lerobot_scout.converters.rollout_format import Episode, validate_episode

logger = logging.getLogger(__name__)

DEFAULT_FPS = 4  # one frame per attempt; only the spacing of delta_timestamps depends on it


def dataset_features(num_points: int, action_dim: int) -> dict[str, dict]:
    """LeRobot features of the contract (shapes as tuples: `add_frame` compares them with tuples)."""
    position = ["x", "y", "z"]
    names = position + (["dx", "dy", "dz"] if action_dim == 6 else [])
    return {
        "observation.environment_state": {"dtype": "float32", "shape": (2, num_points, 3),
                                          "names": ["cloud", "point", "xyz"]},
        "observation.state": {"dtype": "float32", "shape": (action_dim + 1,),
                              "names": [f"previous_{n}" for n in names] + ["has_outcome"]},
        "action": {"dtype": "float32", "shape": (action_dim,), "names": names},
        "next.reward": {"dtype": "float32", "shape": (1,), "names": None},
        "next.done": {"dtype": "bool", "shape": (1,), "names": None},
        "next.success": {"dtype": "bool", "shape": (1,), "names": None},
        "hidden_param": {"dtype": "float32", "shape": (1,), "names": None},
    }


def staging_dir(root: Path) -> Path:
    """Where a dataset for `root` is built before it is moved into place."""
    return root.parent / f".{root.name}.partial-{os.getpid()}"


def _close_writers(dataset) -> None:
    """Close the parquet writers of an abandoned dataset before its folder is deleted: LeRobot's `__del__`
    would otherwise flush buffered episode metadata later and re-create the deleted folder."""
    try:
        dataset.finalize()
    except Exception:  # noqa: BLE001 (half-written data of a run that already failed; the folder goes anyway)
        logger.debug("closing the writers of an abandoned dataset failed", exc_info=True)


def write_dataset(episodes: Iterable[Episode], root: Path, repo_id: str, num_points: int, action_dim: int,
                  fps: int = DEFAULT_FPS, robot_type: str = "scout_sim", total: int | None = None,
                  progress: bool = True) -> Path:
    """Validate and write every episode; returns `root`. Nothing is left at `root` (or aside) on error."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    root = Path(root)
    if root.exists():
        raise FileExistsError(f"dataset root {root} already exists; choose a new folder")
    root.parent.mkdir(parents=True, exist_ok=True)
    staging = staging_dir(root)
    shutil.rmtree(staging, ignore_errors=True)
    dataset = None
    try:
        dataset = LeRobotDataset.create(repo_id=repo_id, fps=fps, features=dataset_features(num_points, action_dim),
                                        root=staging, robot_type=robot_type, use_videos=False)
        written = 0
        for index, episode in enumerate(tqdm(episodes, total=total, desc="episodes", disable=not progress)):
            validate_episode(episode, f"episode {index}")
            if episode.environment_state.shape[2] != num_points or episode.action.shape[1] != action_dim:
                raise ValueError(f"episode {index}: key 'environment_state'/'action': expected N={num_points}, "
                                 f"A={action_dim}, got shapes {episode.environment_state.shape}, {episode.action.shape}")
            for t in range(episode.length):
                dataset.add_frame({
                    "observation.environment_state": episode.environment_state[t],
                    "observation.state": episode.state[t],
                    "action": episode.action[t],
                    "next.reward": episode.reward[t : t + 1],
                    "next.done": np.array([t == episode.length - 1]),
                    "next.success": episode.success[t : t + 1],
                    "hidden_param": episode.hidden_param[t : t + 1],
                    "task": episode.task,
                })
            dataset.save_episode()
            written += 1
        if written == 0:
            raise ValueError("no episodes to write")
        dataset.finalize()
        staging.rename(root)
    except BaseException:
        if dataset is not None:
            _close_writers(dataset)
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return root
