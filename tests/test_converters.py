"""Dataset tools: rollout-format recordings and generated MuJoCo data -> LeRobotDataset, all-or-nothing."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
import zipfile
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import numpy as np
import psutil
import pytest
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from lerobot_scout.converters import convert as convert_module
from lerobot_scout.converters import generate as generate_module
from lerobot_scout.converters import rollout_format
from lerobot_scout.converters.convert import convert
from lerobot_scout.converters.generate import FAULT_EPISODE_ENV, generate_dataset
from lerobot_scout.converters.lerobot_writer import DEFAULT_FPS, remove_stale_staging, write_dataset
from lerobot_scout.converters.rollout_format import ARRAY_KEYS, InputError, RolloutFormatError
from lerobot_scout.envs.base import attempt_reward
from lerobot_scout.synthetic import generate_episodes

from conftest import cli_path

NUM_POINTS = 32
FEATURE_OF_KEY = {"environment_state": "observation.environment_state", "state": "observation.state",
                  "action": "action", "reward": "next.reward", "success": "next.success",
                  "hidden_param": "hidden_param"}
GEN_TASK, GEN_EPISODES, GEN_ATTEMPTS, GEN_POINTS = "PickBar-v1", 3, 3, 64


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


def _reward_not_in_the_convention(arrays: dict) -> None:
    arrays["reward"][2] = 1.0 if arrays["success"][2] else -0.5


def _reward_disagrees_with_success(arrays: dict) -> None:
    arrays["success"][1] = not arrays["success"][1]


def _hidden_value_changes(arrays: dict) -> None:
    arrays["hidden_param"][2] += 0.01


def _absurd_previous_action(arrays: dict) -> None:
    arrays["state"][2, 0] = 250.0  # millimetres by mistake


def _previous_action_before_the_first_attempt(arrays: dict) -> None:
    arrays["state"][0, 1] = 0.1


def _outcome_flag_off_mid_episode(arrays: dict) -> None:
    arrays["state"][2, -1] = 0.0


def _scene_in_millimetres(arrays: dict) -> None:
    arrays["environment_state"][3] *= 1000.0


def _outcome_before_the_first_attempt(arrays: dict) -> None:
    arrays["environment_state"][0, 1, 0] = 0.1


def _empty_task(arrays: dict) -> None:
    arrays["task"] = np.array("")


@pytest.mark.parametrize("corrupt, key, problem", [
    (_drop_key, "state", "missing"),
    (_bad_shape, "environment_state", "shape"),
    (_bad_dtype, "action", "dtype must be float32"),
    (_nan, "hidden_param", "NaN"),
    (_one_attempt, "action", "at least 2 attempts"),
    (_other_num_points, "environment_state", "must agree"),
    (_reward_not_in_the_convention, "reward", "frame 2: .* rewards must be 0 .* or -1"),
    (_reward_disagrees_with_success, "reward", "frame 1: reward .* exactly where 'success' is True"),
    (_hidden_value_changes, "hidden_param", "frame 2: .* one hidden value"),
    (_absurd_previous_action, "state", "frame 2: a value of 250 m"),
    (_previous_action_before_the_first_attempt, "state", "frame 0: previous action .* zeros"),
    (_outcome_flag_off_mid_episode, "state", "frame 2: outcome flag"),
    (_scene_in_millimetres, "environment_state", "frame 3: .*millimetres"),
    (_outcome_before_the_first_attempt, "environment_state", "zeros before the first attempt"),
    (_empty_task, "task", "non-empty string"),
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
    assert error.value.code == 2
    stderr = capsys.readouterr().err
    assert stderr.count("\n") == 1 and "notes.npz" in stderr and "not an .npz" in stderr
    assert_nothing_at(root)


@pytest.fixture(scope="module")
def generated(tmp_path_factory) -> dict[int, Path]:
    """The same tiny PickBar dataset generated in this process (workers=1) and by two worker processes."""
    base = tmp_path_factory.mktemp("generated")
    return {workers: generate_dataset(GEN_TASK, base / f"workers_{workers}", GEN_EPISODES, GEN_ATTEMPTS,
                                      seed=3, num_points=GEN_POINTS, workers=workers, progress=False)
            for workers in (1, 2)}


def test_generation_is_reproducible_for_any_worker_count(generated):
    one, two = (frames(generated[w], "local/scout_pick_bar") for w in (1, 2))
    for key in one:
        np.testing.assert_array_equal(one[key], two[key], err_msg=key)
    frames_written = one["observation.environment_state"].shape[0]  # episodes end at their first success
    assert 2 * GEN_EPISODES <= frames_written <= GEN_EPISODES * GEN_ATTEMPTS
    assert one["observation.environment_state"].shape[1:] == (2, GEN_POINTS, 3)


def test_generated_frames_follow_the_contract(generated):
    data = frames(generated[1], "local/scout_pick_bar")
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
    dataset = LeRobotDataset("local/scout_pick_bar", root=generated[2], delta_timestamps={
        "observation.environment_state": deltas, "observation.state": deltas})
    plain = LeRobotDataset("local/scout_pick_bar", root=generated[2])
    episode_index = np.asarray(plain.hf_dataset["episode_index"])
    lengths = np.bincount(episode_index)
    episode = int(np.argmax(lengths >= history + 1))  # an episode long enough for a full window
    assert lengths[episode] >= history + 1, f"no generated episode has {history + 1} frames: {lengths}"
    first = int(np.flatnonzero(episode_index == episode)[0])
    start, full = dataset[first], dataset[first + history]  # the episode's first frame and its first full window
    assert start["observation.environment_state"].shape == (history + 1, 2, GEN_POINTS, 3)
    assert start["observation.environment_state_is_pad"].tolist() == [True, True, False]
    assert start["observation.state_is_pad"].tolist() == [True, True, False]
    assert full["observation.state_is_pad"].tolist() == [False, False, False]
    for k in range(history + 1):  # the window holds frames t-2..t of the same episode
        np.testing.assert_array_equal(full["observation.environment_state"][k].numpy(),
                                      plain[first + k]["observation.environment_state"].numpy())


def test_dead_worker_aborts_generation_and_leaves_no_dataset(tmp_path, monkeypatch):
    monkeypatch.setenv(FAULT_EPISODE_ENV, "1")
    root = tmp_path / "dataset"
    with pytest.raises(BrokenProcessPool):
        generate_dataset(GEN_TASK, root, GEN_EPISODES, GEN_ATTEMPTS, num_points=GEN_POINTS, workers=2,
                         progress=False)
    assert_nothing_at(root)


def _recompress(path: Path) -> None:
    """Rewrite an episode file with np.savez_compressed (deflate), as a robot recorder may."""
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    np.savez_compressed(path, **arrays)


def _damage_deflate_stream(path: Path) -> None:
    _recompress(path)
    with zipfile.ZipFile(path) as archive:
        info = archive.getinfo("environment_state.npy")
    data = bytearray(path.read_bytes())
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)  # the first deflate block header
    data[start : start + 64] = b"\xff" * 64
    path.write_bytes(bytes(data))


def _unsupported_compression(path: Path) -> None:
    """Set the compression method of every member to 99 (AES, which zipfile cannot read) in both headers."""
    data = bytearray(path.read_bytes())
    for signature, offset in ((b"PK\x03\x04", 8), (b"PK\x01\x02", 10)):
        start = data.find(signature)
        while start != -1:
            data[start + offset : start + offset + 2] = (99).to_bytes(2, "little")
            start = data.find(signature, start + 4)
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("damage, problem", [
    (_damage_deflate_stream, "key 'environment_state': cannot decompress the array \\(zlib.error: Error -3"),
    (_unsupported_compression, "key 'environment_state': cannot decompress .*NotImplementedError"),
])
def test_undecompressable_recording_is_named(recordings, tmp_path, damage, problem):
    folder, _ = recordings
    bad = folder / "episode_001.npz"
    damage(bad)
    root = tmp_path / "dataset"
    with pytest.raises(RolloutFormatError, match=problem) as error:
        convert(folder, root, "local/bad", progress=False)
    assert str(bad) in str(error.value)
    assert_nothing_at(root)


def test_compressed_recordings_convert(recordings, tmp_path):
    folder, episodes = recordings
    for path in folder.glob("*.npz"):
        _recompress(path)
    data = frames(convert(folder, tmp_path / "dataset", "local/compressed", progress=False), "local/compressed")
    np.testing.assert_array_equal(data["observation.state"], np.concatenate([e.state for e in episodes]))


def test_size_limits(recordings, tmp_path, monkeypatch):
    folder, _ = recordings
    monkeypatch.setattr(rollout_format, "MAX_EPISODE_BYTES", 4096)  # each file holds ~3.4 kB of points
    with pytest.raises(RolloutFormatError, match=r"episode_000.npz: its arrays hold .* the limit is"):
        convert(folder, tmp_path / "a", progress=False)
    monkeypatch.undo()
    monkeypatch.setattr(rollout_format, "MAX_POINTS", NUM_POINTS - 1)
    with pytest.raises(RolloutFormatError, match=f"key 'environment_state': N={NUM_POINTS} points per cloud"):
        convert(folder, tmp_path / "b", progress=False)
    monkeypatch.undo()
    monkeypatch.setattr(rollout_format, "MAX_ATTEMPTS", 3)
    with pytest.raises(RolloutFormatError, match="4 attempts .* exceed the limit of 3"):
        convert(folder, tmp_path / "c", progress=False)
    assert not list(tmp_path.glob("[abc]*"))


@pytest.mark.parametrize("fps", [0, -4, 4.5, True, 100_000])
def test_fps_must_be_a_sane_integer(recordings, tmp_path, fps):
    folder, _ = recordings
    with pytest.raises(InputError, match=f"'fps' must be an integer from 1 to 1000 .* got {fps!r}"):
        convert(folder, tmp_path / "dataset", fps=fps, progress=False)
    with pytest.raises(InputError, match="'fps' must be an integer"):  # the writer checks for every caller
        write_dataset(generate_episodes(2, 0, NUM_POINTS, 3), tmp_path / "dataset", "local/x", NUM_POINTS, 3,
                      fps=fps, progress=False)
    assert_nothing_at(tmp_path / "dataset")


def test_unusable_paths_are_named(recordings, tmp_path):
    folder, _ = recordings
    dangling = tmp_path / "dangling"
    dangling.symlink_to(tmp_path / "nowhere")
    with pytest.raises(InputError, match="dataset root .*dangling is a dangling symlink"):
        convert(folder, dangling, progress=False)
    (tmp_path / "exists").mkdir()
    with pytest.raises(InputError, match="already exists"):
        convert(folder, tmp_path / "exists", progress=False)
    with pytest.raises(InputError, match="episode_000.npz is not a folder"):
        convert(folder, folder / "episode_000.npz" / "dataset", progress=False)
    with pytest.raises(InputError, match="episode_000.npz is a file; --input takes the folder"):
        convert(folder / "episode_000.npz", tmp_path / "dataset", progress=False)
    with pytest.raises(InputError, match="input folder .*missing does not exist"):
        convert(tmp_path / "missing", tmp_path / "dataset", progress=False)
    assert not (tmp_path / "nowhere").exists() and not (tmp_path / "dataset").exists()


def run_main(monkeypatch, capsys, module, *argv: str) -> tuple[int, str]:
    """A CLI's main() in this process: (exit status, stderr)."""
    monkeypatch.setattr("sys.argv", [module.__name__, *argv])
    with pytest.raises(SystemExit) as error:
        module.main()
    return error.value.code, capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["--episodes", "0"], "num_episodes must be an integer >= 1, got 0"),
    (["--num-points", "0"], "num_points must be an integer from 1 to 100000, got 0"),
    (["--attempts", "1"], "attempts_per_episode must be an integer from 2 to 10000"),
    (["--expert-fraction", "nan"], "expert_fraction must be a probability in \\[0, 1\\], got nan"),
    (["--seed", "-1"], "seed must be an integer >= 0, got -1"),
    (["--workers", "0"], "workers must be an integer >= 1, got 0"),
    (["--point-noise-std-m", "inf"], "point_noise_std_m must be a finite standard deviation"),
    (["--root", "EXISTING"], "already exists"),
    (["--episodes", "two"], "argument --episodes: invalid int value: 'two'"),
])
def test_generate_cli_user_errors_are_one_line_and_exit_2(monkeypatch, capsys, tmp_path, argv, message):
    (tmp_path / "EXISTING").mkdir()
    argv = [str(tmp_path / a) if a == "EXISTING" else a for a in argv]
    defaults = ["--task", GEN_TASK, "--root", str(tmp_path / "new"), "--workers", "1"]
    status, stderr = run_main(monkeypatch, capsys, generate_module, *defaults, *argv)
    assert status == 2
    assert stderr.count("\n") == 1 and stderr.startswith("scout-generate: error: "), stderr
    assert re.search(message, stderr), stderr
    assert not (tmp_path / "new").exists()


