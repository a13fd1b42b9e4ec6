"""Ambiguous Door: open a door whose opening mode is hidden (the FlowBotHD / HAVE setting, with MuJoCo doors).

Every episode draws a new door (seeded): width, height, thickness, hinge side, an optional handle and one of four
hidden modes {pull, push} x {hinge left, hinge right}. Push and pull doors look identical: the mode is only the
sign of the hinge axis, whose joint range lets the door swing towards the camera (pull) or away from it (push).
A handle, when present, sits near the latch edge (opposite the hinge), so it reveals the hinge side and leaves
only push/pull ambiguous, as with real doors.

One `step(action)` is one suction attempt with real physics; the door keeps its state between attempts:

1. The floating suction gripper is placed `STANDOFF_M` in front of the commanded point along the door's face
   normal, on the side of the door the point is on. The standoff follows the face normal rather than the
   motion direction because a pull direction points away from the door, so "back along the direction" would put
   the gripper behind the door. A gripper that would start inside the door is not placed and the attempt does
   nothing.
2. It approaches along the normal (at most `STANDOFF_M + APPROACH_OVERSHOOT_M`) until its tip touches the door
   panel or handle; on contact the suction engages: a `connect` (ball) equality between tip and door is
   activated at the touching point, so the door can rotate under the tip.
3. The gripper servo target then moves `STROKE_M` along the commanded direction (whether or not the suction
   engaged: a tip that missed the door can still push it). The servos are force limited, so a door that
   cannot move that way (joint limit: wrong mode) holds the gripper back, and a straight stroke on a door that
   swings on an arc drags the door as far as the constraint lets it.
4. The suction releases, the gripper returns to its parking pose and the door settles (hinge damping and
   friction keep it where it was left).

Action (6-D, world frame, metres): suction point (x, y, z), then a direction. The direction is normalised inside
the env; a direction shorter than `MIN_DIRECTION_NORM` (after clipping) is replaced by `DEFAULT_DIRECTION`
(straight into the doorway) and reported as `info["action_clipped"] = True`. `agent_pos[:6]` records the executed
action, i.e. with the unit direction.

Outcome (`environment_state[1]`): the flow of the previous scene's points: each point of the previous
observation's cloud seen on the door body moves rigidly with the door's pose change; frame points have zero flow.
So `previous environment_state[0] + environment_state[1]` is where those points are after the attempt.

Success: the door is open to at least `SUCCESS_OPEN_FRACTION` of its joint range (reward 0.0, terminated; -1.0 for a failed attempt).
`info["hidden_param"]` is the mode index into `MODES`; `reset(options={"hidden_param": i})` fixes the mode
(the rest of the instance is identical for a seed), `options={"has_handle": bool}` fixes the handle.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from .base import AttemptEnv, load_asset_model

# Hidden modes, indexed by info["hidden_param"]. "Left" and "right" are as seen from the cameras (which look
# along -x): the hinge of a left-hinged door is at -y.
MODES: tuple[str, ...] = ("pull_hinge_left", "pull_hinge_right", "push_hinge_left", "push_hinge_right")

# Instance distribution.
WIDTH_RANGE_M = (0.35, 0.60)
HEIGHT_RANGE_M = (0.60, 1.00)
THICKNESS_RANGE_M = (0.02, 0.04)
HANDLE_PROBABILITY = 0.5
DOOR_DENSITY_KG_M3 = 500.0  # wood-like: 2 kg (smallest) to 12 kg (largest door)

# Fixed geometry.
DOOR_BOTTOM_Z_M = 0.1
FRAME_GAP_M = 0.004  # clearance between the door and its frame, all around
JAMB_WIDTH_M = 0.05
FRAME_DEPTH_M = 0.06
HANDLE_INSET_M = 0.06  # handle axis distance from the latch edge
HANDLE_POST_HALF_SIZE_M = (0.012, 0.006, 0.006)
HANDLE_POST_SPACING_M = 0.10
HANDLE_BAR_HALF_SIZE_M = (0.008, 0.008, 0.075)
HANDLE_BAR_STANDOFF_M = 0.03  # bar centre in front of the door face
HIDDEN_GEOM_GROUP = 4  # drawn by no camera (MjvOption hides groups 3-5 by default): where an absent handle goes
FRAME_GEOMS = ("jamb_left", "jamb_right", "head", "sill")
HANDLE_GEOMS = ("handle_post_low", "handle_post_high", "handle_bar")

# Attempt.
STANDOFF_M = 0.2
APPROACH_OVERSHOOT_M = 0.2
APPROACH_SPEED_M_S = 1.0
STROKE_M = 0.12
STROKE_SPEED_M_S = 0.3
HOLD_S = 0.1
SETTLE_S = 0.2
MIN_DIRECTION_NORM = 1e-6
DEFAULT_DIRECTION = (-1.0, 0.0, 0.0)

# Success and expert.
SUCCESS_OPEN_FRACTION = 0.9
EXPERT_RADIUS_FRACTION = 0.75  # suction point distance from the hinge, as a fraction of the width
EXPERT_HEIGHT_FRACTION = 0.7  # suction point height above the door's lower edge, as a fraction of the height

# Action box: every point the door can occupy, open or closed; any direction.
ACTION_LOW = np.array([-0.7, -0.7, 0.0, -1.0, -1.0, -1.0], dtype=np.float32)
ACTION_HIGH = np.array([0.7, 0.7, 1.3, 1.0, 1.0, 1.0], dtype=np.float32)


@dataclass(frozen=True)
class DoorInstance:
    """The visible and hidden parameters of one door."""

    width_m: float
    height_m: float
    thickness_m: float
    has_handle: bool
    mode: int  # index into MODES

    @property
    def pull(self) -> bool:
        """True if the door opens towards the camera (+x)."""
        return MODES[self.mode].startswith("pull")

    @property
    def latch_side(self) -> float:
        """+1 if the door extends towards +y from its hinge (hinge on the left), -1 otherwise."""
        return 1.0 if MODES[self.mode].endswith("left") else -1.0

    @property
    def axis_sign(self) -> float:
        """Sign of the hinge axis (along z) that makes positive joint angles open the door the right way.

        A latch-edge point (0, s * w) turned by phi about +z has x = -s * w * sin(phi), so pulling (x > 0)
        needs phi of sign -s."""
        return -self.latch_side if self.pull else self.latch_side


class AmbiguousDoorEnv(AttemptEnv):
    """Open a procedurally generated door whose push/pull and hinge side are hidden, with a suction gripper."""

    keeps_state = True
    cloud_hidden_geom_groups = (2,)  # the gripper never occludes the door

    def __init__(
        self, num_points: int = 1200, point_noise_std_m: float = 0.0, render_mode: str | None = "rgb_array"
    ) -> None:
        super().__init__(
            action_low=ACTION_LOW,
            action_high=ACTION_HIGH,
            num_points=num_points,
            point_noise_std_m=point_noise_std_m,
            render_mode=render_mode,
        )
        self.door: DoorInstance | None = None
        self._template: mujoco.MjModel | None = None
        self._pre_attempt_pose: tuple[np.ndarray, np.ndarray] | None = None

    # ------------------------------------------------------------------ instance

    def _sample_instance(self, options: dict[str, Any]) -> float:
        rng = self.np_random
        width_m = float(rng.uniform(*WIDTH_RANGE_M))
        height_m = float(rng.uniform(*HEIGHT_RANGE_M))
        thickness_m = float(rng.uniform(*THICKNESS_RANGE_M))
        # Both draws always happen, so that fixing them through `options` leaves the rest of the instance (and
        # the point sampling) identical for a seed.
        has_handle = bool(rng.random() < HANDLE_PROBABILITY)
        mode = int(rng.integers(len(MODES)))
        fixed_mode = self.hidden_param_option(options)
        if fixed_mode is not None:
            if fixed_mode not in range(len(MODES)):
                raise ValueError(f"hidden_param must be a mode index in 0..{len(MODES) - 1}, got {fixed_mode}")
            mode = int(fixed_mode)
        if options.get("has_handle") is not None:
            has_handle = bool(options["has_handle"])
        self.door = DoorInstance(width_m, height_m, thickness_m, has_handle, mode)
        return float(mode)

    def _make_model(self) -> mujoco.MjModel:
        """Write the current door into the template model in place (one compiled model and one set of renderers
        serve every instance: compiling is cheap, but a new renderer costs ~0.1 s per reset)."""
        if self._template is None:
            self._template = load_asset_model("ambiguous_door.xml")
        _write_door(self._template, self.door)
        _write_handle(self._template, self.door)
        _write_frame(self._template, self.door)
        return self._template

    def _object_geom_ids(self) -> np.ndarray:
        names = FRAME_GEOMS + ("panel",) + (HANDLE_GEOMS if self.door.has_handle else ())
        return np.array([self.geom_id(name) for name in names])

    # ------------------------------------------------------------------ state

    @property
    def open_fraction(self) -> float:
        """Door opening as a fraction of its joint range (0 closed, 1 fully open)."""
        hinge = self.model.joint("hinge")
        return float(self.data.qpos[hinge.qposadr[0]] / hinge.range[1])

    def door_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """World rotation (3, 3) and origin (3,) of the door body (its origin is on the hinge axis)."""
        body = self.data.body("door")
        return body.xmat.reshape(3, 3).copy(), body.xpos.copy()

    def _is_success(self) -> bool:
        return self.open_fraction >= SUCCESS_OPEN_FRACTION

    # ------------------------------------------------------------------ actions

    def _repair_action(self, action: np.ndarray) -> tuple[np.ndarray, bool]:
        """Normalise the direction; a (near) zero direction cannot be normalised and is replaced."""
        direction = action[3:].astype(np.float64)
        norm = float(np.linalg.norm(direction))
        if norm < MIN_DIRECTION_NORM:
            return np.concatenate([action[:3], DEFAULT_DIRECTION]).astype(np.float32), True
        return np.concatenate([action[:3], direction / norm]).astype(np.float32), False

    def expert_action(self) -> np.ndarray:
        """Suction on the front face far from the hinge, moving along the tangent of the opening arc there."""
        door = self.door
        rotation, origin = self.door_pose()
        local_point = np.array(
            [
                door.thickness_m / 2,
                door.latch_side * EXPERT_RADIUS_FRACTION * door.width_m,
                EXPERT_HEIGHT_FRACTION * door.height_m,
            ]
        )
        point = origin + rotation @ local_point
        axis = rotation @ self.model.joint("hinge").axis
        tangent = np.cross(axis, point - origin)
        return np.concatenate([point, tangent / np.linalg.norm(tangent)]).astype(np.float32)

    def _execute_attempt(self, action: np.ndarray) -> None:
        """Place, approach, attach, stroke, release (module docstring); the door pose before is kept for the flow."""
        self._pre_attempt_pose = self.door_pose()
        point, direction = action[:3], action[3:]
        rotation, _ = self._pre_attempt_pose
        front_normal = rotation[:, 0]
        panel_centre = self.data.geom("panel").xpos
        normal = front_normal if np.dot(point - panel_centre, front_normal) >= 0 else -front_normal
        self._place_gripper(point + STANDOFF_M * normal)
        if self._tip_touches_door():
            self._place_gripper(None)
            return
        if self._servo_gripper(-normal, STANDOFF_M + APPROACH_OVERSHOOT_M, APPROACH_SPEED_M_S, stop_on_contact=True):
            self._engage_suction()
        self._servo_gripper(direction, STROKE_M, STROKE_SPEED_M_S, stop_on_contact=False)
        self.simulate(round(HOLD_S / self.model.opt.timestep))
        self.data.eq_active[self.model.equality("suction").id] = 0
        self._place_gripper(None)
        self.simulate(round(SETTLE_S / self.model.opt.timestep))

    def _gripper_qpos_slice(self) -> slice:
        """qpos of the gripper's x, y, z slide joints: its displacement from the parking pose."""
        start = self.model.joint("gripper_x").qposadr[0]
        return slice(start, start + 3)

    def _place_gripper(self, position_m: np.ndarray | None) -> None:
        """Teleport the (detached) gripper to a world position at rest, or to its parking pose for None."""
        parking_m = self.model.body("gripper").pos
        offset = np.zeros(3) if position_m is None else np.asarray(position_m) - parking_m
        self.data.qpos[self._gripper_qpos_slice()] = offset
        velocity_start = self.model.joint("gripper_x").dofadr[0]
        self.data.qvel[velocity_start : velocity_start + 3] = 0.0
        self.data.ctrl[:] = offset  # the three position servos, in joint order
        mujoco.mj_forward(self.model, self.data)

    def _tip_touches_door(self) -> bool:
        """Whether the suction tip touches the door (the only thing it can collide with)."""
        num_contacts = self.data.ncon
        if num_contacts == 0:
            return False
        return bool(np.any(self.data.contact.geom[:num_contacts] == self.model.geom("suction_tip").id))

    def _servo_gripper(self, direction: np.ndarray, distance_m: float, speed_m_s: float, stop_on_contact: bool) -> bool:
        """Move the servo target from the tip's current position along `direction`, one waypoint per physics step.
        Returns whether the tip touched the door (the motion stops there if `stop_on_contact`)."""
        timestep_s = self.model.opt.timestep
        num_steps = max(1, round(distance_m / (speed_m_s * timestep_s)))
        target = self.data.qpos[self._gripper_qpos_slice()].copy()
        for _ in range(num_steps):
            target = target + direction * speed_m_s * timestep_s
            self.data.ctrl[:] = target
            self.simulate(1)
            if stop_on_contact and self._tip_touches_door():
                return True
        return False

    def _engage_suction(self) -> None:
        """Activate the tip-door ball constraint at the tip's current position (zero initial violation)."""
        rotation, origin = self.door_pose()
        suction = self.model.equality("suction").id
        self.model.eq_data[suction, 3:6] = rotation.T @ (self.data.body("gripper").xpos - origin)
        self.data.eq_active[suction] = 1

    # ------------------------------------------------------------------ outcome

    def _outcome(self) -> np.ndarray:
        """Flow of the previous scene's points: door points move rigidly with the door, the rest stay."""
        cloud = self.scene_cloud
        points = cloud.points.astype(np.float64)
        door_body = self.model.body("door").id
        seen = cloud.geom_ids >= 0
        on_door = seen.copy()
        on_door[seen] = self.model.geom_bodyid[cloud.geom_ids[seen]] == door_body
        (rotation_before, origin_before), (rotation_after, origin_after) = self._pre_attempt_pose, self.door_pose()
        moved = (points[on_door] - origin_before) @ rotation_before @ rotation_after.T + origin_after
        flow = np.zeros_like(points)
        flow[on_door] = moved - points[on_door]
        return flow.astype(np.float32)


