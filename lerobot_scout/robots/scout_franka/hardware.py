"""The `hardware` backend: a Franka Panda through `panda-python` and a ZED depth camera, behind `ArmDriver` /
`DepthCamera` (tests drive it with a fake driver that records the calls; only the library calls are untested).

Safety: nothing moves before `connect()`; every attempt stops the arm on any exception or Ctrl-C inside it;
`disconnect()` always stops the arm first; a missing or stale depth frame, or one without object points, is an
error (`CameraError`), never a zero cloud. `panda-python` (the extra `franka`, PyPI wheels with libfranka 0.9.2,
the last libfranka for the Panda) and `pyzed` (ships with the ZED SDK) are imported only on `connect()`.
"""

from __future__ import annotations

import json
import logging
import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from lerobot_scout.robots.scout_franka.backend import AttemptBackend, AttemptResult
from lerobot_scout.robots.scout_franka.config_scout_franka import PANDA_MAX_CARTESIAN_SPEED_M_S, ScoutFrankaConfig
from lerobot_scout.robots.scout_franka.driver import (ArmDriver, CameraError, DepthCamera, DepthFrame, object_cloud,
                                                      transform_points)
from lerobot_scout.robots.scout_franka.primitives import (Grasp, Hold, Move, Observe, Release, Step, Suction,
                                                          pick_bar_succeeded, push_bar_succeeded)

logger = logging.getLogger(__name__)

FRANKA_EXTRA = "pip install 'lerobot_policy_scout[franka]'"


def load_extrinsics(path: Path | None) -> tuple[np.ndarray, np.ndarray]:
    """(base_T_camera, base_T_task) 4x4 from the calibration JSON; the task frame's z must be the base's."""
    if path is None:
        raise ValueError("robot config 'extrinsics_path': the hardware backend needs the camera and table "
                         "calibration (JSON with 4x4 'base_T_camera' and 'base_T_task', docs/real_robot.md), got None")
    data = json.loads(Path(path).read_text())
    transforms = []
    for key in ("base_T_camera", "base_T_task"):
        matrix = np.asarray(data.get(key), dtype=np.float64)
        if matrix.shape != (4, 4) or not np.allclose(matrix[3], [0, 0, 0, 1]):
            raise ValueError(f"{path}: key '{key}': expected a 4x4 homogeneous transform, got {data.get(key)!r}")
        rotation = matrix[:3, :3]
        if not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-4):
            raise ValueError(f"{path}: key '{key}': the rotation part is not orthonormal")
        transforms.append(matrix)
    if not math.isclose(transforms[1][2, 2], 1.0, abs_tol=1e-3):
        raise ValueError(f"{path}: key 'base_T_task': the task frame's z must be vertical (table level), "
                         f"got z axis {transforms[1][:3, 2].round(4).tolist()} in the base frame")
    return transforms[0], transforms[1]


def base_T_task_from_touched_points(origin_m: np.ndarray, x_axis_point_m: np.ndarray) -> np.ndarray:
    """The task frame from two points touched with the fingertips on the table (base frame): its origin (the middle
    of the workspace) and a point along its +x axis; z is the base's vertical, so the table must be level."""
    origin_m, x_axis_point_m = np.asarray(origin_m, dtype=float), np.asarray(x_axis_point_m, dtype=float)
    x_axis = np.append((x_axis_point_m - origin_m)[:2], 0.0)
    if np.linalg.norm(x_axis) < 0.05:
        raise ValueError("the two touched points must be at least 5 cm apart horizontally")
    x_axis /= np.linalg.norm(x_axis)
    transform = np.eye(4)
    transform[:3, :3] = np.stack([x_axis, np.cross([0.0, 0.0, 1.0], x_axis), [0.0, 0.0, 1.0]], axis=1)
    transform[:3, 3] = origin_m
    return transform


