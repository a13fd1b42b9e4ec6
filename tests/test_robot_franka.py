"""The `scout_franka` robot: replay backends on the shipped recording, safety limits, the hardware backend against a
fake driver and camera (the real attempt primitives and cloud pipeline, only the library calls faked), recording,
and the stock `lerobot-eval --env.type=scout_franka` on the shipped recording."""

from __future__ import annotations

import json
import math
from dataclasses import replace
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from lerobot.robots.utils import make_robot_from_config

import lerobot_scout  # noqa: F401  (registers the robot and env types)
from lerobot_scout.benchmark.counting import EpisodeRecord, count_episodes
from lerobot_scout.robots.record import bar_grid_actions
from lerobot_scout.robots.scout_franka import ScoutFranka, ScoutFrankaConfig
from lerobot_scout.robots.scout_franka.backend import NotConnectedError
from lerobot_scout.robots.scout_franka.driver import ArmDriver, CameraError, DepthCamera, DepthFrame
from lerobot_scout.robots.scout_franka.env_scout_franka import read_attempt_log
from lerobot_scout.robots.scout_franka.hardware import (HardwareBackend, PandaPyDriver,
                                                        base_T_task_from_touched_points)
from lerobot_scout.robots.scout_franka.primitives import ActionRefused, Move, plan_attempt
from lerobot_scout.robots.scout_franka.replay import OutOfToleranceError, load_recording
from lerobot_scout.robots.scout_franka.report import (attempts_by_hidden_value, belief_trajectories,
                                                     linear_probe_r2, probe_by_attempt)

SAMPLE = Path(__file__).resolve().parents[1] / "examples" / "recordings" / "pick_bar_franka"
NUM_POINTS = 64
GYM_ID = "lerobot_scout/ScoutFranka-v0"
BIN = Path(sys.executable).parent


@pytest.fixture(scope="module")
def recorded() -> list:
    return load_recording(SAMPLE)[1]


def replay_env(mode: str, **overrides) -> gym.Env:
    config = ScoutFrankaConfig(recording_dir=SAMPLE, num_points=NUM_POINTS, replay_mode=mode, **overrides)
    return gym.make(GYM_ID, robot_config=config, max_episode_steps=100)


def test_config_resolves_to_the_robot_class_and_the_contract_features() -> None:
    robot = make_robot_from_config(ScoutFrankaConfig(recording_dir=SAMPLE, num_points=NUM_POINTS))
    assert isinstance(robot, ScoutFranka)
    assert list(robot.action_features) == ["x", "y", "z"]
    assert robot.observation_features["environment_state"] == (2, NUM_POINTS, 3)
    assert list(robot.observation_features)[1:] == ["previous_x", "previous_y", "previous_z", "has_outcome"]


def test_sample_is_small_and_has_a_grid_per_centre_of_mass(recorded: list) -> None:
    size_bytes = sum(p.stat().st_size for p in SAMPLE.rglob("*") if p.is_file())
    assert size_bytes <= 5 * 1024 * 1024
    hidden = [float(r.episode.hidden_param[0]) for r in recorded]
    assert len(set(hidden)) == len(hidden) >= 4
    for r in recorded:
        assert r.episode.length >= 10 and r.episode.success.any() and not r.episode.success.all()


def test_recorded_mode_serves_the_recording_in_order_whatever_is_commanded(recorded: list) -> None:
    env = replay_env("recorded")
    episode = recorded[1].episode
    observation, _ = env.reset(seed=1)  # seed 1 -> recorded episode 1
    index = env.unwrapped.robot._point_index
    np.testing.assert_array_equal(observation["environment_state"][0], episode.environment_state[0, 0, index])
    command = np.array([0.0, 0.0, 0.02], np.float32)
    for t in range(3):
        observation, reward, terminated, _, info = env.step(command)
        np.testing.assert_array_equal(observation["agent_pos"][:3], episode.action[t])
        np.testing.assert_array_equal(observation["environment_state"][1], episode.environment_state[t + 1, 1, index])
        assert info["is_success"] == bool(episode.success[t]) and reward == (0.0 if episode.success[t] else -1.0)
        assert info["commanded_distance_m"] == pytest.approx(float(np.linalg.norm(episode.action[t] - command)),
                                                             abs=1e-6)
        assert info["privileged"]["hidden_param"] == pytest.approx(float(episode.hidden_param[0]))
    env.close()


