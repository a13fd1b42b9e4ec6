"""Dataset tools: rollout-format recordings and generated MuJoCo data -> LeRobotDataset, all-or-nothing."""

from __future__ import annotations

from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import numpy as np
import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from lerobot_scout.converters import convert as convert_module
from lerobot_scout.converters.convert import convert
from lerobot_scout.converters.generate import FAULT_EPISODE_ENV, generate_dataset
from lerobot_scout.converters.lerobot_writer import DEFAULT_FPS
from lerobot_scout.converters.rollout_format import ARRAY_KEYS, RolloutFormatError
from lerobot_scout.envs.base import attempt_reward
from lerobot_scout.synthetic import generate_episodes

NUM_POINTS = 32
FEATURE_OF_KEY = {"environment_state": "observation.environment_state", "state": "observation.state",
                  "action": "action", "reward": "next.reward", "success": "next.success",
                  "hidden_param": "hidden_param"}
GEN_TASK, GEN_EPISODES, GEN_ATTEMPTS, GEN_POINTS = "PickBar-v0", 3, 3, 64


def frames(root: Path, repo_id: str) -> dict[str, np.ndarray]:
    """Every frame of a dataset on disk, read through the stock LeRobotDataset, as (frames, ...) arrays."""
    dataset = LeRobotDataset(repo_id, root=root)
    items = [dataset[i] for i in range(len(dataset))]
    keys = [*FEATURE_OF_KEY.values(), "episode_index", "frame_index"]
    return {key: np.stack([item[key].numpy() for item in items]) for key in keys}


def assert_nothing_at(root: Path) -> None:
    """Neither the dataset nor its staging folder (`.<name>.partial-<pid>`) was left behind."""
    assert not root.exists()
    assert not [p for p in root.parent.iterdir() if p.name.startswith(f".{root.name}")]


@pytest.fixture
def recordings(tmp_path: Path) -> tuple[Path, list]:
    episodes = generate_episodes(3, seed=1, num_points=NUM_POINTS, attempts=4)
    folder = tmp_path / "npz"
    folder.mkdir()
    for index, episode in enumerate(episodes):
        episode.save_npz(folder / f"episode_{index:03d}.npz")
    return folder, episodes


def test_convert_round_trips_every_value(recordings, tmp_path):
    folder, episodes = recordings
    root = convert(folder, tmp_path / "dataset", "local/round_trip", progress=False)
    data = frames(root, "local/round_trip")
    for key, feature in FEATURE_OF_KEY.items():
        expected = np.concatenate([getattr(e, key) for e in episodes])
        np.testing.assert_array_equal(data[feature].reshape(expected.shape), expected, err_msg=key)
    np.testing.assert_array_equal(data["episode_index"], np.repeat(np.arange(3), 4))
    dataset = LeRobotDataset("local/round_trip", root=root)
    assert dataset.fps == DEFAULT_FPS and dataset.meta.total_episodes == 3
    assert dataset[0]["task"] == episodes[0].task


def _drop_key(arrays: dict) -> None:
    del arrays["state"]


def _bad_shape(arrays: dict) -> None:
    arrays["environment_state"] = arrays["environment_state"][:, :, :, :2]


def _bad_dtype(arrays: dict) -> None:
    arrays["action"] = arrays["action"].astype(np.float64)


def _nan(arrays: dict) -> None:
    arrays["hidden_param"][1] = np.nan


def _one_attempt(arrays: dict) -> None:
    for key in ARRAY_KEYS:
        arrays[key] = arrays[key][:1]


def _other_num_points(arrays: dict) -> None:
    arrays["environment_state"] = np.concatenate([arrays["environment_state"]] * 2, axis=2)


@pytest.mark.parametrize("corrupt, key, problem", [
    (_drop_key, "state", "missing"),
    (_bad_shape, "environment_state", "shape"),
    (_bad_dtype, "action", "dtype must be float32"),
    (_nan, "hidden_param", "NaN"),
    (_one_attempt, "action", "at least 2 attempts"),
    (_other_num_points, "environment_state", "must agree"),
])
def test_invalid_recording_names_file_and_key_and_writes_nothing(recordings, tmp_path, corrupt, key, problem):
    folder, _ = recordings
    bad = folder / "episode_002.npz"  # the last file: the first two are valid, and still nothing is written
    with np.load(bad) as data:
        arrays = {k: data[k] for k in data.files}
    corrupt(arrays)
    np.savez(bad, **arrays)
    root = tmp_path / "dataset"
    with pytest.raises(RolloutFormatError, match=problem) as error:
        convert(folder, root, "local/bad", progress=False)
    assert str(bad) in str(error.value) and key in str(error.value)
    assert_nothing_at(root)