def test_convert_cli_user_errors_are_one_line_and_exit_2(recordings, monkeypatch, capsys, tmp_path):
    folder, _ = recordings
    for argv, message in [(["--fps", "0"], "'fps' must be an integer from 1 to 1000"),
                          (["--fps", "4.5"], "invalid int value: '4.5'"),
                          (["--root", str(folder)], "already exists")]:
        status, stderr = run_main(monkeypatch, capsys, convert_module, "--input", str(folder), "--root",
                                  str(tmp_path / "new"), *argv)
        assert status == 2 and stderr.count("\n") == 1 and message in stderr, stderr
    assert not (tmp_path / "new").exists()


def test_a_bug_keeps_its_traceback(monkeypatch):
    """Only user errors become exit status 2; anything else is a bug and propagates."""
    def broken(*args, **kwargs):
        raise RuntimeError("a bug")

    monkeypatch.setattr(generate_module, "generate_dataset", broken)
    monkeypatch.setattr("sys.argv", ["scout-generate", "--task", GEN_TASK, "--root", "/tmp/unused"])
    with pytest.raises(RuntimeError, match="a bug"):
        generate_module.main()


def spawn_cli(name: str, *args: str, cwd: Path) -> subprocess.Popen:
    """Start a console script; its stderr goes to `cwd / "stderr.txt"` (a pipe would stay open as long as any
    orphaned worker holds it)."""
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "HF_LEROBOT_HOME": str(cwd / "hf_home")}
    with open(cwd / "stderr.txt", "w") as stderr:
        return subprocess.Popen([cli_path(name), *args], cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=stderr)


