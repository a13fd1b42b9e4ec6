"""Turn Faucet: turn a lever handle whose hidden turning direction is counterclockwise or clockwise.

The lever sits on a vertical pivot whose joint range opens to one side only (mode 0: counterclockwise seen from
above, mode 1: clockwise); the instance sets the range, so both modes look identical. A finger on three
force-limited slide servos starts inside the slot at the lever's tip and moves in a straight line to the
commanded point at constant speed: pushing towards -y turns a counterclockwise lever, towards +y a clockwise
one, and the wrong push stalls against the joint limit (the motion is force-guarded as a whole, see
`FingerPushEnv`). Success, judged after the lever has settled with the finger held where it stopped: the lever
turned by at least `OPEN_ANGLE_RAD` and at rest (pivot speed < `REST_RAD_S`). The outcome is the handle's point cloud (turned or
not), which tells the policy the direction. The faucet (with the finger's start) is shifted on the table per
instance.

Action: the 3-D final target of the finger (world frame, metres). Two valid options, one per direction.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .base import load_asset_model
from .finger_push import FingerPushEnv

COUNTERCLOCKWISE, CLOCKWISE = 0, 1


class TurnFaucetEnv(FingerPushEnv):
    """Turn a faucet lever whose direction is hidden (see the module docstring)."""

    cloud_hidden_geom_groups = (2,)  # the hand (group 2) never occludes the handle in the point cloud
    mode_names = ("counterclockwise", "clockwise")
    hand_start_m = (-0.1, 0.0, 0.169)  # in the lever's slot, 10 cm from the pivot (the `hand` body in the XML)

    PIVOT_M = (0.0, 0.0, 0.15)  # before the shift
    TURN_RANGE_RAD = 1.2  # the pivot turns from 0 to +-TURN_RANGE_RAD
    OPEN_ANGLE_RAD = 0.7
    REST_RAD_S = 0.05  # the lever counts as at rest below this pivot speed
    ACTION_LOW = (-0.3, -0.25, 0.1)
    ACTION_HIGH = (0.1, 0.25, 0.4)
    EXPERT_ANGLE_RAD = 1.0  # the expert moves the finger to the slot's position with the lever turned this far

    def __init__(self, num_points: int = 1200, point_noise_std_m: float = 0.0, render_mode: str | None = "rgb_array"):
        model = load_asset_model("turn_faucet.xml")
        super().__init__(model, self.ACTION_LOW, self.ACTION_HIGH, num_points, point_noise_std_m, render_mode)
        self._pivot = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "pivot")
        self._pivot_qpos = model.jnt_qposadr[self._pivot]
        self._pivot_qvel = model.jnt_dofadr[self._pivot]

    def _make_model(self) -> mujoco.MjModel:
        sign = 1.0 if int(self.hidden_param) == COUNTERCLOCKWISE else -1.0
        self._model.jnt_range[self._pivot] = sorted((0.0, sign * self.TURN_RANGE_RAD))
        return super()._make_model()

    def _object_geom_ids(self) -> np.ndarray:
        return self.geom_ids_of_bodies("handle")

    def part_speed(self) -> float:
        """The pivot's speed as a multiple of its rest bound (< 1: at rest)."""
        return abs(self.data.qvel[self._pivot_qvel]) / self.REST_RAD_S

    def _is_success(self) -> bool:
        turned = abs(self.data.qpos[self._pivot_qpos]) >= self.OPEN_ANGLE_RAD
        return bool(turned and self.part_speed() < 1.0)

    def expert_action(self) -> np.ndarray:
        """The finger's start point rotated about the pivot by `EXPERT_ANGLE_RAD` in the lever's direction."""
        sign = 1.0 if int(self.hidden_param) == COUNTERCLOCKWISE else -1.0
        angle_rad = sign * self.EXPERT_ANGLE_RAD
        offset = np.subtract(self.hand_start_m, self.PIVOT_M)
        cos, sin = np.cos(angle_rad), np.sin(angle_rad)
        rotated = [cos * offset[0] - sin * offset[1], sin * offset[0] + cos * offset[1], offset[2]]
        return (np.asarray(self.PIVOT_M) + rotated + self.shift_m).astype(np.float32)
