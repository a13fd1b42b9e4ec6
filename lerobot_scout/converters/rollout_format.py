"""The plain on-disk rollout format: one `.npz` file per episode with named arrays.

Any simulator or robot can produce it; `scout-convert` turns a folder of such files into a LeRobotDataset
(and the generator writes through the same code). Arrays, T = attempts in the episode, N points,
A action dims (3 or 6), all following docs/interaction_contract.md:

| key | dtype | shape | meaning |
|---|---|---|---|
| `environment_state` | float32 | (T, 2, N, 3) | [current scene; outcome of the previous attempt (zeros at t=0)] |
| `state` | float32 | (T, A+1) | [previous executed action (zeros at t=0); outcome flag (0 at t=0, else 1)] |
| `action` | float32 | (T, A) | the expert action for the current scene (training label) |
| `reward` | float32 | (T,) | reward of the attempt taken from this frame: 0 if it succeeded, else -1 |
| `success` | bool | (T,) | whether the attempt taken from this frame succeeded |
| `hidden_param` | float32 | (T,) | the hidden physical value (constant within an episode) |
| `task` | str (0-d) | () | the task string (non-empty) |

Rules, each refused with a `RolloutFormatError` naming the file (or episode), the key and, where it applies,
the frame: exactly these dtypes and shapes; 2 <= T <= `MAX_ATTEMPTS`; 1 <= N <= `MAX_POINTS`; every float
finite; coordinates, outcomes and actions (world frame, metres) within +-`MAX_ABS_COORDINATE_M`; the zeros
and flags at t=0 above; rewards in {0, -1} and 0 exactly where `success`; one hidden value per episode.
A file may be stored (`np.savez`) or deflate-compressed (`np.savez_compressed`); its arrays together may
hold at most `MAX_EPISODE_BYTES` once decompressed (checked from the zip directory before anything is
read), and object (pickled) arrays are never loaded.
"""
from __future__ import annotations

import lzma
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ARRAY_KEYS = ("environment_state", "state", "action", "reward", "success", "hidden_param")

# Size limits: far above any SCOUT recording (1200 points, 10-20 attempts, ~0.6 MB an episode), low enough
# that a wrong file (or a zip bomb) is refused before it fills the memory or the disk.
MAX_POINTS = 100_000  # points per cloud
MAX_ATTEMPTS = 10_000  # frames (attempts) per episode
MAX_EPISODE_BYTES = 2 * 1024**3  # all arrays of one episode file, decompressed
# Scenes, outcomes and actions are in metres in the world frame of a tabletop; a larger value is a unit mistake
# (millimetres) or garbage, and would make the policy's coordinate embedding meaningless.
MAX_ABS_COORDINATE_M = 10.0
SUCCESS_REWARD, FAILURE_REWARD = 0.0, -1.0  # `lerobot_scout.envs.base.attempt_reward`
# What cannot be decompressed: a damaged deflate/lzma stream, or a compression method zipfile does not know.
_DECOMPRESSION_ERRORS = (zlib.error, lzma.LZMAError, EOFError, NotImplementedError)


class InputError(ValueError):
    """A user input (argument, path or file) that cannot be used; the message says which and why. The CLIs
    print it as one line and exit with status 2."""