def _write_door(model: mujoco.MjModel, door: DoorInstance) -> None:
    """Door body on the hinge axis (mid-thickness, lower edge; front face at x = 0), panel, axis sign, inertia."""
    s, t, w, h = door.latch_side, door.thickness_m, door.width_m, door.height_m
    body = model.body("door").id
    model.body_pos[body] = (-t / 2, -s * w / 2, DOOR_BOTTOM_Z_M)
    model.jnt_axis[model.joint("hinge").id] = (0.0, 0.0, door.axis_sign)
    _set_box(model, model.geom("panel").id, (0.0, s * w / 2, h / 2), (t / 2, w / 2, h / 2))
    mass_kg = DOOR_DENSITY_KG_M3 * t * w * h
    model.body_mass[body] = mass_kg
    model.body_ipos[body] = (0.0, s * w / 2, h / 2)
    model.body_iquat[body] = (1.0, 0.0, 0.0, 0.0)
    model.body_inertia[body] = mass_kg / 12.0 * np.array([w**2 + h**2, t**2 + h**2, t**2 + w**2])


def _write_handle(model: mujoco.MjModel, door: DoorInstance) -> None:
    """A bar on two posts near the latch edge of the front face, or nothing (not drawn, not colliding)."""
    t, h = door.thickness_m, door.height_m
    handle_y = door.latch_side * (door.width_m - HANDLE_INSET_M)
    post_x = t / 2 + HANDLE_POST_HALF_SIZE_M[0]
    for name, side in (("handle_post_low", -0.5), ("handle_post_high", 0.5)):
        post_pos = (post_x, handle_y, h / 2 + side * HANDLE_POST_SPACING_M)
        _set_box(model, model.geom(name).id, post_pos, HANDLE_POST_HALF_SIZE_M)
    bar_pos = (t / 2 + HANDLE_BAR_STANDOFF_M, handle_y, h / 2)
    _set_box(model, model.geom("handle_bar").id, bar_pos, HANDLE_BAR_HALF_SIZE_M)
    for name in HANDLE_GEOMS:
        geom_id = model.geom(name).id
        model.geom_group[geom_id] = 0 if door.has_handle else HIDDEN_GEOM_GROUP
        model.geom_contype[geom_id] = model.geom_conaffinity[geom_id] = int(door.has_handle)


