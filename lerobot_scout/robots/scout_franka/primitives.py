"""Attempt primitives: one SCOUT action -> the whole, checked list of arm steps of one attempt.

A plan is built and checked against the workspace box and the speed limit *before* anything is sent, so a refused
action leaves the arm untouched. Poses are in the task frame (see `config_scout_franka`); the hand points down and
`yaw_rad` turns it about the vertical, with the Franka Hand's fingers closing along the hand's y axis.

- Pick Bar: approach above the grasp point, descend, grasp, lift, hold, observe (the held bar's tilt is the outcome),
  place back, release, retreat.
- Push Bar: approach above a start point `push_standoff_m` behind the contact point (against the bar's forward
  normal), descend, push until `push_distance_m` past the contact point, retreat, observe.
- Door: approach `door_standoff_m` off the panel along its normal, touch, suction on, stroke `door_stroke_m` along
  the commanded direction, hold, observe, suction off, retreat.

The success judges read the same clouds the policy sees (the simulated tasks' tolerances by default).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lerobot_scout.robots.scout_franka.config_scout_franka import ScoutFrankaConfig


class ActionRefused(ValueError):
    """An action or one of its waypoints is outside a safety limit; nothing was sent to the robot."""


@dataclass(frozen=True)
class Move:
    """Blocking straight-line Cartesian move of the hand to `position_m` (task frame) at `speed_m_s`."""

    name: str
    position_m: tuple[float, float, float]
    yaw_rad: float
    speed_m_s: float


@dataclass(frozen=True)
class Grasp:
    force_n: float
    speed_m_s: float


@dataclass(frozen=True)
class Release:
    speed_m_s: float


@dataclass(frozen=True)
class Suction:
    on: bool


@dataclass(frozen=True)
class Hold:
    duration_s: float


@dataclass(frozen=True)
class Observe:
    """Capture the outcome cloud here."""


Step = Move | Grasp | Release | Suction | Hold | Observe


def principal_axis(points: np.ndarray) -> np.ndarray:
    """Unit direction of largest spread of a cloud (sign: +x, then +y, then +z first)."""
    centred = np.asarray(points, dtype=np.float64) - np.mean(points, axis=0)
    axis = np.linalg.svd(centred, full_matrices=False)[2][0]
    for component in axis:
        if abs(component) > 1e-9:
            return axis if component > 0 else -axis
    return axis


def bar_yaw_rad(points: np.ndarray) -> float:
    """Yaw of a lying bar's axis in (-pi/2, pi/2], from the horizontal spread of its cloud."""
    axis = principal_axis(np.asarray(points)[:, :2])
    return math.atan2(axis[1], axis[0])


def forward_normal(points: np.ndarray) -> np.ndarray:
    """The bar's horizontal normal that points along +y of the task frame (away from a camera in front)."""
    yaw = bar_yaw_rad(points)
    normal = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    return normal if normal[1] >= 0 else -normal


def surface_normal(points: np.ndarray, near_m: np.ndarray, radius_m: float = 0.03) -> np.ndarray:
    """Normal of the surface around `near_m` (least-spread direction of the points within `radius_m`)."""
    points = np.asarray(points, dtype=np.float64)
    local = points[np.linalg.norm(points - near_m, axis=1) < radius_m]
    if len(local) < 3:
        raise ActionRefused(f"door action: fewer than 3 scene points within {radius_m} m of the commanded point "
                            f"{np.round(near_m, 3).tolist()}; the point is not on the panel")
    normal = np.linalg.svd(local - local.mean(axis=0), full_matrices=False)[2][-1]
    return normal / np.linalg.norm(normal)


