"""Slide Brick: release a brick at the right point so that friction stops it inside a target zone.

The hidden value is the brick-table sliding friction coefficient. A suction hand (a weld to the brick's back
face) carries the brick in a straight line from its start towards the commanded point: it accelerates smoothly
to a fixed speed along that line, cruises, and lets go when it reaches the point; the brick then slides (or, if
it was lifted, drops onto the table and slides) and stops by friction (real MuJoCo contact friction). Success:
the brick comes to rest upright with its centre inside the green stripe across the table at `TARGET_X_M`.
The distance travelled after release reveals the friction, so one failed attempt tells the policy where to
release next.

Action: the 3-D hand position at release (world frame, metres), every coordinate of which matters:
- x, how far the brick is carried (the main lever: the release point along the slide);
- y, where it is carried sideways: the brick moves along the line from its start to (x, y), so an aim off the
  straight line shortens its reach along x (by the cosine of the aim angle);
- z, the release height: a brick lifted above the table (up to 4 cm) is released in the air and drops; the
  landing impulse times the friction takes speed away, so a high release reveals the friction differently.
The action box starts where the hand has reached its cruise speed for every brick start, and its x range
contains the whole success window (target +- half width, minus the slide) of every friction in the prior, so
the expert is never clipped.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from .base import AttemptEnv, PhysicsUnstable, load_asset_model

GRAVITY_M_S2 = 9.81


class SlideBrickEnv(AttemptEnv):
    """Slide a brick of hidden friction into a fixed target zone (see the module docstring)."""

    supports_hidden_segments = True  # OOD segments of FRICTION_RANGE
    cloud_hidden_geom_groups = (2,)  # the hand (group 2) never occludes the brick in the point cloud
    cloud_width_px, cloud_height_px = 400, 300  # the brick shows >= 1265 pixels anywhere on its course

    FRICTION_RANGE = (0.2, 0.8)  # the prior of the hidden value
    MAX_FRICTION = 5.0  # largest friction a reset option may fix (beyond the prior, for probes)
    BRICK_START_X_RANGE_M = (-0.03, 0.03)
    BRICK_START_Y_RANGE_M = (-0.05, 0.05)
    BRICK_HALF_HEIGHT_M = 0.025
    HAND_BEHIND_BRICK_M = 0.07  # hand centre behind the brick centre while it holds the brick (from the XML)
    SLIDE_SPEED_M_S = 1.0
    ACCELERATION_TIME_S = 0.15  # smooth (half-cosine) ramp from rest to SLIDE_SPEED_M_S
    TARGET_X_M = 0.45  # centre of the target stripe (the `target_zone` geom)
    TARGET_HALF_WIDTH_M = 0.02
    REST_SPEED_M_S = 2e-3  # the brick counts as stopped below this speed ...
    REST_CHECK_STEPS = 5  # ... checked every this many physics steps ...
    REST_CHECKS = 2  # ... at this many consecutive checks
    MAX_SLIDE_TIME_S = 2.0
    # Hand position at release. x: from past the point where the hand is at cruise speed for every brick start
    # (start + ramp distance <= 0.035 m) to well past the zone; for friction 0.2 the success window starts at a
    # hand x of ~0.105 m and for 0.8 it ends at ~0.34 m, both inside. y: the brick starts at |y| <= 0.05 m, so
    # an aim up to 0.17 m sideways. z: from resting height (0.025 m) to a 4 cm lift.
    ACTION_LOW = (0.10, -0.12, 0.025)
    ACTION_HIGH = (0.60, 0.12, 0.065)
    EXPERT_TOLERANCE_M = 0.004  # the expert refines its release point until the predicted miss is below this
    EXPERT_MAX_TRIALS = 4

    def __init__(self, num_points: int = 1200, point_noise_std_m: float = 0.0, render_mode: str | None = "rgb_array"):
        super().__init__(
            action_low=self.ACTION_LOW,
            action_high=self.ACTION_HIGH,
            num_points=num_points,
            point_noise_std_m=point_noise_std_m,
            render_mode=render_mode,
        )
        self._model = load_asset_model("slide_brick.xml")
        self._table_geom = mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_GEOM, "table")
        self._brick_body = mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_BODY, "brick")
        self._hand_mocap = self._model.body_mocapid[mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_BODY, "hand")]
        self._brick_qpos = self._model.jnt_qposadr[self._model.body_jntadr[self._brick_body]]
        self._brick_qvel = self._model.jnt_dofadr[self._model.body_jntadr[self._brick_body]]
        self._suction = mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_EQUALITY, "suction")
        self._brick_start_m = np.zeros(2)
        self._start_state = np.zeros(0)
        self._expert_release_x_m: float | None = None

    # ------------------------------------------------------------------ hooks

    def hidden_param_range(self) -> tuple[float, float]:
        """The uniform prior of the friction coefficient (the same for every instance)."""
        return float(self.FRICTION_RANGE[0]), float(self.FRICTION_RANGE[1])

    def _sample_instance(self, options: dict[str, Any]) -> float:
        # Draw every value even when the friction is fixed, so a seed gives the same visible scene for any friction.
        friction = float(self.np_random.uniform(*self.FRICTION_RANGE))
        self._brick_start_m = np.array(
            [self.np_random.uniform(*self.BRICK_START_X_RANGE_M), self.np_random.uniform(*self.BRICK_START_Y_RANGE_M)]
        )
        friction = self.hidden_value_in_segment(options, friction, *self.hidden_param_range())
        fixed = self.hidden_param_option(options)
        if fixed is not None and not 0.0 < fixed <= self.MAX_FRICTION:
            raise ValueError(
                f'reset option "hidden_param" is the friction coefficient: expected 0 < mu <= {self.MAX_FRICTION}, '
                f"got {fixed}"
            )
        return friction if fixed is None else fixed

    def _make_model(self) -> mujoco.MjModel:
        self._model.geom_friction[self._table_geom, 0] = self.hidden_param
        self._expert_release_x_m = None
        return self._model

    def _init_scene(self) -> None:
        x_m, y_m = self._brick_start_m
        self.data.qpos[self._brick_qpos : self._brick_qpos + 7] = [x_m, y_m, self.BRICK_HALF_HEIGHT_M, 1, 0, 0, 0]
        self.data.mocap_pos[self._hand_mocap] = [x_m - self.HAND_BEHIND_BRICK_M, y_m, self.BRICK_HALF_HEIGHT_M]
        self.data.eq_active[self._suction] = 1
        mujoco.mj_forward(self.model, self.data)
        self._start_state = self.get_state()

    def _object_geom_ids(self) -> np.ndarray:
        return self.geom_ids_of_bodies("brick")

    def _execute_attempt(self, action: np.ndarray) -> None:
        self._slide(np.asarray(action, dtype=np.float64))

    def _is_success(self) -> bool:
        x_m, _, z_m = self.data.xpos[self._brick_body]
        upright = abs(z_m - self.BRICK_HALF_HEIGHT_M) < 0.005
        return bool(upright and abs(x_m - self.TARGET_X_M) <= self.TARGET_HALF_WIDTH_M and self._brick_at_rest())

    def expert_action(self) -> np.ndarray:
        """The release point that lands the brick in the middle of the zone, found by simulating this instance.

        The distance travelled after release barely depends on where the release happens (the brick always
        leaves at the cruise speed), so the expert measures it once from a trial release and corrects the release
        point by the miss, repeating a few times (a fixed-point iteration). The result is cached per episode.
        """
        if self._expert_release_x_m is None:
            self._expert_release_x_m = self._solve_release_x_m()
        return self._straight_release(self._expert_release_x_m).astype(np.float32)

    # ------------------------------------------------------------------ task physics

    def _slide(self, release_point_m: np.ndarray) -> None:
        """Carry the brick from its start in a straight line to the hand position `release_point_m`, let it go
        there and let it slide (or drop and slide) to rest."""
        dt_s = self.model.opt.timestep
        hand = self.data.mocap_pos[self._hand_mocap]
        start_m = hand.copy()
        path_m = release_point_m - start_m
        length_m = float(np.linalg.norm(path_m))
        direction = path_m / max(length_m, 1e-9)
        time_s = travelled_m = 0.0
        while travelled_m < length_m:
            time_s += dt_s
            ramp = min(time_s / self.ACCELERATION_TIME_S, 1.0)
            travelled_m = min(travelled_m + self.SLIDE_SPEED_M_S * 0.5 * (1.0 - np.cos(np.pi * ramp)) * dt_s, length_m)
            hand[:] = start_m + travelled_m * direction
            self.simulate(1)
        self.data.eq_active[self._suction] = 0  # let go; the hand stays where it released the brick
        self.simulate_until_rest(
            self._brick_speed_m_s, self.REST_SPEED_M_S, self.MAX_SLIDE_TIME_S, self.REST_CHECK_STEPS, self.REST_CHECKS
        )

    def _brick_speed_m_s(self) -> float:
        return float(np.linalg.norm(self.data.qvel[self._brick_qvel : self._brick_qvel + 3]))

    def _straight_release(self, release_x_m: float) -> np.ndarray:
        """The hand position at release for a straight, level slide (no aim, no lift) released at `release_x_m`."""
        return np.array([release_x_m, self._brick_start_m[1], self.BRICK_HALF_HEIGHT_M])

    def _brick_at_rest(self) -> bool:
        return self._brick_speed_m_s() < self.REST_SPEED_M_S

    def _solve_release_x_m(self) -> float:
        """Iterate release <- release + (target - landing) on simulated attempts; restores the current state."""
        release_x_m = self.TARGET_X_M - self._analytic_travel_m()
        saved_state = self.get_state()
        try:
            for _ in range(self.EXPERT_MAX_TRIALS):
                self.set_state(self._start_state)
                self._slide(self._straight_release(release_x_m))
                miss_m = self.TARGET_X_M - self.data.xpos[self._brick_body][0]
                release_x_m += miss_m
                if abs(miss_m) < self.EXPERT_TOLERANCE_M:
                    break
        except PhysicsUnstable:
            release_x_m = self.TARGET_X_M - self._analytic_travel_m()  # physics broken: the textbook estimate
        finally:
            self.set_state(saved_state)
        return release_x_m

    def _analytic_travel_m(self) -> float:
        """Brick-centre travel after release from Coulomb friction: hand offset + v^2 / (2 mu g)."""
        return self.HAND_BEHIND_BRICK_M + self.SLIDE_SPEED_M_S**2 / (2.0 * self.hidden_param * GRAVITY_M_S2)