def test_cli_reports_a_file_that_is_not_an_npz(recordings, tmp_path, monkeypatch, capsys):
    folder, _ = recordings
    (folder / "notes.npz").write_text("not numpy")
    root = tmp_path / "dataset"
    monkeypatch.setattr("sys.argv", ["scout-convert", "--input", str(folder), "--root", str(root)])
    with pytest.raises(SystemExit) as error:
        convert_module.main()
    assert "notes.npz" in str(error.value) and "not an .npz" in str(error.value)
    assert_nothing_at(root)


@pytest.fixture(scope="module")
def generated(tmp_path_factory) -> dict[int, Path]:
    """The same tiny PickBar dataset generated in this process (workers=1) and by two worker processes."""
    base = tmp_path_factory.mktemp("generated")
    return {workers: generate_dataset(GEN_TASK, base / f"workers_{workers}", GEN_EPISODES, GEN_ATTEMPTS,
                                      seed=3, num_points=GEN_POINTS, workers=workers, progress=False)
            for workers in (1, 2)}


def test_generation_is_reproducible_for_any_worker_count(generated):
    one, two = (frames(generated[w], "local/scout_pickbar") for w in (1, 2))
    for key in one:
        np.testing.assert_array_equal(one[key], two[key], err_msg=key)
    assert one["observation.environment_state"].shape == (GEN_EPISODES * GEN_ATTEMPTS, 2, GEN_POINTS, 3)


def test_generated_frames_follow_the_contract(generated):
    data = frames(generated[1], "local/scout_pickbar")
    state, action = data["observation.state"], data["action"]
    first = data["frame_index"] == 0
    assert np.all(state[first, 3] == 0) and np.all(state[~first, 3] == 1)
    assert np.all(data["observation.environment_state"][first, 1] == 0)
    assert np.all(np.abs(data["observation.environment_state"][~first, 1]).sum(axis=(1, 2)) > 0)
    expected_reward = [attempt_reward(bool(success)) for success in data["next.success"].reshape(-1)]
    np.testing.assert_array_equal(data["next.reward"].reshape(-1), expected_reward)
    for episode in range(GEN_EPISODES):
        rows = data["episode_index"] == episode
        assert len(np.unique(data["hidden_param"][rows])) == 1
        assert len(np.unique(action[rows], axis=0)) == 1  # Pick Bar's expert ignores the history
    # executed attempts (the next frame's previous action) are the expert's or at least 5 cm away from it
    executed, label = state[1:][~first[1:], :3], action[:-1][~first[1:]]
    distance_m = np.linalg.norm(executed - label, axis=1)
    assert np.all((distance_m < 1e-6) | (distance_m >= 0.05))


def test_generated_dataset_gives_attempt_histories_with_pad_masks(generated):
    history = 2
    deltas = [-k / DEFAULT_FPS for k in range(history, -1, -1)]
    dataset = LeRobotDataset("local/scout_pickbar", root=generated[2], delta_timestamps={
        "observation.environment_state": deltas, "observation.state": deltas})
    start, last = dataset[GEN_ATTEMPTS], dataset[2 * GEN_ATTEMPTS - 1]  # first and last frame of episode 1
    assert start["observation.environment_state"].shape == (history + 1, 2, GEN_POINTS, 3)
    assert start["observation.environment_state_is_pad"].tolist() == [True, True, False]
    assert start["observation.state_is_pad"].tolist() == [True, True, False]
    assert last["observation.state_is_pad"].tolist() == [False, False, False]
    plain = LeRobotDataset("local/scout_pickbar", root=generated[2])
    for k in range(history + 1):  # the window holds frames t-2..t of the same episode
        np.testing.assert_array_equal(last["observation.environment_state"][k].numpy(),
                                      plain[GEN_ATTEMPTS + k]["observation.environment_state"].numpy())


def test_dead_worker_aborts_generation_and_leaves_no_dataset(tmp_path, monkeypatch):
    monkeypatch.setenv(FAULT_EPISODE_ENV, "1")
    root = tmp_path / "dataset"
    with pytest.raises(BrokenProcessPool):
        generate_dataset(GEN_TASK, root, GEN_EPISODES, GEN_ATTEMPTS, num_points=GEN_POINTS, workers=2,
                         progress=False)
    assert_nothing_at(root)