def test_nearest_mode_serves_the_nearest_recorded_attempt(recorded: list) -> None:
    env = replay_env("nearest")
    episode = recorded[2].episode
    env.reset(seed=2)
    success_index = int(np.flatnonzero(episode.success)[0])
    for served in (5, success_index, 0):
        command = episode.action[served] + np.array([0.004, -0.003, 0.0], np.float32)
        observation, _, terminated, _, info = env.step(command)
        np.testing.assert_array_equal(observation["agent_pos"][:3], episode.action[served])
        assert info["is_success"] == terminated == bool(episode.success[served])
        assert info["commanded_distance_m"] == pytest.approx(0.005, abs=1e-6)
    env.close()


def test_nearest_mode_refuses_a_command_beyond_the_tolerance(recorded: list) -> None:
    episode = recorded[0].episode
    off_bar = episode.action[3] + np.array([0.0, 0.0, 0.05], np.float32)  # 5 cm above the grid (all at one z)
    env = replay_env("nearest", nearest_tolerance_m=0.03)
    env.reset(seed=0)
    with pytest.raises(OutOfToleranceError, match=r"0\.0500 m away, more than nearest_tolerance_m=0\.03"):
        env.step(off_bar)
    env.close()
    wide = replay_env("nearest", nearest_tolerance_m=0.06)
    wide.reset(seed=0)
    assert wide.step(off_bar)[4]["commanded_distance_m"] == pytest.approx(0.05, abs=1e-6)
    wide.close()


# ------------------------------------------------------------------ hardware backend against fakes

BASE_T_TASK = np.array([[1, 0, 0, 0.5], [0, 1, 0, 0.0], [0, 0, 1, 0.0], [0, 0, 0, 1]], dtype=float)
# camera 1 m above the table centre, looking down (optical z = -z of the base)
BASE_T_CAMERA = np.array([[1, 0, 0, 0.5], [0, -1, 0, 0.0], [0, 0, -1, 1.0], [0, 0, 0, 1]], dtype=float)
FX_PX, WIDTH_PX, HEIGHT_PX = 150.0, 160, 120


class FakeWorld:
    """A bar along x on the table (task frame) that follows the hand once grasped, tilting by its CoM offset."""

    def __init__(self, com_x_m: float) -> None:
        self.com_x_m = com_x_m
        self.hand = np.array([0.0, 0.0, 0.5])
        self.grasp_x_m: float | None = None
        self.grasp_z_m = 0.0
        self.time_s = 100.0

    def bar_points(self) -> np.ndarray:
        along, across = np.meshgrid(np.linspace(-0.25, 0.25, 120), np.linspace(-0.02, 0.02, 9))
        points = np.stack([along.ravel(), across.ravel(), np.full(along.size, 0.04)], axis=1)
        if self.grasp_x_m is not None:
            tilt = 2.0 * (self.com_x_m - self.grasp_x_m)
            lift = self.hand[2] - self.grasp_z_m
            x = points[:, 0] - self.grasp_x_m
            points = np.stack([self.grasp_x_m + x * math.cos(tilt), points[:, 1],
                               points[:, 2] + lift - x * math.sin(tilt)], axis=1)
        return points

    def depth_frame(self) -> DepthFrame:
        table = np.stack(np.meshgrid(np.linspace(-0.5, 0.5, 200), np.linspace(-0.4, 0.4, 160)), -1).reshape(-1, 2)
        points_task = np.concatenate([self.bar_points(), np.c_[table, np.zeros(len(table))]])
        camera_T_task = np.linalg.inv(BASE_T_CAMERA) @ BASE_T_TASK
        points = points_task @ camera_T_task[:3, :3].T + camera_T_task[:3, 3]
        cols = np.floor(points[:, 0] / points[:, 2] * FX_PX + WIDTH_PX / 2).astype(int)
        rows = np.floor(points[:, 1] / points[:, 2] * FX_PX + HEIGHT_PX / 2).astype(int)
        keep = (cols >= 0) & (cols < WIDTH_PX) & (rows >= 0) & (rows < HEIGHT_PX)
        depth = np.full((HEIGHT_PX, WIDTH_PX), np.inf)
        np.minimum.at(depth, (rows[keep], cols[keep]), points[keep, 2])
        depth[~np.isfinite(depth)] = 0.0
        return DepthFrame(depth, FX_PX, FX_PX, WIDTH_PX / 2, HEIGHT_PX / 2, timestamp_s=self.time_s)


