"""What Pick Bar and Push Bar share: a bar with a hidden centre of mass lying on a table, and a hand that a mocap
target drags through a weld (so contacts stay soft and bounded even when the hand lands on the bar).

The bar's visible geometry (length, square cross-section, pose) is randomised per instance and is the same for
any centre of mass: the CoM lives only in the body's inertial frame (`body_ipos`), set in place each reset, as
for a hollow bar with a hidden weight inside. Sizes follow the HAVE uneven bar (cross-section 0.02-0.05 m, CoM
offset uniform in +-(0.9 L/2 - 0.05) m); Pick Bar uses HAVE's length 0.4-1.0 m, Push Bar 0.4-0.8 m (a pushed bar
turns and slides, and must stay on the table and in view).
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from .base import AttemptEnv, load_asset_model


def yaw_quat(yaw_rad: float) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation by `yaw_rad` about the world z axis."""
    return np.array([math.cos(yaw_rad / 2.0), 0.0, 0.0, math.sin(yaw_rad / 2.0)])


def com_offset_limit_m(bar_length_m: float) -> float:
    """Largest |CoM offset| from the bar's middle for a bar of this length (HAVE: 0.9 L/2 - 0.05)."""
    return 0.9 * bar_length_m / 2.0 - 0.05


class HiddenComBarEnv(AttemptEnv):
    """A bar with a hidden CoM offset along its axis (the hidden value, metres from the bar's middle, + towards
    the bar's local +x end) and a weld-dragged hand; subclasses add the attempt and its success test."""

    asset_file: str = ""
    supports_hidden_segments = True  # OOD segments of the CoM offset, as a fraction of the bar's limit
    bar_length_range_m = (0.4, 0.8)
    bar_width_range_m = (0.02, 0.05)
    bar_mass_kg = 0.4  # the same for every bar, so an outcome reveals the CoM rather than the mass
    bar_yaw_range_rad = (-math.pi / 4.0, math.pi / 4.0)
    bar_centre_range_m = 0.05  # the bar's middle is uniform in this square around the origin
    hand_park_pos_m = np.array([0.0, 0.5, 0.5])  # where the hand waits between attempts (out of the way)
    hand_approach_height_m = 0.12  # the hand appears this far above its first waypoint, in free space
    rest_rad_s = 0.05  # success is judged with the bar at rest: slower than these (documented per task)
    rest_m_s = 0.02

    def __init__(
        self,
        action_low: np.ndarray,
        action_high: np.ndarray,
        num_points: int = 1200,
        point_noise_std_m: float = 0.0,
        render_mode: str | None = "rgb_array",
    ) -> None:
        super().__init__(action_low, action_high, num_points, point_noise_std_m, render_mode)
        self._bar_model = load_asset_model(self.asset_file)
        self._bar_body = self._bar_model.body("bar").id
        self.bar_length_m = self.bar_width_m = self.bar_yaw_rad = float("nan")
        self.bar_centre_m = np.zeros(2)

    # ------------------------------------------------------------------ AttemptEnv hooks

    def hidden_param_range(self) -> tuple[float, float]:
        """The uniform prior of the CoM offset for this bar (its length is visible): +-`com_offset_limit_m`."""
        limit_m = com_offset_limit_m(self.bar_length_m)
        return -limit_m, limit_m

    def _sample_instance(self, options: dict[str, Any]) -> float:
        rng = self.np_random
        self.bar_length_m = float(rng.uniform(*self.bar_length_range_m))
        self.bar_width_m = float(rng.uniform(*self.bar_width_range_m))
        self.bar_yaw_rad = float(rng.uniform(*self.bar_yaw_range_rad))
        self.bar_centre_m = rng.uniform(-self.bar_centre_range_m, self.bar_centre_range_m, size=2)
        low_m, limit_m = self.hidden_param_range()
        com_offset_m = self.hidden_param_option(options)
        if com_offset_m is None:  # the prior, or one OOD segment of it (normalised by this bar's limit)
            return self.hidden_value_in_segment(options, float(rng.uniform(low_m, limit_m)), low_m, limit_m)
        if abs(com_offset_m) > limit_m:
            raise ValueError(
                f'reset option "hidden_param" (CoM offset) must be within +-{limit_m:.3f} m for this bar, '
                f"got {com_offset_m} m"
            )
        return com_offset_m

    def _make_model(self) -> mujoco.MjModel:
        model = self._bar_model
        half_size = np.array([self.bar_length_m / 2.0, self.bar_width_m / 2.0, self.bar_width_m / 2.0])
        geom = model.geom("bar")
        geom.size[:] = half_size
        geom.rbound[:] = np.linalg.norm(half_size)  # collision bounds must follow the new size
        model.geom_aabb[geom.id] = np.concatenate([np.zeros(3), half_size])
        body = model.body("bar")
        body.mass[:] = self.bar_mass_kg
        body.ipos[:] = [self.hidden_param, 0.0, 0.0]
        side_m2 = self.bar_width_m**2
        body.inertia[:] = self.bar_mass_kg / 12.0 * np.array(
            [2.0 * side_m2, self.bar_length_m**2 + side_m2, self.bar_length_m**2 + side_m2]
        )
        return model

    def _init_scene(self) -> None:
        self._place_bar()
        self.place_hand(self.hand_park_pos_m, self.bar_yaw_rad)

    def _place_bar(self) -> None:
        """Put the bar (a free body by default) at the instance's initial pose, resting on the table."""
        self._set_free_pose("bar", np.append(self.bar_centre_m, self.bar_width_m / 2.0), self.bar_yaw_rad)

    def _object_geom_ids(self) -> np.ndarray:
        return np.array([self.geom_id("bar")])

    # ------------------------------------------------------------------ shared helpers

    def bar_point(self, along_m: float, across_m: float, up_m: float) -> np.ndarray:
        """World point at bar-frame coordinates of the instance's *initial* pose (x along the bar, z up)."""
        cos_yaw, sin_yaw = math.cos(self.bar_yaw_rad), math.sin(self.bar_yaw_rad)
        return np.array(
            [
                self.bar_centre_m[0] + cos_yaw * along_m - sin_yaw * across_m,
                self.bar_centre_m[1] + sin_yaw * along_m + cos_yaw * across_m,
                self.bar_width_m / 2.0 + up_m,
            ]
        )

    def bar_axis(self) -> np.ndarray:
        """Current unit vector along the bar (its local +x axis) in the world frame."""
        return self.data.body("bar").xmat.reshape(3, 3)[:, 0].copy()

    def bar_speed(self) -> tuple[float, float]:
        """The bar's current angular (rad/s) and linear (m/s, of its body origin) speed."""
        velocity = self.data.cvel[self._bar_body]  # (angular, linear about the subtree CoM) in the world frame
        angular = np.linalg.norm(velocity[:3])
        linear = np.linalg.norm(velocity[3:] + np.cross(velocity[:3], self.data.xpos[self._bar_body] -
                                                         self.data.subtree_com[self.model.body_rootid[self._bar_body]]))
        return float(angular), float(linear)

    def bar_at_rest_ratio(self) -> float:
        """The bar's speed as a multiple of the rest bounds `rest_rad_s` / `rest_m_s` (< 1: at rest)."""
        angular, linear = self.bar_speed()
        return max(angular / self.rest_rad_s, linear / self.rest_m_s)

    def bar_centre(self) -> np.ndarray:
        """Current world position of the bar's geometric middle (not its CoM)."""
        return self.data.body("bar").xpos.copy()

    def place_hand(self, pos_m: np.ndarray, yaw_rad: float) -> None:
        """Teleport the hand and its mocap target together (at rest) to a pose in free space."""
        self._set_free_pose("hand", pos_m, yaw_rad)
        self.data.mocap_pos[self.model.body_mocapid[self.body_id("target")]] = pos_m
        self.data.mocap_quat[self.model.body_mocapid[self.body_id("target")]] = yaw_quat(yaw_rad)
        mujoco.mj_forward(self.model, self.data)

    def _set_free_pose(self, body: str, pos_m: np.ndarray, yaw_rad: float) -> None:
        joint = self.model.body(body).jntadr[0]
        qpos_adr, qvel_adr = self.model.jnt_qposadr[joint], self.model.jnt_dofadr[joint]
        self.data.qpos[qpos_adr : qpos_adr + 7] = np.concatenate([pos_m, yaw_quat(yaw_rad)])
        self.data.qvel[qvel_adr : qvel_adr + 6] = 0.0
