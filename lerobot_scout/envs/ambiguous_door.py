"""Ambiguous Door: open a door whose opening mode is hidden (the FlowBotHD / HAVE setting, with MuJoCo doors).

Every episode draws a new door (seeded): width, height, thickness, opening range, hinge damping, an optional
handle and one of four hidden modes {pull, push} x {hinge left, hinge right}. Push and pull doors look identical:
the mode is the sign of the hinge axis, whose joint range lets the door swing towards the camera (pull) or away
from it (push), and the side of the frame's door stop (a strip that no camera sees). A handle, when present, sits
near the latch edge (opposite the hinge), so it reveals the hinge side and leaves only push/pull ambiguous, as
with real doors.

One `step(action)` is one suction attempt with real physics; the door keeps its state between attempts:

1. The floating suction gripper is placed `STANDOFF_M` in front of the commanded point along the door's face
   normal, on the side of the door the point is on. The standoff follows the face normal rather than the
   motion direction because a pull direction points away from the door, so "back along the direction" would put
   the gripper behind the door. Where that start is inside the frame (a door swung far open), the closer starts
   of `STANDOFF_FRACTIONS` are tried in turn; if none is free the attempt does nothing.
2. It approaches along the normal (at most `STANDOFF_M + APPROACH_OVERSHOOT_M`) until its tip touches something
   (the door, the handle or the frame). On a door contact the suction engages: a `connect` (ball) equality
   between tip and door at the touching point, so the door can rotate under the tip. The frame is solid: a tip
   that lands on it stays there and nothing is attached.
3. The gripper servo target then moves `STROKE_M` along the commanded direction at `STROKE_SPEED_M_S` (whether
   or not the suction engaged: a tip that missed can still push the door), then holds for `HOLD_S`. The servos
   are force limited (`SERVO_FORCE_LIMIT_N` per axis). The suction detaches as soon as the force it transmits
   exceeds `SUCTION_BREAKAWAY_N`: when the pull is stronger than the cup holds, or when the motion fights the
   mechanism (pulling against the door stop in the wrong mode, or a straight stroke that leaves the door's arc
   so far that the servo's tracking error pulls the cup off). The hinge is heavily damped (a door closer's
   damper, `HINGE_DAMPING_NMS_PER_RAD_PER_M` times the width), so the door follows a fast stroke only
   when it is pulled far from the hinge; pulling near the hinge needs more force than the cup holds.
4. The suction releases, the gripper returns to its parking pose and the door settles (the damper and the
   hinge friction keep it where it was left).

The cup's load is its pull-off (tension along the face normal) and shear; pressing it onto the door loads the
contact, not the cup. While it holds, the tip does not collide with the door (the cup is the contact), only with
the frame.

Calibration toward HAVE (Li et al., CoRL 2025, `liy1shu/HAVE_CoRL25`, branch `pre-release`): there a step is one
suction grasp and a straight pull of 100 PyBullet steps at 0.4 m/s (0.167 m at 240 Hz) on a PartNet-Mobility
door, success is >= 90 % of the joint range, 30 steps per trial, and the joint range is the door's own. Our doors
are 0.35-0.6 m wide and the gripper is a force-limited servo rather than a kinematic one, so the stroke
(`STROKE_M`), servo, cup and damper were chosen, not copied, to make the door open in several steps: the best
mode-aware controller we found (`greedy_lookahead_action`, which simulates a grid of candidates before every
attempt) needs about 9 attempts on average and the expert about 10 (`benchmarks/door_calibration.py`).
`self.last_attempt` records what the suction did in the latest attempt.

Action (6-D, world frame, metres): suction point (x, y, z), then a direction. The direction is normalised inside
the env; a direction shorter than `MIN_DIRECTION_NORM` (after clipping) is replaced by `DEFAULT_DIRECTION`
(straight into the doorway) and reported as `info["action_clipped"] = True`. `agent_pos[:6]` records the executed
action, i.e. with the unit direction.

Outcome (`environment_state[1]`): the flow of the previous scene's points: each point of the previous
observation's cloud seen on the door body moves rigidly with the door's pose change; frame points have zero flow.
So `previous environment_state[0] + environment_state[1]` is where those points are after the attempt.

Success: the door is open to at least `SUCCESS_OPEN_FRACTION` of its opening range (reward 0.0, terminated;
-1.0 for a failed attempt). The hidden value (`info["privileged"]["hidden_param"]`) is the mode index into
`MODES`; `reset(options={"hidden_param": i})` fixes the mode (the rest of the instance is identical for a seed),
`options={"has_handle": bool}` fixes the handle.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from .base import AttemptEnv, load_asset_model

# Hidden modes, indexed by the hidden value. "Left" and "right" are as seen from the cameras (which look along
# -x): the hinge of a left-hinged door is at -y.
MODES: tuple[str, ...] = ("pull_hinge_left", "pull_hinge_right", "push_hinge_left", "push_hinge_right")

# Instance distribution.
WIDTH_RANGE_M = (0.35, 0.60)
HEIGHT_RANGE_M = (0.60, 1.00)
THICKNESS_RANGE_M = (0.02, 0.04)
# Fully open angle (69-97 deg): door ranges vary, as PartNet-Mobility doors do. Past ~98 deg a pulled door's face
# would hit its hinge-side jamb (the frame collides), so every range stays below that.
OPEN_RANGE_RAD = (1.2, 1.7)
HINGE_DAMPING_SCALE_RANGE = (0.8, 1.2)  # per-door factor on the damper
HANDLE_PROBABILITY = 0.5
DOOR_DENSITY_KG_M3 = 500.0  # wood-like: 2 kg (smallest) to 12 kg (largest door)

# Hinge.
HINGE_DAMPING_NMS_PER_RAD_PER_M = 24.0  # damping = this * width * scale (N m s / rad)
HINGE_FRICTION_NM = 0.5
STOP_SLACK_RAD = 0.3  # the joint range goes this far past closed: the door stop, not the joint, holds it shut

# Fixed geometry.
DOOR_BOTTOM_Z_M = 0.1
FRAME_GAP_M = 0.004  # clearance between the door and its frame: head and sill; jambs add half the thickness
JAMB_WIDTH_M = 0.05
FRAME_DEPTH_M = 0.06
STOP_OVERLAP_M = 0.015  # how far the door stop reaches over the latch edge
STOP_THICKNESS_M = 0.01
STOP_CLEARANCE_M = 0.001  # gap between the closed door's face and its stop
HANDLE_INSET_M = 0.06  # handle axis distance from the latch edge
HANDLE_POST_HALF_SIZE_M = (0.012, 0.006, 0.006)
HANDLE_POST_SPACING_M = 0.10
HANDLE_BAR_HALF_SIZE_M = (0.008, 0.008, 0.075)
HANDLE_BAR_STANDOFF_M = 0.03  # bar centre in front of the door face
HIDDEN_GEOM_GROUP = 4  # drawn by no camera (MjvOption hides groups 3-5 by default): an absent handle, the stop
FRAME_GEOMS = ("jamb_left", "jamb_right", "head", "sill")
HANDLE_GEOMS = ("handle_post_low", "handle_post_high", "handle_bar")
DOOR_CONTYPE, DOOR_CONAFFINITY = 1, 3  # collides with the frame and tip (bit 1) and the stop (bit 2)
TIP_FREE_CONTYPE = 1  # the tip collides with the door and the frame
TIP_ATTACHED_CONTYPE = 4  # while the suction holds: with the frame only (the cup is the contact with the door)

# Attempt.
STANDOFF_M = 0.2
STANDOFF_FRACTIONS = (1.0, 0.75, 0.5, 0.25)  # closer starts, tried in turn where the frame is in the way
APPROACH_OVERSHOOT_M = 0.2
APPROACH_SPEED_M_S = 1.0
STROKE_M = 0.055
STROKE_SPEED_M_S = 0.2
HOLD_S = 0.1
SETTLE_S = 0.2
PRESS_S = 0.04  # after the tip touches, before the suction engages
SERVO_CHUNK_STEPS = 5  # physics steps per servo waypoint and per contact / breakaway check (10 ms)
SERVO_FORCE_LIMIT_N = 25.0  # per axis
SERVO_STIFFNESS_N_M = 2000.0
SERVO_DAMPING_N_S_M = 80.0
SUCTION_BREAKAWAY_N = 20.0  # a ~25 mm suction cup at ~40 kPa vacuum
MIN_DIRECTION_NORM = 1e-6
DEFAULT_DIRECTION = (-1.0, 0.0, 0.0)

# Success and expert.
SUCCESS_OPEN_FRACTION = 0.9
# The expert (privileged: mode and damper, like the greedy lookahead of benchmarks/door_calibration.py, whose
# choices it follows): pull as near the hinge as the cup can still drag the damper along the stroke (the
# steady pull there is damping * stroke speed / radius^2), with a margin; push nearer the hinge, where the
# stroke turns the door further (a pushing tip needs no cup). Radii as fractions of the width from the hinge.
EXPERT_PULL_FORCE_MARGIN = 1.3  # radius factor over the one where the steady pull equals the breakaway force
EXPERT_PULL_RADIUS_FRACTION_RANGE = (0.5, 0.95)
EXPERT_PUSH_RADIUS_FRACTION = 0.65
EXPERT_HEIGHT_FRACTION = 0.5  # suction point height above the door's lower edge, as a fraction of the height
EXPERT_INWARD_TILT_RAD = 0.15  # the arc's tangent turned this much towards the hinge: a chord, not a tangent

# The greedy lookahead's candidate grid (benchmarks/door_calibration.py).
LOOKAHEAD_RADIUS_FRACTIONS = (0.55, 0.7, 0.8, 0.9, 0.97)
LOOKAHEAD_INWARD_TILTS_RAD = (-0.1, 0.0, 0.15, 0.3)

# Action box: every point the door can occupy, open or closed; any direction.
ACTION_LOW = np.array([-0.7, -0.7, 0.0, -1.0, -1.0, -1.0], dtype=np.float32)
ACTION_HIGH = np.array([0.7, 0.7, 1.3, 1.0, 1.0, 1.0], dtype=np.float32)


@dataclass(frozen=True)
class DoorInstance:
    """The visible and hidden parameters of one door."""

    width_m: float
    height_m: float
    thickness_m: float
    open_range_rad: float
    hinge_damping_nms_per_rad: float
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


@dataclass
class AttemptRecord:
    """What the suction did in one attempt (for analysis and tests; never part of the observation)."""

    touched: str = "nothing"  # "door", "frame" or "nothing"
    engaged: bool = False
    detached_by_force: bool = False
    peak_suction_force_n: float = 0.0


class AmbiguousDoorEnv(AttemptEnv):
    """Open a procedurally generated door whose push/pull and hinge side are hidden, with a suction gripper."""

    keeps_state = True
    outcome_type = "flow"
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
        self.last_attempt = AttemptRecord()
        self._template: mujoco.MjModel | None = None
        self._pre_attempt_pose: tuple[np.ndarray, np.ndarray] | None = None
        self._suction_normal_local = np.zeros(3)

    # ------------------------------------------------------------------ instance

    def _sample_instance(self, options: dict[str, Any]) -> float:
        rng = self.np_random
        width_m = float(rng.uniform(*WIDTH_RANGE_M))
        height_m = float(rng.uniform(*HEIGHT_RANGE_M))
        thickness_m = float(rng.uniform(*THICKNESS_RANGE_M))
        open_range_rad = float(rng.uniform(*OPEN_RANGE_RAD))
        damping = HINGE_DAMPING_NMS_PER_RAD_PER_M * width_m * float(rng.uniform(*HINGE_DAMPING_SCALE_RANGE))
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
        self.door = DoorInstance(width_m, height_m, thickness_m, open_range_rad, damping, has_handle, mode)
        self.last_attempt = AttemptRecord()
        return float(mode)

    def _make_model(self) -> mujoco.MjModel:
        """Write the current door into the template model in place (one compiled model and one set of renderers
        serve every instance: compiling is cheap, but a new renderer costs ~0.1 s per reset)."""
        if self._template is None:
            self._template = load_asset_model("ambiguous_door.xml")
            _write_servos(self._template)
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
        """Door opening as a fraction of its opening range (0 closed, 1 fully open)."""
        hinge = self.model.joint("hinge")
        return float(self.data.qpos[hinge.qposadr[0]] / self.door.open_range_rad)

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

    def arc_action(self, radius_fraction: float, height_fraction: float, inward_tilt_rad: float) -> np.ndarray:
        """A mode-aware action: suction on the front face at `radius_fraction` of the width from the hinge and
        `height_fraction` of the height, moving along the opening arc's tangent there turned `inward_tilt_rad`
        towards the hinge (a chord rather than a tangent). Uses the hidden mode: privileged."""
        door = self.door
        rotation, origin = self.door_pose()
        local_point = np.array(
            [door.thickness_m / 2, door.latch_side * radius_fraction * door.width_m, height_fraction * door.height_m]
        )
        point = origin + rotation @ local_point
        axis = rotation @ self.model.joint("hinge").axis
        radial = point - origin
        radial[2] = 0.0
        radial /= np.linalg.norm(radial)
        tangent = np.cross(axis, radial)
        direction = np.cos(inward_tilt_rad) * tangent - np.sin(inward_tilt_rad) * radial
        return np.concatenate([point, direction]).astype(np.float32)

    def open_fraction_after(self, action: np.ndarray) -> float:
        """Physics only: the open fraction `action` would leave the door at, from the current state; the env is
        left as it was (no point cloud, no RNG draw), so a controller can search over actions."""
        if self.data is None:
            raise RuntimeError("call reset() before open_fraction_after()")
        saved_state, saved_record = self.get_state(), self.last_attempt
        try:
            self._run_attempt(self._validate_action(action)[0])
            return self.open_fraction
        finally:
            self.set_state(saved_state)
            self.last_attempt = saved_record

    def greedy_lookahead_action(
        self,
        radius_fractions: tuple[float, ...] = LOOKAHEAD_RADIUS_FRACTIONS,
        inward_tilts_rad: tuple[float, ...] = LOOKAHEAD_INWARD_TILTS_RAD,
    ) -> np.ndarray:
        """The best mode-aware controller we found (the calibration reference): simulate every
        `arc_action(radius, 0.5, tilt)` of the grid from the current state and return the one that opens the door
        furthest. Privileged and ~20x slower than `expert_action()`, which follows its choices."""
        candidates = [
            self.arc_action(radius, EXPERT_HEIGHT_FRACTION, tilt)
            for radius in radius_fractions
            for tilt in inward_tilts_rad
        ]
        return max(candidates, key=self.open_fraction_after)

    def expert_action(self) -> np.ndarray:
        """Suction on the front face, moving along a chord of the opening arc (privileged: uses the mode)."""
        door = self.door
        if door.pull:
            holding_radius_m = np.sqrt(door.hinge_damping_nms_per_rad * STROKE_SPEED_M_S / SUCTION_BREAKAWAY_N)
            radius_fraction = float(
                np.clip(EXPERT_PULL_FORCE_MARGIN * holding_radius_m / door.width_m, *EXPERT_PULL_RADIUS_FRACTION_RANGE)
            )
        else:
            radius_fraction = EXPERT_PUSH_RADIUS_FRACTION
        return self.arc_action(radius_fraction, EXPERT_HEIGHT_FRACTION, EXPERT_INWARD_TILT_RAD)

    def _execute_attempt(self, action: np.ndarray) -> None:
        """Place, approach, attach, stroke (the cup may break away), release (module docstring); the door pose
        before is kept for the flow."""
        self._pre_attempt_pose = self.door_pose()
        self.last_attempt = AttemptRecord()
        try:
            self._attempt_phases(action)
        finally:  # also when the physics blew up: the next attempt starts detached, with a colliding tip
            self._release_suction()

    def _attempt_phases(self, action: np.ndarray) -> None:
        record = self.last_attempt
        point, direction = action[:3], action[3:]
        rotation, _ = self._pre_attempt_pose
        front_normal = rotation[:, 0]
        panel_centre = self.data.geom("panel").xpos
        normal = front_normal if np.dot(point - panel_centre, front_normal) >= 0 else -front_normal
        for standoff_m in STANDOFF_M * np.array(STANDOFF_FRACTIONS):  # the farthest free start on the normal
            self._place_gripper(point + standoff_m * normal)
            if self._tip_contact() == "nothing":
                break
        else:
            self._place_gripper(None)
            return
        self._servo_gripper(-normal, standoff_m + APPROACH_OVERSHOOT_M, APPROACH_SPEED_M_S, approach=True)
        record.touched = self._tip_contact()
        if record.touched != "nothing":
            # press: the servo target stops where the tip touched, so the tip comes to rest on the surface
            self.data.ctrl[:] = self.data.qpos[self._gripper_qpos_slice()]
            self.simulate(round(PRESS_S / self.model.opt.timestep))
        if record.touched == "door":
            self._engage_suction(normal)
            record.engaged = True
        self._servo_gripper(direction, STROKE_M, STROKE_SPEED_M_S, approach=False)
        self._hold(round(HOLD_S / self.model.opt.timestep))
        self._release_suction()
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

    def _tip_contact(self) -> str:
        """What the suction tip touches now: "door" (panel or handle), "frame" or "nothing"."""
        num_contacts = self.data.ncon
        if num_contacts == 0:
            return "nothing"
        geoms = self.data.contact.geom[:num_contacts]
        tip = self.model.geom("suction_tip").id
        with_tip = geoms[(geoms == tip).any(axis=1)]
        if len(with_tip) == 0:
            return "nothing"
        others = with_tip[with_tip != tip]
        door_body = self.model.body("door").id
        return "door" if (self.model.geom_bodyid[others] == door_body).any() else "frame"

    def _servo_gripper(self, direction: np.ndarray, distance_m: float, speed_m_s: float, approach: bool) -> None:
        """Move the servo target from the tip's current position along `direction`, one waypoint per
        `SERVO_CHUNK_STEPS` physics steps. The approach stops at the first tip contact; the stroke checks the
        suction's breakaway force after every waypoint."""
        chunk_s = SERVO_CHUNK_STEPS * self.model.opt.timestep
        num_chunks = max(1, round(distance_m / (speed_m_s * chunk_s)))
        target = self.data.qpos[self._gripper_qpos_slice()].copy()
        for _ in range(num_chunks):
            target = target + direction * speed_m_s * chunk_s
            self.data.ctrl[:] = target
            self.simulate(SERVO_CHUNK_STEPS)
            if approach:
                if self._tip_contact() != "nothing":
                    return
            else:
                self._check_breakaway()

    def _hold(self, num_steps: int) -> None:
        """Keep the servo target where the stroke ended, still checking the breakaway force."""
        for _ in range(max(1, num_steps // SERVO_CHUNK_STEPS)):
            self.simulate(SERVO_CHUNK_STEPS)
            self._check_breakaway()

    def _engage_suction(self, normal: np.ndarray) -> None:
        """Activate the tip-door ball constraint at the tip's current position (zero initial violation);
        `normal` is the face normal on the gripper's side, kept in the door frame for the breakaway test."""
        rotation, origin = self.door_pose()
        suction = self.model.equality("suction").id
        self.model.eq_data[suction, 3:6] = rotation.T @ (self.data.body("gripper").xpos - origin)
        self._suction_normal_local = rotation.T @ normal
        self.data.eq_active[suction] = 1
        self._set_tip_collision(TIP_ATTACHED_CONTYPE)

    def _release_suction(self) -> None:
        self.data.eq_active[self.model.equality("suction").id] = 0
        self._set_tip_collision(TIP_FREE_CONTYPE)

    def _set_tip_collision(self, bits: int) -> None:
        tip = self.model.geom("suction_tip").id
        self.model.geom_contype[tip] = self.model.geom_conaffinity[tip] = bits

    def suction_force_n(self) -> float:
        """The load on the engaged suction cup now (N): its pull-off (tension along the face normal) and shear
        combined; pressing the cup onto the door loads the contact, not the cup. 0 when it is not engaged."""
        suction = self.model.equality("suction").id
        if not self.data.eq_active[suction]:
            return 0.0
        nefc = self.data.nefc
        rows = (self.data.efc_type[:nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY) & (
            self.data.efc_id[:nefc] == suction
        )
        # The connect rows are the world-frame force on body1 (the gripper); the door feels the opposite.
        force_on_door = -self.data.efc_force[:nefc][rows]
        normal = self.door_pose()[0] @ self._suction_normal_local
        tension = max(0.0, float(force_on_door @ normal))
        shear = force_on_door - (force_on_door @ normal) * normal
        return float(np.hypot(tension, np.linalg.norm(shear)))

    def _check_breakaway(self) -> None:
        """Detach the cup once it transmits more than `SUCTION_BREAKAWAY_N`."""
        force_n = self.suction_force_n()
        record = self.last_attempt
        record.peak_suction_force_n = max(record.peak_suction_force_n, force_n)
        if force_n > SUCTION_BREAKAWAY_N:
            self._release_suction()
            record.detached_by_force = True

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


def _write_servos(model: mujoco.MjModel) -> None:
    """The gripper's three position servos: stiffness, damping and force limit from the module constants."""
    for name in ("gripper_x", "gripper_y", "gripper_z"):
        actuator = model.actuator(name).id
        model.actuator_gainprm[actuator, 0] = SERVO_STIFFNESS_N_M
        model.actuator_biasprm[actuator, 1:3] = (-SERVO_STIFFNESS_N_M, -SERVO_DAMPING_N_S_M)
        model.actuator_forcerange[actuator] = (-SERVO_FORCE_LIMIT_N, SERVO_FORCE_LIMIT_N)


def _write_door(model: mujoco.MjModel, door: DoorInstance) -> None:
    """Door body on the hinge axis (mid-thickness, lower edge; front face at x = 0), panel, axis sign, range,
    damper, inertia."""
    s, t, w, h = door.latch_side, door.thickness_m, door.width_m, door.height_m
    body = model.body("door").id
    model.body_pos[body] = (-t / 2, -s * w / 2, DOOR_BOTTOM_Z_M)
    hinge = model.joint("hinge")
    model.jnt_axis[hinge.id] = (0.0, 0.0, door.axis_sign)
    model.jnt_range[hinge.id] = (-STOP_SLACK_RAD, door.open_range_rad)
    model.dof_damping[hinge.dofadr[0]] = door.hinge_damping_nms_per_rad
    model.dof_frictionloss[hinge.dofadr[0]] = HINGE_FRICTION_NM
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
        model.geom_contype[geom_id] = DOOR_CONTYPE if door.has_handle else 0
        model.geom_conaffinity[geom_id] = DOOR_CONAFFINITY if door.has_handle else 0


def _write_frame(model: mujoco.MjModel, door: DoorInstance) -> None:
    """Jambs, head and sill around the opening, centred on the door's mid-plane, and the door stop.

    The jambs stand `FRAME_GAP_M` plus half the door's thickness from its edges, so that the hinge-side corners
    (which swing about the mid-thickness axis) clear the jamb. The stop reaches `STOP_OVERLAP_M` over the latch
    edge on the side the door does not open to."""
    s, t, h = door.latch_side, door.thickness_m, door.height_m
    half_opening_m = door.width_m / 2 + FRAME_GAP_M + t / 2
    frame_x = -t / 2
    jamb_half = (FRAME_DEPTH_M / 2, JAMB_WIDTH_M / 2, h / 2 + FRAME_GAP_M + JAMB_WIDTH_M)
    for name, side in (("jamb_left", -1.0), ("jamb_right", 1.0)):
        jamb_pos = (frame_x, side * (half_opening_m + JAMB_WIDTH_M / 2), DOOR_BOTTOM_Z_M + h / 2)
        _set_box(model, model.geom(name).id, jamb_pos, jamb_half)
    rail_half = (FRAME_DEPTH_M / 2, half_opening_m + JAMB_WIDTH_M, JAMB_WIDTH_M / 2)
    rail_offset_m = FRAME_GAP_M + JAMB_WIDTH_M / 2
    _set_box(model, model.geom("head").id, (frame_x, 0.0, DOOR_BOTTOM_Z_M + h + rail_offset_m), rail_half)
    _set_box(model, model.geom("sill").id, (frame_x, 0.0, DOOR_BOTTOM_Z_M - rail_offset_m), rail_half)
    stop_inner_y = door.width_m / 2 - STOP_OVERLAP_M
    stop_half = (STOP_THICKNESS_M / 2, (half_opening_m - stop_inner_y) / 2, h / 2)
    stop_offset_x = STOP_CLEARANCE_M + STOP_THICKNESS_M / 2
    stop_x = -t - stop_offset_x if door.pull else stop_offset_x  # behind a pull door, in front of a push door
    stop_pos = (stop_x, s * (half_opening_m + stop_inner_y) / 2, DOOR_BOTTOM_Z_M + h / 2)
    _set_box(model, model.geom("door_stop").id, stop_pos, stop_half)


def _set_box(model: mujoco.MjModel, geom_id: int, pos_m: tuple[float, ...], half_size_m: tuple[float, ...]) -> None:
    """Resize and move a box geom in place, keeping its collision bounds consistent with the new size."""
    model.geom_pos[geom_id] = pos_m
    model.geom_size[geom_id] = half_size_m
    model.geom_rbound[geom_id] = float(np.linalg.norm(half_size_m))
    model.geom_aabb[geom_id] = (0.0, 0.0, 0.0, *half_size_m)