class FakeDriver(ArmDriver):
    """Records every call; moves the fake world; optionally raises inside the n-th move."""

    def __init__(self, world: FakeWorld, interrupt_on_move: int | None = None, fail_stop: bool = False) -> None:
        self.world, self.calls = world, []
        self.interrupt_on_move, self.fail_stop = interrupt_on_move, fail_stop

    def connect(self) -> None:
        self.calls.append(("connect",))

    def disconnect(self) -> None:
        self.calls.append(("disconnect",))

    def stop(self) -> None:
        self.calls.append(("stop",))
        if self.fail_stop:
            raise RuntimeError("stop failed")

    def move_to(self, position_m, yaw_rad, speed_m_s) -> None:
        self.calls.append(("move_to", np.asarray(position_m).copy(), yaw_rad, speed_m_s))
        if self.interrupt_on_move is not None and sum(c[0] == "move_to" for c in self.calls) == self.interrupt_on_move:
            raise KeyboardInterrupt
        self.world.hand = np.asarray(position_m) - BASE_T_TASK[:3, 3]

    def grasp(self, force_n, speed_m_s) -> bool:
        self.calls.append(("grasp", force_n))
        self.world.grasp_x_m, self.world.grasp_z_m = float(self.world.hand[0]), float(self.world.hand[2])
        return True

    def release(self, speed_m_s) -> None:
        self.calls.append(("release",))
        self.world.grasp_x_m = None


class FakeCamera(DepthCamera):
    def __init__(self, world: FakeWorld, frames: list | None = None) -> None:
        self.world, self.frames, self.calls = world, frames, []

    def connect(self) -> None:
        self.calls.append("connect")

    def disconnect(self) -> None:
        self.calls.append("disconnect")

    def read(self) -> DepthFrame | None:
        if self.frames is not None:
            return self.frames.pop(0)
        return self.world.depth_frame()


def hardware_robot(tmp_path: Path, world: FakeWorld, driver: FakeDriver | None = None,
                   camera: FakeCamera | None = None, **overrides) -> tuple[ScoutFranka, FakeDriver, FakeCamera]:
    extrinsics = tmp_path / "extrinsics.json"
    extrinsics.write_text(json.dumps({"base_T_camera": BASE_T_CAMERA.tolist(), "base_T_task": BASE_T_TASK.tolist()}))
    config = ScoutFrankaConfig(backend="hardware", extrinsics_path=extrinsics, num_points=NUM_POINTS,
                               hold_duration_s=0.0, **overrides)
    driver = driver or FakeDriver(world)
    camera = camera or FakeCamera(world)
    backend = HardwareBackend(config, driver=driver, camera=camera, clock=lambda: world.time_s + 0.05,
                              sleep=lambda s: None)
    return ScoutFranka(config, backend=backend), driver, camera


def test_hardware_pick_attempt_runs_the_primitive_and_judges_from_the_cloud(tmp_path: Path) -> None:
    for com_x_m, expect_success in ((0.0, True), (0.06, False)):
        world = FakeWorld(com_x_m)
        robot, driver, _ = hardware_robot(tmp_path, world)
        robot.connect()
        robot.start_episode(seed=0)
        scene = robot.get_observation()["environment_state"][0]
        assert scene[:, 2].min() > 0.03 and np.abs(scene[:, 1]).max() < 0.03  # the bar only: table removed
        executed = robot.send_action({"x": 0.0, "y": 0.0, "z": 0.02})
        assert executed == pytest.approx({"x": 0.0, "y": 0.0, "z": 0.02})
        names = [c[0] for c in driver.calls]
        assert names == ["connect", "move_to", "move_to", "grasp", "move_to", "move_to", "release", "move_to"]
        approach, descend, lift = [c for c in driver.calls if c[0] == "move_to"][:3]
        np.testing.assert_allclose(approach[1], [0.5, 0.0, 0.02 + robot.config.approach_height_m])  # base frame
        np.testing.assert_allclose(descend[1], [0.5, 0.0, 0.02])
        np.testing.assert_allclose(lift[1], [0.5, 0.0, 0.02 + robot.config.lift_height_m])
        assert robot.last_result.is_success is expect_success
        observation = robot.get_observation()
        assert observation["has_outcome"] == 1.0
        assert observation["environment_state"][1][:, 2].mean() > 0.2  # the outcome is the held, lifted bar
        robot.disconnect()
        assert driver.calls[-2:] == [("stop",), ("disconnect",)]


