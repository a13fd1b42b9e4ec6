"""What Open Box and Turn Faucet share: a finger on three stiff slide servos pushing a mechanism whose hidden mode
is discrete (which joint is locked, which way it turns), with one force threshold on the whole motion."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from .base import AttemptEnv


class FingerPushEnv(AttemptEnv):
    """A task where a finger pushes on a mechanism with a discrete hidden mode, in one Cartesian motion that stalls
    as a whole.

    The model has position actuators `hand_x`, `hand_y`, `hand_z` on slide joints of the hand body (whose XML
    position is `hand_start_m`), a touch sensor `fingertip` around the finger, and a body `scene` holding the
    object and the hand, shifted per instance by up to `scene_shift_range_m` in x and y (the cameras stay put).
    One attempt drives the finger's setpoint in a straight line from its start to the action (a world point) at
    `hand_speed_m_s`. As soon as the fingertip's contact force exceeds `stall_force_n` the whole motion stops
    and the finger holds where it is (a force-guarded move, as a real arm's collision detection does): pushing
    against a locked joint or a joint limit in any direction ends the attempt there, so no single motion can
    work the wrong mechanism with one axis while opening the right one with another. Then the scene settles
    with the finger held: the outcome is judged and observed only once the part is at rest
    (`part_speed() < 1` for `rest_checks` checks, at most `max_settle_s`).
    """

    hand_start_m: tuple[float, float, float] = (0.0, 0.0, 0.0)  # the hand body's XML position (before the shift)
    hand_speed_m_s = 0.3
    # The guard: the fingertip's contact force, low-pass filtered with `force_filter_s` (so the brief impact of
    # touching a part does not count), stops the motion above `stall_force_n`. Opening the right way keeps the
    # filtered force below ~9 N; a locked joint or a joint limit drives it to the servos' 60 N limit.
    stall_force_n = 25.0
    force_filter_s = 0.03
    max_settle_s = 1.5  # the part must come to rest within this time after the motion, or the attempt fails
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
        self._hand_qpos = model.jnt_qposadr[model.actuator_trnid[self._hand_actuators, 0]]
        self._touch = model.sensor_adr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, "fingertip")]
        self._scene_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "scene")
        self.shift_m = np.zeros(3)  # this instance's shift of the `scene` body (world frame, metres)
        self.stalled = False  # whether the latest attempt's motion was stopped by the force threshold

    # ------------------------------------------------------------------ what a task adds

    def part_speed(self) -> float:
        """The moving part's speed as a multiple of its documented rest bound (< 1: at rest)."""
        raise NotImplementedError

    # ------------------------------------------------------------------ AttemptEnv hooks

    def _sample_instance(self, options: dict[str, Any]) -> float:
        # Both draws always happen, so a seed gives the same visible scene for every mode.
        mode = int(self.np_random.integers(len(self.mode_names)))
        self.shift_m = np.append(self.np_random.uniform(-1.0, 1.0, size=2) * self.scene_shift_range_m, 0.0)
        fixed = self.hidden_param_option(options)
        if fixed is None:
            return mode
        if fixed not in range(len(self.mode_names)):
            modes = ", ".join(f"{index} ({name})" for index, name in enumerate(self.mode_names))
            raise ValueError(f'reset option "hidden_param" must be one of {modes}; got {fixed}')
        return int(fixed)

    def _make_model(self) -> mujoco.MjModel:
        self._model.body_pos[self._scene_body] = self.shift_m
        return self._model

    def fingertip_force_n(self) -> float:
        """Sum of the normal contact forces on the finger now (the touch sensor)."""
        return float(self.data.sensordata[self._touch])

    def _execute_attempt(self, action: np.ndarray) -> None:
        # The servo setpoints are the slide-joint displacements from the finger's (shifted) start.
        start_m = np.asarray(self.hand_start_m) + self.shift_m
        filtered_force_n = 0.0
        gain = self.model.opt.timestep / self.force_filter_s

        def guard() -> bool:
            nonlocal filtered_force_n
            filtered_force_n += gain * (self.fingertip_force_n() - filtered_force_n)
            return filtered_force_n > self.stall_force_n

        self.stalled = self.move_actuators(self._hand_actuators, action - start_m, self.hand_speed_m_s, stop=guard)
        if self.stalled:  # hold the finger where the force guard stopped it
            self.data.ctrl[self._hand_actuators] = self.data.qpos[self._hand_qpos]
        self.simulate_until_rest(self.part_speed, 1.0, self.max_settle_s)


# The blind action the audit found before the force guard (issue 8): this finger target plus the instance's shift
# opened the Open Box lid in both modes in 40 of 40 instances (per-axis servos kept driving past a locked joint).
AUDIT_BLIND_TARGET_M = {"OpenBoxEnv": (-0.06, 0.25, 0.30)}


def blind_search_actions(env: FingerPushEnv, rng: np.random.Generator, grid_per_axis: int, num_random: int) -> np.ndarray:
    """Candidate blind solutions for the instance `env` was reset to: a grid over the action box, uniform random
    actions and the audit's blind action (shifted with the instance)."""
    low, high = env.action_space.low, env.action_space.high
    axes = [np.linspace(low[i], high[i], grid_per_axis) for i in range(3)]
    actions = [np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3),
               rng.uniform(low, high, size=(num_random, 3))]
    if type(env).__name__ in AUDIT_BLIND_TARGET_M:
        actions.append((np.asarray(AUDIT_BLIND_TARGET_M[type(env).__name__]) + env.shift_m)[None])
    return np.clip(np.concatenate(actions), low, high).astype(np.float32)


def both_mode_actions(env: FingerPushEnv, seed: int, actions: np.ndarray) -> np.ndarray:
    """The actions that succeed in mode 0 and in mode 1 of instance `seed` (physics only, no clouds; the same
    seed gives the same visible instance in both modes). Leaves `env` reset to mode 1 of that instance."""
    env.reset(seed=seed, options={"hidden_param": 0})
    works_in_0 = np.array([env.judge_attempt(action) for action in actions])
    env.reset(seed=seed, options={"hidden_param": 1})
    return np.array([action for action in actions[works_in_0] if env.judge_attempt(action)]).reshape(-1, 3)
