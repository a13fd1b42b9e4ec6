"""Open Box: open a lid whose hidden mechanism is a rear hinge or a sideways rail.

Both mechanisms look identical: the lid carries a hinge along its rear edge and a slide rail along +y, and the
instance locks one of them with an equality constraint (mode 0: hinged, mode 1: sliding). A finger on three
force-limited slide servos starts under the lid's front tab, next to the tab's flange, and moves in a straight
line to the commanded point at constant speed. Lifting opens a hinged lid; pushing towards +y slides a sliding
lid off the box; the wrong push stalls against the locked joint and leaves the lid closed, which tells the
policy which mechanism it faces. The motion is force-guarded as a whole (`FingerPushEnv`): a push with both a
lifting and a sideways part stalls in both modes, so no single action opens both (no blind solution).
Success, judged after the lid has settled with the finger held where it stopped: hinge angle >=
`HINGE_OPEN_RAD` or slide >= `SLIDE_OPEN_M`, with the lid at rest (hinge speed < `REST_HINGE_RAD_S` and slide
speed < `REST_SLIDE_M_S`). The box (with the finger's start) is shifted on the table per instance.

Action: the 3-D final target of the finger (world frame, metres). Two valid options, one per mechanism.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .base import load_asset_model
from .finger_push import FingerPushEnv

HINGED, SLIDING = 0, 1


class OpenBoxEnv(FingerPushEnv):
    """Open a box lid whose mechanism (hinge or rail) is hidden (see the module docstring)."""

    cloud_hidden_geom_groups = (2,)  # the hand (group 2) never occludes the box in the point cloud
    mode_names = ("hinged", "sliding")
    hand_start_m = (-0.14, 0.014, 0.084)  # under the tab, next to its flange (the `hand` body in the XML)

    HINGE_OPEN_RAD = 0.75
    SLIDE_OPEN_M = 0.15  # of the rail's 0.18 m
    REST_HINGE_RAD_S = 0.05  # the lid counts as at rest below these joint speeds
    REST_SLIDE_M_S = 0.01
    ACTION_LOW = (-0.35, -0.25, 0.02)
    ACTION_HIGH = (0.1, 0.25, 0.35)
    # Final finger point per mechanism before the shift: up and back along the lid's opening arc / sideways
    # along the rail.
    EXPERT_TARGETS_M = {HINGED: (-0.03, 0.014, 0.28), SLIDING: (-0.14, 0.204, 0.084)}

    def __init__(self, num_points: int = 1200, point_noise_std_m: float = 0.0, render_mode: str | None = "rgb_array"):
        model = load_asset_model("open_box.xml")
        super().__init__(model, self.ACTION_LOW, self.ACTION_HIGH, num_points, point_noise_std_m, render_mode)
        joint = lambda name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)  # noqa: E731
        self._hinge_qpos = model.jnt_qposadr[joint("lid_hinge")]
        self._slide_qpos = model.jnt_qposadr[joint("lid_slide")]
        self._hinge_qvel = model.jnt_dofadr[joint("lid_hinge")]
        self._slide_qvel = model.jnt_dofadr[joint("lid_slide")]
        self._locks = {
            mode: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, name)
            for mode, name in ((HINGED, "lock_slide"), (SLIDING, "lock_hinge"))
        }

    def _init_scene(self) -> None:
        for mode, lock in self._locks.items():
            self.data.eq_active[lock] = mode == int(self.hidden_param)

    def _object_geom_ids(self) -> np.ndarray:
        return self.geom_ids_of_bodies("box", "lid")

    def part_speed(self) -> float:
        """The lid's joint speeds as a multiple of their rest bounds (< 1: at rest)."""
        return max(
            abs(self.data.qvel[self._hinge_qvel]) / self.REST_HINGE_RAD_S,
            abs(self.data.qvel[self._slide_qvel]) / self.REST_SLIDE_M_S,
        )

    def _is_success(self) -> bool:
        hinge_rad = self.data.qpos[self._hinge_qpos]
        slide_m = self.data.qpos[self._slide_qpos]
        opened = hinge_rad >= self.HINGE_OPEN_RAD or slide_m >= self.SLIDE_OPEN_M
        return bool(opened and self.part_speed() < 1.0)

    def expert_action(self) -> np.ndarray:
        """The final finger point that opens this mechanism."""
        return (np.asarray(self.EXPERT_TARGETS_M[int(self.hidden_param)]) + self.shift_m).astype(np.float32)