def test_push_and_door_primitives() -> None:
    yaw = 0.4
    along = np.linspace(-0.25, 0.25, 50)[:, None] * np.array([math.cos(yaw), math.sin(yaw), 0.0])
    bar = along + np.array([0.0, 0.0, 0.03])
    config = ScoutFrankaConfig(task="push_bar")
    point = np.array([0.05, 0.0, 0.015])
    plan = plan_attempt(config, point, bar)
    assert [type(step).__name__ for step in plan] == ["Move", "Move", "Move", "Move", "Observe"]
    normal = np.array([-math.sin(yaw), math.cos(yaw), 0.0])  # the bar's forward (+y side) normal
    np.testing.assert_allclose(plan[1].position_m, point - config.push_standoff_m * normal, atol=1e-9)
    np.testing.assert_allclose(plan[2].position_m, point + config.push_distance_m * normal, atol=1e-9)
    assert all(step.yaw_rad == pytest.approx(yaw) for step in plan if isinstance(step, Move))
    panel = np.stack(np.meshgrid(np.linspace(-0.2, 0.2, 30), np.linspace(0.0, 0.4, 30)), -1).reshape(-1, 2)
    panel = np.c_[panel[:, 0], np.full(len(panel), 0.1), panel[:, 1]]  # a vertical panel in the plane y = 0.1
    door = ScoutFrankaConfig(task="door")
    pull = np.array([0.0, 0.1, 0.2, 0.0, -1.0, 0.0])  # pull towards -y
    plan = plan_attempt(door, pull, panel)
    assert [type(step).__name__ for step in plan] == ["Move", "Move", "Suction", "Move", "Hold", "Observe",
                                                      "Suction", "Move"]
    np.testing.assert_allclose(plan[0].position_m, [0.0, 0.1 + door.door_standoff_m, 0.2], atol=1e-9)  # a push
    np.testing.assert_allclose(plan[3].position_m, [0.0, 0.1 - door.door_stroke_m, 0.2], atol=1e-9)
    seen_from_front = plan_attempt(door, pull, panel, viewpoint_m=np.array([0.0, -1.0, 0.5]))  # a pull
    np.testing.assert_allclose(seen_from_front[0].position_m, [0.0, 0.1 - door.door_standoff_m, 0.2], atol=1e-9)
    with pytest.raises(ActionRefused, match="not on the panel"):
        plan_attempt(door, np.array([0.3, -0.2, 0.2, 0.0, -1.0, 0.0]), panel)


def test_refused_actions_send_nothing_and_name_the_limit(tmp_path: Path) -> None:
    world = FakeWorld(0.0)
    robot, driver, _ = hardware_robot(tmp_path, world)
    robot.connect()
    robot.start_episode(seed=0)
    with pytest.raises(ActionRefused, match=r"action x=0\.600 m is above workspace_max_m\[0\]=0\.45 m"):
        robot.send_action({"x": 0.6, "y": 0.0, "z": 0.02})
    with pytest.raises(ActionRefused, match=r"'lift' waypoint of z=0\.500 m is above workspace_max_m\[2\]=0\.45"):
        robot.send_action({"x": 0.0, "y": 0.0, "z": 0.25})
    with pytest.raises(ActionRefused, match=r"y=-0\.400 m is below workspace_min_m\[1\]=-0\.35"):
        robot.send_action({"x": 0.0, "y": -0.4, "z": 0.02})
    assert [c[0] for c in driver.calls] == ["connect"]  # no move was sent
    with pytest.raises(ValueError, match=r"'approach_speed_m_s': expected in \(0, max_speed_m_s=0\.25\]"):
        ScoutFrankaConfig(approach_speed_m_s=0.5)


