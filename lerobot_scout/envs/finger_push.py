"""What Open Box and Turn Faucet share: a finger on three force-limited slide servos pushing a mechanism whose
hidden mode is discrete (which joint is locked, which way it turns)."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from .base import AttemptEnv
class FingerPushEnv(AttemptEnv):
    """A task where a finger on three force-limited slide servos pushes on a mechanism with a discrete hidden mode.

    The model has position actuators `hand_x`, `hand_y`, `hand_z` on slide joints of the hand body (whose XML
    position is `hand_start_m`), and a body `scene` holding the object and the hand, shifted per instance by up
    to `scene_shift_range_m` in x and y (the cameras stay put). One attempt drives the finger in a straight line
    from its start to the action (a world point) at `hand_speed_m_s`, then holds it there for `settle_steps`;
    the wrong push of a mode stalls at the actuators' force limit instead of driving through a locked joint.
    """

    hand_start_m: tuple[float, float, float] = (0.0, 0.0, 0.0)  # the hand body's XML position (before the shift)
    hand_speed_m_s = 0.5
    settle_steps = 100  # physics steps with the hand held at its final point before the outcome is observed
    scene_shift_range_m = 0.03
    mode_names: tuple[str, ...] = ()  # hidden_param = an index into this

    def __init__(
        self,
        model: mujoco.MjModel,
        action_low: np.ndarray,
        action_high: np.ndarray,
        num_points: int = 1200,
        point_noise_std_m: float = 0.0,
        render_mode: str | None = "rgb_array",
    ) -> None:
        super().__init__(action_low, action_high, num_points, point_noise_std_m, render_mode)
        self._model = model
        self._hand_actuators = np.array(
            [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"hand_{axis}") for axis in "xyz"]
        )
        self._scene_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "scene")
        self.shift_m = np.zeros(3)  # this instance's shift of the `scene` body (world frame, metres)

    def _sample_instance(self, options: dict[str, Any]) -> float:
        # Both draws always happen, so a seed gives the same visible scene for every mode.
        mode = int(self.np_random.integers(len(self.mode_names)))
        self.shift_m = np.append(self.np_random.uniform(-1.0, 1.0, size=2) * self.scene_shift_range_m, 0.0)
        fixed = self.hidden_param_option(options)
        if fixed is None:
            return mode
        if fixed not in range(len(self.mode_names)):
            modes = ", ".join(f"{index} ({name})" for index, name in enumerate(self.mode_names))
            raise ValueError(f"hidden_param must be one of {modes}; got {fixed}")
        return int(fixed)

    def _make_model(self) -> mujoco.MjModel:
        self._model.body_pos[self._scene_body] = self.shift_m
        return self._model

    def _execute_attempt(self, action: np.ndarray) -> None:
        # The servo setpoints are the slide-joint displacements from the finger's (shifted) start.
        start_m = np.asarray(self.hand_start_m) + self.shift_m
        self.move_actuators(self._hand_actuators, action - start_m, self.hand_speed_m_s)
        self.simulate(self.settle_steps)