class HardwareBackend(AttemptBackend):
    def __init__(self, config: ScoutFrankaConfig, driver: ArmDriver | None = None, camera: DepthCamera | None = None,
                 clock: Callable[[], float] = time.time, sleep: Callable[[float], None] = time.sleep) -> None:
        self.config = config
        self.driver, self.camera = driver, camera
        self._clock, self._sleep = clock, sleep
        self._connected = False
        self._scene: np.ndarray | None = None
        self._hidden_param = float("nan")
        self.base_T_camera = self.base_T_task = self.task_T_base = np.eye(4)

    @property
    def is_connected(self) -> bool:
        return self._connected

    def connect(self) -> None:
        if self.config.task == "door":
            raise ValueError("robot config 'task': the hardware backend runs 'pick_bar' and 'push_bar'; the door's "
                             "outcome is a per-point flow, which needs point tracking this backend does not have")
        self.base_T_camera, self.base_T_task = load_extrinsics(self.config.extrinsics_path)
        self.task_T_base = np.linalg.inv(self.base_T_task)
        self.viewpoint_m = (self.task_T_base @ self.base_T_camera)[:3, 3]
        if self.driver is None:
            self.driver = PandaPyDriver(self.config.robot_ip)
        if self.camera is None:
            self.camera = ZedCamera(self.config.camera_serial)
        self.driver.connect()
        try:
            self.camera.connect()
        except BaseException:
            self._stop_and_close_driver()
            raise
        self._connected = True

    def disconnect(self) -> None:
        """Stop the arm, then close the driver and the camera (each even if an earlier one fails)."""
        if self.driver is None:
            return
        try:
            self._stop_and_close_driver()
        finally:
            self._connected = False
            if self.camera is not None:
                self.camera.disconnect()

    def _stop_and_close_driver(self) -> None:
        try:
            self.driver.stop()
        finally:
            self.driver.disconnect()

    def capture_cloud(self) -> np.ndarray:
        """The object's cloud in the task frame from a fresh depth frame (`CameraError` if none or stale)."""
        frame: DepthFrame | None = self.camera.read()
        if frame is None:
            raise CameraError("the depth camera delivered no frame")
        age_s = self._clock() - frame.timestamp_s
        if age_s > self.config.camera_max_age_s:
            raise CameraError(f"the depth frame is {age_s:.3f} s old, older than camera_max_age_s="
                              f"{self.config.camera_max_age_s} s")
        return object_cloud(frame, self.base_T_camera, self.task_T_base, self.config.workspace_min_m,
                            self.config.workspace_max_m, self.config.table_clearance_m, self.config.cluster_radius_m)

    def start_episode(self, episode_index: int | None, hidden_param: float | None) -> tuple[np.ndarray, float]:
        self.require_connected()
        self._scene = self.capture_cloud()
        self._hidden_param = float("nan") if hidden_param is None else float(hidden_param)
        return self._scene, self._hidden_param

    def attempt(self, action: np.ndarray, plan: list[Step]) -> AttemptResult:
        self.require_connected()
        outcome = None
        yaw_offset = math.atan2(self.base_T_task[1, 0], self.base_T_task[0, 0])
        try:
            for step in plan:
                if isinstance(step, Move):
                    position = transform_points(self.base_T_task, np.asarray(step.position_m)[None])[0]
                    self.driver.move_to(position, step.yaw_rad + yaw_offset, step.speed_m_s)
                elif isinstance(step, Grasp):
                    self.driver.grasp(step.force_n, step.speed_m_s)
                elif isinstance(step, Release):
                    self.driver.release(step.speed_m_s)
                elif isinstance(step, Suction):
                    self.driver.set_suction(step.on)
                elif isinstance(step, Hold):
                    self._sleep(step.duration_s)
                elif isinstance(step, Observe):
                    outcome = self.capture_cloud()
        except BaseException:
            logger.error("attempt interrupted: stopping the arm")
            self.driver.stop()
            raise
        scene_before, self._scene = self._scene, self.capture_cloud()
        judge = pick_bar_succeeded if self.config.task == "pick_bar" else push_bar_succeeded
        return AttemptResult(executed_action=np.asarray(action, dtype=np.float32).copy(), outcome=outcome,
                             scene=self._scene, is_success=judge(self.config, scene_before, outcome),
                             hidden_param=self._hidden_param)