def test_nothing_moves_without_connect_and_an_interrupt_stops_the_arm(tmp_path: Path) -> None:
    world = FakeWorld(0.0)
    robot, driver, camera = hardware_robot(tmp_path, world, driver=FakeDriver(world, interrupt_on_move=3))
    with pytest.raises(NotConnectedError):
        robot.start_episode(seed=0)
    with pytest.raises(NotConnectedError):
        robot.send_action({"x": 0.0, "y": 0.0, "z": 0.02})
    with pytest.raises(NotConnectedError):  # the backend itself refuses too
        robot.backend.attempt(np.zeros(3), [])
    assert driver.calls == [] and camera.calls == []
    robot.connect()
    robot.start_episode(seed=0)
    with pytest.raises(KeyboardInterrupt):
        robot.send_action({"x": 0.0, "y": 0.0, "z": 0.02})
    assert [c[0] for c in driver.calls] == ["connect", "move_to", "move_to", "grasp", "move_to", "stop"]
    # disconnect stops first, and still closes the driver and the camera when stopping fails
    driver.fail_stop = True
    with pytest.raises(RuntimeError, match="stop failed"):
        robot.disconnect()
    assert [c[0] for c in driver.calls[-2:]] == ["stop", "disconnect"] and camera.calls[-1] == "disconnect"
    assert not robot.is_connected


def test_missing_stale_or_empty_camera_frames_are_errors(tmp_path: Path) -> None:
    world = FakeWorld(0.0)
    good = world.depth_frame()
    stale = DepthFrame(good.depth_m, FX_PX, FX_PX, WIDTH_PX / 2, HEIGHT_PX / 2, timestamp_s=world.time_s - 1.0)
    empty = DepthFrame(np.zeros_like(good.depth_m), FX_PX, FX_PX, WIDTH_PX / 2, HEIGHT_PX / 2, world.time_s)
    for frame, message in ((None, "delivered no frame"), (stale, r"1\.050 s old, older than camera_max_age_s=0\.2"),
                           (empty, "no object point in the workspace")):
        robot, _, _ = hardware_robot(tmp_path, world, camera=FakeCamera(world, frames=[frame]))
        robot.connect()
        with pytest.raises(CameraError, match=message):
            robot.start_episode(seed=0)


def test_the_hardware_driver_names_the_extra_and_needs_extrinsics(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "panda_py", None)  # as if panda-python were not installed
    with pytest.raises(ImportError, match=r"pip install 'lerobot_policy_scout\[franka\]'"):
        PandaPyDriver("172.16.0.2").connect()
    robot = ScoutFranka(ScoutFrankaConfig(backend="hardware"))
    with pytest.raises(ValueError, match="robot config 'extrinsics_path'"):
        robot.connect()
    assert not robot.is_connected


# ------------------------------------------------------------------ recording and the stock eval


def test_scout_record_writes_a_recording_that_replays_and_converts(tmp_path: Path, monkeypatch) -> None:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from lerobot_scout.robots.record import main

    out = tmp_path / "rec"
    monkeypatch.setattr(sys, "argv", ["scout-record", "--robot.backend=sim", f"--robot.num_points={NUM_POINTS}",
                                      "--hidden_params_m=[0.05]", "--grid_spacing_m=0.2", f"--output_dir={out}",
                                      f"--dataset_root={tmp_path / 'data'}"])
    main()
    _, episodes = load_recording(out)
    episode = episodes[0].episode
    assert episode.length >= 3 and episode.hidden_param[0] == pytest.approx(0.05)
    # the frame after each attempt holds the executed action; the last attempt's is in the final observation
    np.testing.assert_array_equal(episode.state[1:, :3], episode.action[:-1])
    np.testing.assert_array_equal(episodes[0].final_state[:3], episode.action[-1])
    dataset = LeRobotDataset("local/data", root=tmp_path / "data")
    assert dataset.num_frames == episode.length
    np.testing.assert_allclose(dataset[1]["action"].numpy(), episode.action[1])


def test_recording_stores_the_executed_action_not_the_command(recorded: list) -> None:
    """Recording from a nearest-replay robot: each frame's action is the served (executed) recorded attempt."""
    from lerobot_scout.robots.record import RecordConfig, record_episode

    config = ScoutFrankaConfig(recording_dir=SAMPLE, num_points=NUM_POINTS, replay_mode="nearest",
                               nearest_tolerance_m=0.05)
    robot = ScoutFranka(config)
    robot.connect()
    settings = RecordConfig(robot=config, output_dir=Path("unused"), hidden_params_m=[0.0], grid_spacing_m=0.1)
    episode, _, final_state = record_episode(robot, settings, 0, hidden_param=None, seed=3, policy=None)
    robot.disconnect()
    served = recorded[0].episode.action
    commands = bar_grid_actions(recorded[0].episode.environment_state[0, 0, robot._point_index], "pick_bar", 0.1, 0.02)
    assert episode.length == len(commands)
    for executed, command in zip(episode.action, commands):
        assert any(np.array_equal(executed, row) for row in served) and not np.array_equal(executed, command)
    np.testing.assert_array_equal(final_state[:3], episode.action[-1])