def _write_frame(model: mujoco.MjModel, door: DoorInstance) -> None:
    """Jambs, head and sill around the opening, centred on the door's mid-plane, `FRAME_GAP_M` from the door."""
    h = door.height_m
    half_opening_m = door.width_m / 2 + FRAME_GAP_M
    frame_x = -door.thickness_m / 2
    jamb_half = (FRAME_DEPTH_M / 2, JAMB_WIDTH_M / 2, h / 2 + FRAME_GAP_M + JAMB_WIDTH_M)
    for name, side in (("jamb_left", -1.0), ("jamb_right", 1.0)):
        jamb_pos = (frame_x, side * (half_opening_m + JAMB_WIDTH_M / 2), DOOR_BOTTOM_Z_M + h / 2)
        _set_box(model, model.geom(name).id, jamb_pos, jamb_half)
    rail_half = (FRAME_DEPTH_M / 2, half_opening_m + JAMB_WIDTH_M, JAMB_WIDTH_M / 2)
    rail_offset_m = FRAME_GAP_M + JAMB_WIDTH_M / 2
    _set_box(model, model.geom("head").id, (frame_x, 0.0, DOOR_BOTTOM_Z_M + h + rail_offset_m), rail_half)
    _set_box(model, model.geom("sill").id, (frame_x, 0.0, DOOR_BOTTOM_Z_M - rail_offset_m), rail_half)


def _set_box(model: mujoco.MjModel, geom_id: int, pos_m: tuple[float, ...], half_size_m: tuple[float, ...]) -> None:
    """Resize and move a box geom in place, keeping its collision bounds consistent with the new size."""
    model.geom_pos[geom_id] = pos_m
    model.geom_size[geom_id] = half_size_m
    model.geom_rbound[geom_id] = float(np.linalg.norm(half_size_m))
    model.geom_aabb[geom_id] = (0.0, 0.0, 0.0, *half_size_m)
