"""The plain on-disk rollout format: one `.npz` file per episode with named arrays.

Any simulator or robot can produce it; `scout-convert` turns a folder of such files into a LeRobotDataset
(and the generator writes through the same code). Arrays, T = attempts in the episode (>= 2), N points,
A action dims (3 or 6), all following docs/interaction_contract.md:

| key | dtype | shape | meaning |
|---|---|---|---|
| `environment_state` | float32 | (T, 2, N, 3) | [current scene; outcome of the previous attempt (zeros at t=0)] |
| `state` | float32 | (T, A+1) | [previous executed action; outcome flag (0 at t=0, else 1)] |
| `action` | float32 | (T, A) | the expert action for the current scene (training label) |
| `reward` | float32 | (T,) | reward of the attempt taken from this frame |
| `success` | bool | (T,) | whether the attempt taken from this frame succeeded |
| `hidden_param` | float32 | (T,) | the hidden physical value (constant within an episode) |
| `task` | str (0-d) | () | the task string |
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ARRAY_KEYS = ("environment_state", "state", "action", "reward", "success", "hidden_param")


class RolloutFormatError(ValueError):
    """A recording that does not follow the rollout format; the message names file, episode and key."""


@dataclass
class Episode:
    environment_state: np.ndarray
    state: np.ndarray
    action: np.ndarray
    reward: np.ndarray
    success: np.ndarray
    hidden_param: np.ndarray
    task: str

    @property
    def length(self) -> int:
        return int(self.action.shape[0])

    def save_npz(self, path: Path) -> None:
        np.savez(path, task=np.array(self.task), **{k: getattr(self, k) for k in ARRAY_KEYS})


def validate_episode(episode: Episode, where: str) -> None:
    """Raise `RolloutFormatError` naming `where` (file / episode) and the key at fault."""

    def fail(key: str, problem: str) -> None:
        raise RolloutFormatError(f"{where}: key '{key}': {problem}")

    expected_dtypes = {"environment_state": np.float32, "state": np.float32, "action": np.float32,
                       "reward": np.float32, "success": np.bool_, "hidden_param": np.float32}
    for key, dtype in expected_dtypes.items():
        value = getattr(episode, key)
        if not isinstance(value, np.ndarray):
            fail(key, f"expected a numpy array, got {type(value).__name__}")
        if value.dtype != dtype:
            fail(key, f"dtype must be {np.dtype(dtype).name}, got {value.dtype}")
        if value.dtype != np.bool_ and not np.isfinite(value).all():
            fail(key, f"contains {(~np.isfinite(value)).sum()} NaN or inf values")
    length = episode.action.shape[0] if episode.action.ndim >= 1 else 0
    if length < 2:
        fail("action", f"an episode needs at least 2 attempts (frames), got {length}")
    env = episode.environment_state
    if env.ndim != 4 or env.shape[0] != length or env.shape[1] != 2 or env.shape[3] != 3:
        fail("environment_state", f"shape must be (T={length}, 2, N, 3), got {env.shape}")
    if episode.action.ndim != 2 or episode.action.shape[1] not in (3, 6):
        fail("action", f"shape must be (T, 3) or (T, 6), got {episode.action.shape}")
    action_dim = episode.action.shape[1]
    if episode.state.shape != (length, action_dim + 1):
        fail("state", f"shape must be (T={length}, A+1={action_dim + 1}), got {episode.state.shape}")
    for key in ("reward", "success", "hidden_param"):
        if getattr(episode, key).shape != (length,):
            fail(key, f"shape must be (T={length},), got {getattr(episode, key).shape}")
    flags = episode.state[:, action_dim]
    if flags[0] != 0.0 or not np.all(flags[1:] == 1.0):
        fail("state", "the outcome flag (last column) must be 0 at the first frame and 1 after it")
    if np.any(env[0, 1] != 0.0):
        fail("environment_state", "the outcome slot [0, 1] must be zeros before the first attempt")
    if not isinstance(episode.task, str) or not episode.task:
        fail("task", "must be a non-empty string")


def _read_key(data: np.lib.npyio.NpzFile, key: str, path: Path) -> np.ndarray:
    """One array of an open npz; an unreadable one (e.g. a pickled object array) is reported with its key."""
    try:
        return data[key]
    except (OSError, ValueError, zipfile.BadZipFile) as error:
        raise RolloutFormatError(f"{path}: key '{key}': not a readable array ({error})") from error


def load_npz(path: Path) -> Episode:
    """Read and validate one episode file."""
    path = Path(path)
    if not zipfile.is_zipfile(path):  # np.load would read a .npy or try to unpickle anything else
        raise RolloutFormatError(f"{path}: not an .npz episode (not a zip archive of named arrays)")
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = [k for k in (*ARRAY_KEYS, "task") if k not in data.files]
            if missing:
                raise RolloutFormatError(f"{path}: episode is missing key(s) {missing}")
            arrays = {k: _read_key(data, k, path) for k in ARRAY_KEYS}
            task = _read_key(data, "task", path)
    except (OSError, ValueError, zipfile.BadZipFile) as error:
        if isinstance(error, RolloutFormatError):
            raise
        raise RolloutFormatError(f"{path}: not a readable .npz episode ({error})") from error
    if task.dtype.kind != "U" or task.ndim != 0:
        raise RolloutFormatError(f"{path}: key 'task': must be a 0-d string array, got dtype {task.dtype}")
    episode = Episode(task=str(task), **arrays)
    validate_episode(episode, str(path))
    return episode