def test_recording_with_policy_actions_stops_at_the_first_success(tmp_path: Path) -> None:
    from test_lerobot_eval import NUM_POINTS as POLICY_POINTS, trivial_checkpoint

    from lerobot_scout.robots.record import PolicyActions, RecordConfig, record_episode

    checkpoint = trivial_checkpoint(tmp_path / "policy", action_dim=3)
    config = ScoutFrankaConfig(recording_dir=SAMPLE, num_points=POLICY_POINTS, replay_mode="nearest",
                               nearest_tolerance_m=1.0)  # serve whatever is nearest to the untrained policy
    robot = ScoutFranka(config)
    robot.connect()
    settings = RecordConfig(robot=config, output_dir=Path("unused"), hidden_params_m=[0.0], actions="policy",
                            policy_path=checkpoint, max_attempts=4)
    episode, _, _ = record_episode(robot, settings, 2, None, 0, PolicyActions(checkpoint, POLICY_POINTS))
    robot.disconnect()
    successes = episode.success.tolist()
    assert 2 <= episode.length <= 4 and (True not in successes[:-1][1:]) and (successes[-1] or episode.length == 4)


def test_keyboard_confirmation(monkeypatch) -> None:
    from lerobot_scout.robots.record import confirm_action

    answers = iter(["", "s", "1 2", "0.1 0.2 0.03", "q"])
    monkeypatch.setattr("builtins.input", lambda prompt: next(answers))
    action = np.array([0.0, 0.1, 0.02], np.float32)
    assert confirm_action(action, ["x", "y", "z"]) is action
    assert confirm_action(action, ["x", "y", "z"]) is None
    np.testing.assert_allclose(confirm_action(action, ["x", "y", "z"]), [0.1, 0.2, 0.03])  # "1 2" is re-asked
    with pytest.raises(KeyboardInterrupt):
        confirm_action(action, ["x", "y", "z"])


