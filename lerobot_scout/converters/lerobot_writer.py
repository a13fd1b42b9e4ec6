"""Episodes in the rollout format -> a LeRobotDataset (v3.0) on disk, written aside and moved into place.

The dataset is built in a hidden sibling folder and renamed to `root` only after `finalize()`, so an error or
an interrupted run never leaves a folder at `root` that looks complete.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
from collections.abc import Iterable
from pathlib import Path

import numpy as np
from tqdm import tqdm

from lerobot_scout.core.model import OUTCOME_TYPES
from lerobot_scout.converters.rollout_format import Episode, InputError, RolloutFormatError, validate_episode

logger = logging.getLogger(__name__)

DEFAULT_FPS = 4  # one frame per attempt; only the spacing of delta_timestamps depends on it
# LeRobot matches delta timestamps to frames within tolerance_s=1e-4 s, so frames must be well over 2e-4 s apart.
MAX_FPS = 1000
_STAGING_MARK = ".partial-"


def validate_fps(fps: object) -> int:
    """`fps` as an int in [1, MAX_FPS]; 0 would divide by zero and a negative rate would make LeRobot's history
    windows read future frames."""
    if isinstance(fps, bool) or not isinstance(fps, (int, np.integer)) or not 1 <= fps <= MAX_FPS:
        raise InputError(f"'fps' must be an integer from 1 to {MAX_FPS} (frames, i.e. attempts, per second), "
                         f"got {fps!r}")
    return int(fps)


def check_new_root(root: Path) -> Path:
    """`root` as a Path where a new dataset can be created: nothing there (not even a dangling symlink), and its
    parent, if it exists, a folder."""
    root = Path(root)
    if root.is_symlink() and not root.exists():
        raise InputError(f"dataset root {root} is a dangling symlink (to {os.readlink(root)}); choose a new folder")
    if root.exists():
        raise InputError(f"dataset root {root} already exists; choose a new folder")
    parent = next((p for p in root.parents if p.exists()), None)
    if parent is not None and not parent.is_dir():
        raise InputError(f"dataset root {root}: {parent} is not a folder")
    return root


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def remove_stale_staging(root: Path) -> list[Path]:
    """Delete the staging folders of `root` left by dead processes (SIGKILL, OOM kill, power loss); a live
    process's staging folder is kept. Returns what was removed."""
    removed = []
    if not root.parent.is_dir():
        return removed
    prefix = f".{root.name}{_STAGING_MARK}"
    for path in root.parent.iterdir():
        pid = path.name[len(prefix):]
        if path.name.startswith(prefix) and pid.isdigit() and int(pid) != os.getpid() and not _pid_alive(int(pid)):
            shutil.rmtree(path, ignore_errors=True)
            removed.append(path)
            logger.warning("removed %s, the staging folder of a run (pid %s) that did not finish", path, pid)
    return removed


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
    return root.parent / f".{root.name}{_STAGING_MARK}{os.getpid()}"


def _close_writers(dataset) -> None:
    """Close the parquet writers of an abandoned dataset before its folder is deleted: LeRobot's `__del__`
    would otherwise flush buffered episode metadata later and re-create the deleted folder."""
    try:
        dataset.finalize()
    except Exception:  # noqa: BLE001 (half-written data of a run that already failed; the folder goes anyway)
        logger.debug("closing the writers of an abandoned dataset failed", exc_info=True)


def write_dataset(episodes: Iterable[Episode], root: Path, repo_id: str, num_points: int, action_dim: int,
                  fps: int = DEFAULT_FPS, robot_type: str = "scout_sim", total: int | None = None,
                  progress: bool = True, env_id: str | None = None, outcome_type: str = "cloud",
                  extra_info: dict | None = None) -> Path:
    """Validate and write every episode; returns `root`. Nothing is left at `root` (or aside) on error.
    `env_id` (the gymnasium id the episodes came from, e.g. "lerobot_scout/PickBar-v1") is recorded as
    `meta/info.json["scout_env_id"]`, so a dataset names the task version it was simulated with.
    `outcome_type` ("cloud": `environment_state[1]` is the post-action cloud; "flow": it is the per-point flow of
    the previous scene, the door) is recorded as `meta/info.json["scout_outcome_type"]`: the policies take their
    `outcome_type` from it and refuse a contradicting one. `extra_info` adds further `scout_*` keys to
    `meta/info.json` (e.g. the generator's OOD segments)."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    if outcome_type not in OUTCOME_TYPES:
        raise InputError(f"outcome_type must be one of {OUTCOME_TYPES}, got {outcome_type!r}")
    root = check_new_root(root)
    fps = validate_fps(fps)
    root.parent.mkdir(parents=True, exist_ok=True)
    remove_stale_staging(root)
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
                raise RolloutFormatError(f"episode {index}: key 'environment_state'/'action': expected "
                                         f"N={num_points}, A={action_dim}, got shapes "
                                         f"{episode.environment_state.shape}, {episode.action.shape}")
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
            raise InputError("no episodes to write")
        dataset.finalize()
        info_path = staging / "meta" / "info.json"
        info = json.loads(info_path.read_text())
        info["scout_outcome_type"] = outcome_type
        if env_id is not None:
            info["scout_env_id"] = env_id
        info.update(extra_info or {})
        info_path.write_text(json.dumps(info, indent=4))
        staging.rename(root)
    except BaseException:
        if dataset is not None:
            _close_writers(dataset)
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return root
