"""Pick Bar: grasp a bar with a hidden centre of mass at a chosen point and lift it level.

One attempt: the two-finger gripper (yawed so it closes across the bar, as a grasp planner would from the
visible bar axis) descends to the commanded grasp point, closes with a fixed force (real friction contacts,
torsional friction included, no weld to the bar), lifts `lift_height_m` and holds. The fingers hang from a wrist
hinge with a torsional spring (the grasp's compliance), so the bar tilts about the grasp point by gravity: at
equilibrium k * pitch = m g d cos(pitch) with d the CoM's horizontal distance from the grasp point. The tilt
therefore measures d continuously, and success (lifted, |pitch| < `pitch_tolerance_rad`, the HAVE tolerance)
needs |d| below about k * tol / (m g) = 2 cm. After the hold the bar settles in the hand until it is at rest
(angular speed < `rest_rad_s`, speed < `rest_m_s`, at most `max_settle_s`); success is judged, and the outcome
(the bar's point cloud) observed, only then. Bars are 0.4-1.0 m long as in HAVE; the depth camera stands back far
enough to keep a whole bar in view. The observed points carry 2 mm Gaussian noise by default (`point_noise_std_m=0` for none).
"""

from __future__ import annotations

import math

import numpy as np

from .base import require_finite
from .hidden_com_bar import HiddenComBarEnv


class PickBarEnv(HiddenComBarEnv):
    """Pick Bar (ISE benchmark): action = 3-D grasp point (world, m); hidden value = CoM offset along the bar (m)."""

    asset_file = "pick_bar.xml"
    bar_length_range_m = (0.4, 1.0)  # HAVE's uneven bar
    cloud_hidden_geom_groups = (5,)  # the gripper never occludes the bar in the cloud
    DEFAULT_POINT_NOISE_STD_M = 0.002
    max_settle_s = 1.0
    descend_speed_m_s = 0.5
    close_duration_s = 0.25
    lift_speed_m_s = 0.5
    hold_duration_s = 0.5
    grip_ctrl = 0.08  # finger travel setpoint past any bar, so the grip force saturates at the actuator limit

    def __init__(
        self,
        num_points: int = 1200,
        point_noise_std_m: float = DEFAULT_POINT_NOISE_STD_M,
        render_mode: str | None = "rgb_array",
        lift_height_m: float = 0.25,
        pitch_tolerance_rad: float = 0.01,
    ) -> None:
        super().__init__(
            action_low=np.array([-0.6, -0.45, 0.0]),
            action_high=np.array([0.6, 0.45, 0.08]),
            num_points=num_points,
            point_noise_std_m=point_noise_std_m,
            render_mode=render_mode,
        )
        self.lift_height_m = require_finite("lift_height_m", lift_height_m, minimum=0.0, strictly_above=True)
        self.pitch_tolerance_rad = require_finite(
            "pitch_tolerance_rad", pitch_tolerance_rad, minimum=0.0, strictly_above=True
        )

    def _execute_attempt(self, action: np.ndarray) -> None:
        self.place_hand(action + [0.0, 0.0, self.hand_approach_height_m], self.bar_yaw_rad)
        self.move_mocap("target", action, self.descend_speed_m_s)
        self.data.ctrl[self.model.actuator("grip").id] = self.grip_ctrl
        self.simulate(round(self.close_duration_s / self.model.opt.timestep))
        self.move_mocap("target", action + [0.0, 0.0, self.lift_height_m], self.lift_speed_m_s)
        self.simulate(round(self.hold_duration_s / self.model.opt.timestep))
        self.simulate_until_rest(self.bar_at_rest_ratio, 1.0, self.max_settle_s)

    def bar_pitch_rad(self) -> float:
        """Current tilt of the bar's axis from the horizontal (sign: + when the local +x end is up)."""
        return math.asin(float(np.clip(self.bar_axis()[2], -1.0, 1.0)))

    def _is_success(self) -> bool:
        lift_m = self.bar_centre()[2] - self.bar_width_m / 2.0
        level = abs(self.bar_pitch_rad()) < self.pitch_tolerance_rad
        return bool(lift_m > 0.5 * self.lift_height_m and level and self.bar_at_rest_ratio() < 1.0)

    def expert_action(self) -> np.ndarray:
        """Grasp on the bar's axis right at the hidden CoM."""
        return self.bar_point(self.hidden_param, 0.0, 0.0).astype(np.float32)