def test_scout_record_user_errors_are_one_line_and_exit_2(tmp_path: Path, monkeypatch, capsys) -> None:
    from lerobot_scout.robots.record import main

    for args, message in ((["--actions=keyboard"], "'actions': expected one of ['grid', 'policy'], got 'keyboard'"),
                          (["--robot.max_speed_m_s=3.0"], "'max_speed_m_s': expected in (0, 1.7] m/s"),
                          ([], "'hidden_params_m': give one hidden value per episode")):
        monkeypatch.setattr(sys, "argv", ["scout-record", f"--output_dir={tmp_path / 'x'}", *args])
        with pytest.raises(SystemExit) as exit_info:
            main()
        stderr = capsys.readouterr().err
        assert exit_info.value.code == 2 and message in stderr and len(stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_stock_lerobot_eval_on_the_shipped_recording_counts_attempts_exactly(tmp_path: Path, recorded: list) -> None:
    """A tiny SCOUT from stock lerobot-train (on the first frames of the recording, 64 of its points), evaluated by
    stock lerobot-eval on the shipped recording in recorded mode: every episode needs exactly the recorded attempts
    to its first success, counted from the per-attempt log."""
    from lerobot_scout.converters.lerobot_writer import write_dataset
    from lerobot_scout.converters.rollout_format import ARRAY_KEYS

    from test_lerobot_cli import run_cli

    frames = slice(0, 6)
    small = [replace(r.episode, **{k: getattr(r.episode, k)[frames] for k in ARRAY_KEYS}) for r in recorded[:2]]
    small = [replace(e, environment_state=e.environment_state[:, :, :NUM_POINTS]) for e in small]
    dataset = write_dataset(small, tmp_path / "data", "local/franka", NUM_POINTS, 3, progress=False)
    run_cli(str(BIN / "lerobot-train"), "--policy.type=scout", f"--policy.num_points={NUM_POINTS}",
            "--policy.history_length=2", "--policy.num_groups=8", "--policy.group_size=8", "--policy.device=cpu",
            "--policy.push_to_hub=false", "--dataset.repo_id=local/franka", f"--dataset.root={dataset}",
            "--steps=2", "--save_freq=2", "--log_freq=1", "--batch_size=4", "--num_workers=0",
            f"--output_dir={tmp_path / 'train'}", cwd=tmp_path)
    checkpoint = tmp_path / "train" / "checkpoints" / "last" / "pretrained_model"
    log_dir, out = tmp_path / "attempts", tmp_path / "eval"
    n = len(recorded)
    run_cli(str(BIN / "lerobot-eval"), f"--policy.path={checkpoint}", "--env.type=scout_franka",
            f"--env.robot.recording_dir={SAMPLE}", f"--env.robot.num_points={NUM_POINTS}", "--env.robot.replay_mode=recorded",
            "--env.max_attempts=40", f"--env.attempt_log_dir={log_dir}", f"--eval.n_episodes={n}",
            f"--eval.batch_size={n}", "--seed=0", "--policy.device=cpu", f"--output_dir={out}", cwd=tmp_path)
    records = read_attempt_log(log_dir)
    assert [r.seed for r in records] == list(range(n))
    attempts, successes = count_episodes(records, max_attempts=40)
    expected = [int(np.flatnonzero(r.episode.success)[0]) + 1 for r in recorded]  # seed i -> recorded episode i
    assert attempts.tolist() == expected and successes.all()
    assert [r.hidden_param for r in records] == pytest.approx([float(r.episode.hidden_param[0]) for r in recorded])
    metrics = json.loads((out / "eval_info.json").read_text())["per_task"][0]["metrics"]
    assert metrics["successes"] == [True] * n
    # the belief probe's q: q0 before the first attempt of every episode, then adapted to each episode's history
    beliefs = belief_trajectories(checkpoint, log_dir, [0, 1], NUM_POINTS)
    assert [len(beliefs[s]) for s in (0, 1)] == expected[:2]
    np.testing.assert_array_equal(beliefs[0][0], beliefs[1][0])
    assert not np.allclose(beliefs[0][2], beliefs[0][0]) and not np.allclose(beliefs[0][2], beliefs[1][2])


def test_linear_probe_reads_a_linear_code_and_not_noise() -> None:
    rng = np.random.default_rng(0)
    targets = rng.uniform(-1, 1, 20)
    code = np.c_[targets, rng.normal(size=(20, 5))] @ rng.normal(size=(6, 8)) + 0.01 * rng.normal(size=(20, 8))
    assert linear_probe_r2(code, targets) > 0.9
    assert linear_probe_r2(rng.normal(size=(20, 8)), targets) < 0.3
    rows = probe_by_attempt({s: np.stack([np.zeros(8), code[s]]) for s in range(20)}, dict(enumerate(targets)))
    assert [r[:2] for r in rows] == [(1, 20), (2, 20)] and rows[0][2] <= 0.0 < 0.9 < rows[1][2]


def test_attempts_per_hidden_value_from_records() -> None:
    records = [EpisodeRecord(0, [False, True], 0.1), EpisodeRecord(1, [True], 0.1), EpisodeRecord(2, [False] * 3, -0.2)]
    table = attempts_by_hidden_value(records, max_attempts=3)
    assert list(table) == [-0.2, 0.1]
    assert table[0.1][0].tolist() == [2, 1] and table[-0.2][0].tolist() == [3] and not table[-0.2][1].any()


def test_task_frame_from_two_touched_points() -> None:
    yawed = base_T_task_from_touched_points([0.5, 0.1, 0.01], [0.5 + 0.2 * math.cos(0.3), 0.1 + 0.2 * math.sin(0.3),
                                                              0.012])
    np.testing.assert_allclose(yawed[:3, 3], [0.5, 0.1, 0.01])
    np.testing.assert_allclose(yawed[:3, 0], [math.cos(0.3), math.sin(0.3), 0.0], atol=1e-12)
    np.testing.assert_allclose(yawed[:3, 1], [-math.sin(0.3), math.cos(0.3), 0.0], atol=1e-12)  # right-handed
    np.testing.assert_allclose(yawed[:3, 2], [0.0, 0.0, 1.0])
