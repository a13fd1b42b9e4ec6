"""Push Bar: push a bar with a hidden centre of mass so that it translates without turning.

One attempt: a vertical finger appears above a start point `standoff_m` behind the commanded contact point
(behind = against the bar's forward normal, its local +y, pointing away from the camera), descends to it and
moves horizontally along the normal until it is `push_distance_m` past the contact point, then stops and the bar
settles. The bar slides in the table plane (x, y, yaw joints) against *viscous* friction proportional to the
local load, i.e. a drag force through the hidden CoM plus a drag torque about it (joint dampings set per
instance). So a push at offset e from the CoM turns the bar at a rate proportional to e: yaw change ~ 12 e d /
L^2 for a push of d, continuous in e (everything through finger-bar contact and MuJoCo dynamics, nothing
scripted). Coulomb table friction is deliberately not used: on a thin bar it makes the motion bang-bang (any
offset pivots the bar about its far end), so the outcome would reveal only the side of the CoM.
Success, judged once the bar is at rest (angular speed < `rest_rad_s`, speed < `rest_m_s`, at most
`max_settle_s` after the push): the bar moved forward at least `min_translation_m` with |yaw change| below
`yaw_tolerance_rad`. Outcome: the bar's point cloud at rest after the push.

The yaw is two-fold ambiguous, exactly: with k = L / sqrt(12) the bar's radius of gyration about its CoM, a
push at offset e from the CoM and one at offset k^2 / e on the same side turn the bar about the same pole
(the rigid motion's centre of rotation P satisfies (P - c)(a - c) = -k^2 for contact a and CoM c along the
bar). So one outcome gives two candidate CoMs, one within k of the contact and one beyond; a second push, or
the prior (the CoM lies within +-(0.9 L/2 - 0.05) m), tells them apart.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from .base import require_finite
from .hidden_com_bar import HiddenComBarEnv


class PushBarEnv(HiddenComBarEnv):
    """Push Bar (ISE benchmark): action = 3-D contact point (world, m); hidden value = CoM offset along the bar (m)."""

    asset_file = "push_bar.xml"
    cloud_hidden_geom_groups = (5,)  # the finger never occludes the bar in the cloud
    standoff_m = 0.06
    descend_speed_m_s = 0.5
    push_speed_m_s = 0.25
    settle_duration_s = 0.2
    max_settle_s = 0.5
    drag_time_constant_s = 0.05  # a free-sliding bar's speed decays by e in this time (table viscous friction)

    def __init__(
        self,
        num_points: int = 1200,
        point_noise_std_m: float = 0.0,
        render_mode: str | None = "rgb_array",
        push_distance_m: float = 0.06,
        min_translation_m: float = 0.04,
        yaw_tolerance_rad: float = 0.05,
    ) -> None:
        super().__init__(
            action_low=np.array([-0.45, -0.35, 0.0]),
            action_high=np.array([0.45, 0.35, 0.06]),
            num_points=num_points,
            point_noise_std_m=point_noise_std_m,
            render_mode=render_mode,
        )
        self.push_distance_m = require_finite("push_distance_m", push_distance_m, minimum=0.0, strictly_above=True)
        self.min_translation_m = require_finite("min_translation_m", min_translation_m, minimum=0.0)
        self.yaw_tolerance_rad = require_finite("yaw_tolerance_rad", yaw_tolerance_rad, minimum=0.0,
                                                strictly_above=True)

    def _make_model(self) -> mujoco.MjModel:
        model = super()._make_model()
        model.body("bar").pos[2] = self.bar_width_m / 2.0  # resting on the table
        model.joint("bar_yaw").pos[:] = [self.hidden_param, 0.0, 0.0]  # the friction acts about the CoM
        drag_n_s_m = self.bar_mass_kg / self.drag_time_constant_s
        model.joint("bar_x").damping[:] = drag_n_s_m
        model.joint("bar_y").damping[:] = drag_n_s_m
        model.joint("bar_yaw").damping[:] = drag_n_s_m * model.body("bar").inertia[2] / self.bar_mass_kg
        return model

    def _place_bar(self) -> None:
        # The slides carry the hinge (at the CoM); choose them so that the bar's middle lands on bar_centre_m.
        com_offset_m = self.hidden_param
        rotated_com_m = com_offset_m * np.array([math.cos(self.bar_yaw_rad), math.sin(self.bar_yaw_rad)])
        self.data.joint("bar_x").qpos[0], self.data.joint("bar_y").qpos[0] = (
            self.bar_centre_m - [com_offset_m, 0.0] + rotated_com_m
        )
        self.data.joint("bar_yaw").qpos[0] = self.bar_yaw_rad

    def push_direction(self) -> np.ndarray:
        """The bar's initial forward normal (horizontal unit vector), the direction of every push."""
        return np.array([-math.sin(self.bar_yaw_rad), math.cos(self.bar_yaw_rad), 0.0])

    def _execute_attempt(self, action: np.ndarray) -> None:
        direction = self.push_direction()
        start = action - self.standoff_m * direction
        self.place_hand(start + [0.0, 0.0, self.hand_approach_height_m], self.bar_yaw_rad)
        self.move_mocap("target", start, self.descend_speed_m_s)
        self.move_mocap("target", action + self.push_distance_m * direction, self.push_speed_m_s)
        self.simulate(round(self.settle_duration_s / self.model.opt.timestep))
        self.simulate_until_rest(self.bar_at_rest_ratio, 1.0, self.max_settle_s)

    def bar_yaw_change_rad(self) -> float:
        """Signed change of the bar's yaw since the start of the attempt, in (-pi/2, pi/2] (a bar has no head)."""
        axis = self.bar_axis()
        change = math.atan2(axis[1], axis[0]) - self.bar_yaw_rad
        return (change + math.pi / 2.0) % math.pi - math.pi / 2.0

    def bar_translation_m(self) -> float:
        """How far the bar's middle moved along the push direction."""
        start = np.append(self.bar_centre_m, self.bar_width_m / 2.0)
        return float((self.bar_centre() - start) @ self.push_direction())

    def _is_success(self) -> bool:
        return bool(
            self.bar_translation_m() > self.min_translation_m
            and abs(self.bar_yaw_change_rad()) < self.yaw_tolerance_rad
            and self.bar_at_rest_ratio() < 1.0
        )

    def expert_action(self) -> np.ndarray:
        """Contact on the bar's back face, a quarter of its height above the table (low, so it cannot roll the
        bar over), right behind the hidden CoM."""
        return self.bar_point(self.hidden_param, -self.bar_width_m / 2.0, -self.bar_width_m / 4.0).astype(np.float32)