def stop(process: subprocess.Popen, signum: int, cwd: Path) -> str:
    """Send `signum` and wait for the exit; returns the CLI's stderr."""
    process.send_signal(signum)
    try:
        process.wait(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    return (cwd / "stderr.txt").read_text()


def staging_folders(root: Path) -> list[Path]:
    return [p for p in root.parent.iterdir() if p.name.startswith(f".{root.name}.partial-")]


def wait_until(process: subprocess.Popen, ready, what: str, timeout_s: float = 600.0) -> list[psutil.Process]:
    """Wait until `ready()` (the CLI has got far enough); returns the CLI's descendant processes."""
    deadline = time.monotonic() + timeout_s
    while not ready():
        if process.poll() is not None:
            raise AssertionError(f"exited early ({process.returncode}) before {what}")
        if time.monotonic() > deadline:
            process.kill()
            raise AssertionError(f"no {what} after {timeout_s} s")
        time.sleep(0.02)
    return psutil.Process(process.pid).children(recursive=True)


def wait_until_writing(process: subprocess.Popen, root: Path) -> list[psutil.Process]:
    return wait_until(process, lambda: staging_folders(root), f"staging folder for {root}")


def still_running(processes: list[psutil.Process], timeout_s: float = 20.0) -> list[psutil.Process]:
    """Those of `processes` still running after up to `timeout_s` (a zombie, dead but not yet reaped by an init
    that does not reap, counts as stopped)."""
    deadline = time.monotonic() + timeout_s
    while True:
        running = []
        for process in processes:
            try:
                if process.status() != psutil.STATUS_ZOMBIE:
                    running.append(process)
            except psutil.NoSuchProcess:
                pass
        if not running or time.monotonic() > deadline:
            return running
        time.sleep(0.1)


def generate_command(root: Path) -> list[str]:
    """Far more episodes than the test waits for, with two spawn workers."""
    return ["--task", GEN_TASK, "--root", str(root), "--episodes", "400", "--attempts", "3", "--num-points",
            str(GEN_POINTS), "--workers", "2"]


def test_generate_sigterm_stops_workers_and_removes_staging(tmp_path):
    """SIGTERM (timeout, SLURM, kill) is handled like Ctrl-C: workers stopped, staging removed, status 143."""
    root = tmp_path / "dataset"
    process = spawn_cli("scout-generate", *generate_command(root), cwd=tmp_path)
    descendants = wait_until_writing(process, root)
    assert len(descendants) >= 3, descendants  # two workers and multiprocessing's resource tracker
    stderr = stop(process, signal.SIGTERM, tmp_path)
    assert process.returncode == 128 + signal.SIGTERM, stderr[-3000:]
    assert "scout-generate: interrupted by SIGTERM" in stderr and "Traceback" not in stderr
    alive = still_running(descendants)
    assert not alive, [p.cmdline() for p in alive]
    assert_nothing_at(root)


def test_generate_sigkill_leaves_no_process_running(tmp_path):
    """SIGKILL cannot be handled: the workers die with the parent (PR_SET_PDEATHSIG), and the resource tracker
    follows once no process holds its pipe."""
    root = tmp_path / "dataset"
    process = spawn_cli("scout-generate", *generate_command(root), cwd=tmp_path)
    workers = lambda: len(psutil.Process(process.pid).children(recursive=True)) >= 3  # noqa: E731
    descendants = wait_until(process, workers, "worker processes")
    stop(process, signal.SIGKILL, tmp_path)
    # A worker killed while still importing exits as soon as its initializer runs: allow for a slow import.
    alive = still_running(descendants, timeout_s=180.0)
    commands = [p.cmdline() for p in alive]
    for orphan in alive:
        orphan.kill()
    assert not alive, commands


def test_the_next_run_removes_staging_of_dead_runs_only(tmp_path):
    """What a SIGKILLed run leaves (its staging folder) goes with the next run to the same root; the staging
    folder of a run that is still going is kept."""
    root = tmp_path / "dataset"
    exited = subprocess.Popen(["true"])
    exited.wait()
    running = subprocess.Popen(["sleep", "60"])
    try:
        dead, alive = (tmp_path / f".dataset.partial-{pid}" for pid in (exited.pid, running.pid))
        (dead / "meta").mkdir(parents=True)
        alive.mkdir()
        write_dataset(generate_episodes(2, seed=0, num_points=NUM_POINTS, attempts=3), root, "local/again",
                      NUM_POINTS, 3, progress=False)
        assert root.is_dir() and not dead.exists() and alive.is_dir()
        assert remove_stale_staging(root) == []
    finally:
        running.kill()
        running.wait()


def test_convert_sigterm_removes_staging(tmp_path):
    folder = tmp_path / "npz"
    folder.mkdir()
    for index, episode in enumerate(generate_episodes(150, seed=2, num_points=NUM_POINTS, attempts=4)):
        episode.save_npz(folder / f"episode_{index:03d}.npz")
    root = tmp_path / "dataset"
    process = spawn_cli("scout-convert", "--input", str(folder), "--root", str(root), cwd=tmp_path)
    wait_until_writing(process, root)
    stderr = stop(process, signal.SIGTERM, tmp_path)
    assert process.returncode == 128 + signal.SIGTERM, stderr[-3000:]
    assert "scout-convert: interrupted by SIGTERM" in stderr and "Traceback" not in stderr
    assert_nothing_at(root)
