"""`--robot.type=scout_franka`: a Franka Panda (Franka Hand, ZED depth camera) behind the SCOUT interaction contract.

All positions are in the *task frame*: origin on the table surface at the middle of the workspace, z up, metres;
the frame the simulated tasks and their clouds use, so a checkpoint trained in simulation reads real clouds the
same way. The hardware backend maps it to the robot base with `base_T_task` from the extrinsics file.

Backends (`backend`):
- `replay`: serves a recording made by `scout-record` (`recording_dir`); `replay_mode=recorded` plays it back
  attempt by attempt whatever is commanded, `replay_mode=nearest` serves the recorded attempt nearest to the
  command (within `nearest_tolerance_m`), so a policy runs closed loop on recorded data.
- `sim`: the MuJoCo task stands in for the robot (noisy clouds); used to make the shipped sample recording.
- `hardware`: the real arm through `panda-python` (extra `franka`) and a ZED camera (ZED SDK's `pyzed`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from lerobot.robots.config import RobotConfig

# Attempt primitive -> action dimension (a 3-D point; the door adds a unit pull/push direction).
TASK_ACTION_DIMS = {"pick_bar": 3, "push_bar": 3, "door": 6}
BACKENDS = ("replay", "sim", "hardware")
REPLAY_MODES = ("recorded", "nearest")
PANDA_MAX_CARTESIAN_SPEED_M_S = 1.7  # Franka's Cartesian translation limit; `max_speed_m_s` may not exceed it


def _choice_error(key: str, value: str, choices) -> ValueError:
    return ValueError(f"robot config '{key}': expected one of {list(choices)}, got {value!r}")


@RobotConfig.register_subclass("scout_franka")
@dataclass
class ScoutFrankaConfig(RobotConfig):
    task: str = "pick_bar"
    backend: str = "replay"
    num_points: int = 256  # N of the observation; replay draws N of the recorded points (N <= recorded N)

    # replay backend
    recording_dir: Path | None = None
    replay_mode: str = "recorded"
    nearest_tolerance_m: float = 0.03

    # sim backend (the MuJoCo task as a stand-in robot)
    sim_point_noise_std_m: float = 0.002
    sim_seed: int = 0  # the instance's visible randomisation (bar size and pose) is drawn from this seed

    # safety limits, checked before anything is sent
    workspace_min_m: list[float] = field(default_factory=lambda: [-0.45, -0.35, 0.0])
    workspace_max_m: list[float] = field(default_factory=lambda: [0.45, 0.35, 0.45])
    max_speed_m_s: float = 0.25

    # attempt primitives
    approach_height_m: float = 0.12  # free-space waypoint above the first contact point
    approach_speed_m_s: float = 0.2
    contact_speed_m_s: float = 0.05  # the last centimetres to the object, pushes and strokes
    lift_height_m: float = 0.25
    lift_speed_m_s: float = 0.1
    hold_duration_s: float = 1.0
    grasp_force_n: float = 40.0
    gripper_speed_m_s: float = 0.05
    push_standoff_m: float = 0.06
    push_distance_m: float = 0.06
    door_standoff_m: float = 0.05
    door_stroke_m: float = 0.1

    # success judged from the clouds on hardware (the same tolerances as the simulated tasks)
    pitch_tolerance_rad: float = 0.01
    min_translation_m: float = 0.04
    yaw_tolerance_rad: float = 0.05

    # hardware backend
    robot_ip: str = "172.16.0.2"
    extrinsics_path: Path | None = None  # JSON with 4x4 `base_T_camera` and `base_T_task` (docs/real_robot.md)
    camera_serial: int | None = None
    camera_max_age_s: float = 0.2  # an older depth frame is an error, never a stale cloud
    table_clearance_m: float = 0.004  # points lower than this above the table are table, not object
    cluster_radius_m: float = 0.01  # object segmentation: the largest cluster of points this close

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.task not in TASK_ACTION_DIMS:
            raise _choice_error("task", self.task, TASK_ACTION_DIMS)
        if self.backend not in BACKENDS:
            raise _choice_error("backend", self.backend, BACKENDS)
        if self.replay_mode not in REPLAY_MODES:
            raise _choice_error("replay_mode", self.replay_mode, REPLAY_MODES)
        if self.num_points < 1:
            raise ValueError(f"robot config 'num_points': expected >= 1, got {self.num_points}")
        if self.nearest_tolerance_m <= 0:
            raise ValueError(f"robot config 'nearest_tolerance_m': expected > 0 m, got {self.nearest_tolerance_m}")
        for key in ("workspace_min_m", "workspace_max_m"):
            if len(getattr(self, key)) != 3:
                raise ValueError(f"robot config '{key}': expected 3 values (x, y, z in m), got {getattr(self, key)}")
        for axis, (low, high) in enumerate(zip(self.workspace_min_m, self.workspace_max_m)):
            if not low < high:
                raise ValueError(f"robot config 'workspace_min_m'/'workspace_max_m': axis {'xyz'[axis]} needs "
                                 f"min < max, got {low} >= {high}")
        if not 0 < self.max_speed_m_s <= PANDA_MAX_CARTESIAN_SPEED_M_S:
            raise ValueError(f"robot config 'max_speed_m_s': expected in (0, {PANDA_MAX_CARTESIAN_SPEED_M_S}] m/s "
                             f"(the Panda's Cartesian limit), got {self.max_speed_m_s}")
        for key in ("approach_speed_m_s", "contact_speed_m_s", "lift_speed_m_s", "gripper_speed_m_s"):
            speed = getattr(self, key)
            if not 0 < speed <= self.max_speed_m_s:
                raise ValueError(f"robot config '{key}': expected in (0, max_speed_m_s={self.max_speed_m_s}] m/s "
                                 f"(the speed limit), got {speed}")

    @property
    def action_dim(self) -> int:
        return TASK_ACTION_DIMS[self.task]