def plan_attempt(config: ScoutFrankaConfig, action: np.ndarray, scene_points: np.ndarray,
                 viewpoint_m: np.ndarray | None = None) -> list[Step]:
    """The steps of one attempt of `config.task` for `action`, given the current scene cloud (task frame).

    The door is approached from the side of the panel that faces `viewpoint_m` (the camera: the cloud shows that
    face); without one, from the side the stroke leaves (a push)."""
    action = np.asarray(action, dtype=np.float64)
    point = action[:3]
    up = np.array([0.0, 0.0, 1.0])
    yaw = bar_yaw_rad(scene_points) if config.task != "door" else 0.0
    if config.task == "pick_bar":
        above = point + config.approach_height_m * up
        return [
            Move("approach", tuple(above), yaw, config.approach_speed_m_s),
            Move("descend", tuple(point), yaw, config.contact_speed_m_s),
            Grasp(config.grasp_force_n, config.gripper_speed_m_s),
            Move("lift", tuple(point + config.lift_height_m * up), yaw, config.lift_speed_m_s),
            Hold(config.hold_duration_s),
            Observe(),
            Move("place", tuple(point), yaw, config.lift_speed_m_s),
            Release(config.gripper_speed_m_s),
            Move("retreat", tuple(above), yaw, config.approach_speed_m_s),
        ]
    if config.task == "push_bar":
        direction = forward_normal(scene_points)
        start = point - config.push_standoff_m * direction
        end = point + config.push_distance_m * direction
        return [
            Move("approach", tuple(start + config.approach_height_m * up), yaw, config.approach_speed_m_s),
            Move("descend", tuple(start), yaw, config.contact_speed_m_s),
            Move("push", tuple(end), yaw, config.contact_speed_m_s),
            Move("retreat", tuple(end + config.approach_height_m * up), yaw, config.approach_speed_m_s),
            Observe(),
        ]
    direction = action[3:] / max(np.linalg.norm(action[3:]), 1e-9)
    normal = surface_normal(scene_points, point)
    towards = -direction if viewpoint_m is None else np.asarray(viewpoint_m) - point
    if normal @ towards < 0:
        normal = -normal
    end = point + config.door_stroke_m * direction
    return [
        Move("approach", tuple(point + config.door_standoff_m * normal), yaw, config.approach_speed_m_s),
        Move("touch", tuple(point), yaw, config.contact_speed_m_s),
        Suction(True),
        Move("stroke", tuple(end), yaw, config.contact_speed_m_s),
        Hold(config.hold_duration_s),
        Observe(),
        Suction(False),
        Move("retreat", tuple(end + config.door_standoff_m * normal), yaw, config.approach_speed_m_s),
    ]


def check_action(config: ScoutFrankaConfig, action: np.ndarray) -> None:
    """Refuse a non-finite action or a commanded point outside the workspace box, naming the limit."""
    action = np.asarray(action, dtype=np.float64)
    if action.shape != (config.action_dim,):
        raise ActionRefused(f"action must have {config.action_dim} values for task {config.task!r}, "
                            f"got shape {action.shape}; nothing was sent")
    if not np.isfinite(action).all():
        raise ActionRefused(f"action contains NaN or inf: {action.tolist()}; nothing was sent")
    _check_in_workspace(config, "action", action[:3])


def check_plan(config: ScoutFrankaConfig, plan: list[Step]) -> None:
    """Refuse a plan with a waypoint outside the workspace box or a move faster than `max_speed_m_s`."""
    for step in plan:
        if isinstance(step, Move):
            _check_in_workspace(config, f"the {step.name!r} waypoint of", np.asarray(step.position_m))
            if not 0 < step.speed_m_s <= config.max_speed_m_s:
                raise ActionRefused(f"the {step.name!r} move at {step.speed_m_s} m/s exceeds the speed limit "
                                    f"max_speed_m_s={config.max_speed_m_s}; nothing was sent")


def _check_in_workspace(config: ScoutFrankaConfig, what: str, position_m: np.ndarray) -> None:
    for axis, value in enumerate(position_m):
        low, high = config.workspace_min_m[axis], config.workspace_max_m[axis]
        if value < low:
            raise ActionRefused(f"{what} {'xyz'[axis]}={value:.3f} m is below workspace_min_m[{axis}]={low} m; "
                                "nothing was sent")
        if value > high:
            raise ActionRefused(f"{what} {'xyz'[axis]}={value:.3f} m is above workspace_max_m[{axis}]={high} m; "
                                "nothing was sent")


def pick_bar_succeeded(config: ScoutFrankaConfig, scene_points: np.ndarray, outcome_points: np.ndarray) -> bool:
    """Lifted (by more than half of `lift_height_m`) and level (|pitch| < `pitch_tolerance_rad`) while held."""
    lift_m = float(np.median(outcome_points[:, 2]) - np.median(scene_points[:, 2]))
    pitch_rad = math.asin(min(1.0, abs(float(principal_axis(outcome_points)[2]))))
    return lift_m > 0.5 * config.lift_height_m and pitch_rad < config.pitch_tolerance_rad


def push_bar_succeeded(config: ScoutFrankaConfig, scene_points: np.ndarray, outcome_points: np.ndarray) -> bool:
    """Moved forward by more than `min_translation_m` while turning less than `yaw_tolerance_rad`."""
    translation_m = float((outcome_points.mean(axis=0) - scene_points.mean(axis=0)) @ forward_normal(scene_points))
    turn = bar_yaw_rad(outcome_points) - bar_yaw_rad(scene_points)
    turn = (turn + math.pi / 2.0) % math.pi - math.pi / 2.0  # a bar has no head
    return translation_m > config.min_translation_m and abs(turn) < config.yaw_tolerance_rad