class RolloutFormatError(InputError):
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
    if length > MAX_ATTEMPTS:
        fail("action", f"{length} attempts (frames) exceed the limit of {MAX_ATTEMPTS} per episode")
    if not 1 <= env.shape[2] <= MAX_POINTS:
        fail("environment_state", f"N={env.shape[2]} points per cloud; expected 1 to {MAX_POINTS}")
    flags = episode.state[:, action_dim]
    if flags[0] != 0.0 or not np.all(flags[1:] == 1.0):
        bad = 0 if flags[0] != 0.0 else 1 + int(np.argmax(flags[1:] != 1.0))
        fail("state", f"frame {bad}: outcome flag (last column) {flags[bad]:g}; it must be 0 at the first frame "
                      "and 1 after it")
    if np.any(episode.state[0, :action_dim] != 0.0):
        fail("state", f"frame 0: previous action {episode.state[0, :action_dim].tolist()}; it must be zeros "
                      "before the first attempt")
    if np.any(env[0, 1] != 0.0):
        fail("environment_state", "the outcome slot [0, 1] must be zeros before the first attempt")
    for key, values in (("environment_state", env), ("state", episode.state[:, :action_dim]),
                        ("action", episode.action)):
        too_far = np.abs(values).reshape(length, -1).max(axis=1) > MAX_ABS_COORDINATE_M
        if too_far.any():
            frame = int(np.argmax(too_far))
            fail(key, f"frame {frame}: a value of {np.abs(values[frame]).max():g} m; coordinates and actions are "
                      f"world-frame metres within +-{MAX_ABS_COORDINATE_M:g} (millimetres by mistake?)")
    reward = episode.reward
    allowed = (reward == SUCCESS_REWARD) | (reward == FAILURE_REWARD)
    if not allowed.all():
        frame = int(np.argmax(~allowed))
        fail("reward", f"frame {frame}: {reward[frame]:g}; rewards must be {SUCCESS_REWARD:g} (the attempt "
                       f"succeeded) or {FAILURE_REWARD:g} (it failed)")
    disagree = (reward == SUCCESS_REWARD) != episode.success
    if disagree.any():
        frame = int(np.argmax(disagree))
        fail("reward", f"frame {frame}: reward {reward[frame]:g} but success={bool(episode.success[frame])}; "
                       f"the reward is {SUCCESS_REWARD:g} exactly where 'success' is True")
    changes = episode.hidden_param != episode.hidden_param[0]
    if changes.any():
        frame = int(np.argmax(changes))
        fail("hidden_param", f"frame {frame}: {episode.hidden_param[frame]:g} differs from frame 0's "
                             f"{episode.hidden_param[0]:g}; an episode has one hidden value")
    if not isinstance(episode.task, str) or not episode.task:
        fail("task", "must be a non-empty string")


def _read_key(data: np.lib.npyio.NpzFile, key: str, path: Path) -> np.ndarray:
    """One array of an open npz; an unreadable one (a pickled object array, a damaged or unsupported
    compression) is reported with its key."""
    try:
        return data[key]
    except _DECOMPRESSION_ERRORS as error:
        kind = type(error).__name__ if type(error).__module__ == "builtins" else \
            f"{type(error).__module__}.{type(error).__name__}"
        raise RolloutFormatError(f"{path}: key '{key}': cannot decompress the array ({kind}: {error}); write "
                                 "files with np.savez or np.savez_compressed") from error
    except (OSError, ValueError, zipfile.BadZipFile) as error:
        raise RolloutFormatError(f"{path}: key '{key}': not a readable array ({error})") from error


def _check_decompressed_size(data: np.lib.npyio.NpzFile, path: Path) -> None:
    """Refuse a file whose arrays would decompress to more than `MAX_EPISODE_BYTES` (the sizes come from the zip
    directory; zipfile never inflates a member beyond its declared size)."""
    total = sum(info.file_size for info in data.zip.infolist())
    if total > MAX_EPISODE_BYTES:
        raise RolloutFormatError(f"{path}: its arrays hold {total / 1024**3:.1f} GiB decompressed; the limit is "
                                 f"{MAX_EPISODE_BYTES / 1024**3:.0f} GiB per episode file")


def load_npz(path: Path) -> Episode:
    """Read and validate one episode file."""
    path = Path(path)
    if not path.is_file():
        raise RolloutFormatError(f"{path}: not a file")
    if not zipfile.is_zipfile(path):  # np.load would read a .npy or try to unpickle anything else
        raise RolloutFormatError(f"{path}: not an .npz episode (not a zip archive of named arrays)")
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = [k for k in (*ARRAY_KEYS, "task") if k not in data.files]
            if missing:
                raise RolloutFormatError(f"{path}: episode is missing key(s) {missing}")
            _check_decompressed_size(data, path)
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