class PandaPyDriver(ArmDriver):
    """Franka Emika Panda + Franka Hand through panda-python (`panda_py`)."""

    def __init__(self, robot_ip: str) -> None:
        self.robot_ip = robot_ip
        self._panda = self._gripper = None

    def connect(self) -> None:
        try:
            import panda_py
            from panda_py import libfranka
        except ImportError as error:
            raise ImportError(f"the scout_franka hardware backend needs panda-python: {FRANKA_EXTRA}") from error
        self._panda = panda_py.Panda(self.robot_ip)
        self._gripper = libfranka.Gripper(self.robot_ip)

    def disconnect(self) -> None:
        self._panda = self._gripper = None

    def stop(self) -> None:
        for stop in (lambda: self._panda.get_robot().stop(), lambda: self._gripper.stop()):
            try:
                stop()
            except Exception:  # noqa: BLE001 (stopping must go on to the next device)
                logger.exception("stopping failed")

    def move_to(self, position_m: np.ndarray, yaw_rad: float, speed_m_s: float) -> None:
        # hand down (rotation by pi about x) turned by yaw about z; panda-py quaternions are (x, y, z, w)
        orientation = np.array([math.cos(yaw_rad / 2.0), math.sin(yaw_rad / 2.0), 0.0, 0.0])
        if not self._panda.move_to_pose(np.asarray(position_m, dtype=np.float64), orientation,
                                        speed_factor=speed_m_s / PANDA_MAX_CARTESIAN_SPEED_M_S):
            raise RuntimeError(f"the Panda did not reach {np.round(position_m, 4).tolist()}")

    def grasp(self, force_n: float, speed_m_s: float) -> bool:
        return bool(self._gripper.grasp(0.0, speed_m_s, force_n, epsilon_inner=0.005, epsilon_outer=0.1))

    def release(self, speed_m_s: float) -> None:
        self._gripper.move(0.08, speed_m_s)


class ZedCamera(DepthCamera):
    """Stereolabs ZED depth (left camera, metres) through `pyzed`, which the ZED SDK installs."""

    def __init__(self, serial: int | None) -> None:
        self.serial = serial
        self._camera = None

    def connect(self) -> None:
        try:
            import pyzed.sl as sl
        except ImportError as error:
            raise ImportError("the ZED camera needs pyzed, which ships with the ZED SDK (not PyPI): run the SDK's "
                              "get_python_api.py") from error
        self._sl = sl
        init = sl.InitParameters(depth_mode=sl.DEPTH_MODE.NEURAL, coordinate_units=sl.UNIT.METER)
        if self.serial is not None:
            init.set_from_serial_number(self.serial)
        self._camera = sl.Camera()
        status = self._camera.open(init)
        if status != sl.ERROR_CODE.SUCCESS:
            raise CameraError(f"cannot open the ZED camera: {status}")

    def disconnect(self) -> None:
        if self._camera is not None:
            self._camera.close()
        self._camera = None

    def read(self) -> DepthFrame | None:
        sl = self._sl
        if self._camera.grab() != sl.ERROR_CODE.SUCCESS:
            return None
        depth = sl.Mat()
        self._camera.retrieve_measure(depth, sl.MEASURE.DEPTH)
        left = self._camera.get_camera_information().camera_configuration.calibration_parameters.left_cam
        timestamp_s = self._camera.get_timestamp(sl.TIME_REFERENCE.IMAGE).get_nanoseconds() * 1e-9
        return DepthFrame(np.array(depth.get_data(), dtype=np.float32), left.fx, left.fy, left.cx, left.cy,
                          timestamp_s)
