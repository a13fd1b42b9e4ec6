"""`ScoutFranka`: a LeRobot `Robot` whose `send_action` is one whole, blocking attempt (docs/interaction_contract.md).

Observation features are the contract's: `environment_state` (2, N, 3) [current scene; outcome of the previous
attempt] and the previous executed action plus the outcome flag, under the dataset's state names. Action features
are the dataset's action names (`x`, `y`, `z`, and `dx`, `dy`, `dz` for the door). Every action is checked against
the workspace box and its plan against the speed limit before the backend sees it. `start_episode` begins an
instance (a recorded episode, a simulated instance, or the real scene on the table).
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np

from lerobot.robots.robot import Robot

from lerobot_scout.converters.lerobot_writer import dataset_features
from lerobot_scout.robots.scout_franka.backend import AttemptBackend, AttemptResult, NotConnectedError
from lerobot_scout.robots.scout_franka.config_scout_franka import ScoutFrankaConfig
from lerobot_scout.robots.scout_franka.primitives import check_action, check_plan, plan_attempt

logger = logging.getLogger(__name__)


def make_backend(config: ScoutFrankaConfig) -> AttemptBackend:
    if config.backend == "replay":
        from lerobot_scout.robots.scout_franka.replay import ReplayBackend

        return ReplayBackend(config)
    if config.backend == "sim":
        from lerobot_scout.robots.scout_franka.sim import SimBackend

        return SimBackend(config)
    from lerobot_scout.robots.scout_franka.hardware import HardwareBackend

    return HardwareBackend(config)


class ScoutFranka(Robot):
    config_class = ScoutFrankaConfig
    name = "scout_franka"

    def __init__(self, config: ScoutFrankaConfig, backend: AttemptBackend | None = None) -> None:
        super().__init__(config)
        self.config = config
        self.backend = backend if backend is not None else make_backend(config)
        features = dataset_features(config.num_points, config.action_dim)
        self.state_names: list[str] = features["observation.state"]["names"]
        self.action_names: list[str] = features["action"]["names"]
        self.hidden_param = float("nan")
        self.last_result: AttemptResult | None = None
        self._rng = np.random.default_rng(0)
        self._point_index: np.ndarray | None = None
        self._point_count = 0
        self._scene = np.zeros((config.num_points, 3), np.float32)
        self._outcome = np.zeros((config.num_points, 3), np.float32)
        self._previous_action = np.zeros(config.action_dim, np.float32)
        self._has_outcome = False
        self._episode_started = False

    # -- LeRobot Robot API ----------------------------------------------------------------------------------
    @property
    def observation_features(self) -> dict:
        return {"environment_state": (2, self.config.num_points, 3), **dict.fromkeys(self.state_names, float)}

    @property
    def action_features(self) -> dict:
        return dict.fromkeys(self.action_names, float)

    @property
    def is_connected(self) -> bool:
        return self.backend.is_connected

    @property
    def is_calibrated(self) -> bool:
        return True  # the extrinsics file is the calibration; the hardware backend refuses to connect without it

    def connect(self, calibrate: bool = True) -> None:
        self.backend.connect()

    def calibrate(self) -> None:
        """Nothing to do on the robot: calibrate the extrinsics as docs/real_robot.md says."""

    def configure(self) -> None:
        pass

    def disconnect(self) -> None:
        self.backend.disconnect()

    def get_observation(self) -> dict[str, Any]:
        if not self.is_connected:
            raise NotConnectedError(f"{self} is not connected; call connect() first")
        if not self._episode_started:
            raise RuntimeError("call start_episode() before get_observation()")
        observation: dict[str, Any] = {"environment_state": np.stack([self._scene, self._outcome])}
        state = np.append(self._previous_action, np.float32(self._has_outcome))
        observation.update({name: float(value) for name, value in zip(self.state_names, state)})
        return observation

    def send_action(self, action: dict[str, Any]) -> dict[str, Any]:
        """Run one whole attempt; returns the executed action (replay: the served recorded attempt's)."""
        missing = [name for name in self.action_names if name not in action]
        if missing:
            raise KeyError(f"action is missing key(s) {missing}; expected keys {self.action_names}")
        return self._attempt(np.array([float(action[name]) for name in self.action_names]))

    # -- episodes and attempts ------------------------------------------------------------------------------
    def start_episode(self, episode_index: int | None = None, hidden_param: float | None = None,
                      seed: int | None = None) -> None:
        """Begin an instance and observe its scene; `seed` draws which of the recorded points are observed."""
        if not self.is_connected:
            raise NotConnectedError(f"{self} is not connected; call connect() first")
        self._rng = np.random.default_rng(seed)
        scene, self.hidden_param = self.backend.start_episode(episode_index, hidden_param)
        self._point_index, self._point_count = None, len(scene)
        if self.backend.fixed_point_order:
            self._point_index = self._draw_index(len(scene))
        self._scene = self._sample(scene)
        self._outcome = np.zeros((self.config.num_points, 3), np.float32)
        self._previous_action = np.zeros(self.config.action_dim, np.float32)
        self._has_outcome = False
        self._episode_started = True
        self.last_result = None

    def _attempt(self, action: np.ndarray) -> dict[str, float]:
        if not self.is_connected:
            raise NotConnectedError(f"{self} is not connected; call connect() first")
        if not self._episode_started:
            raise RuntimeError("call start_episode() before send_action()")
        check_action(self.config, action)
        plan = plan_attempt(self.config, action, self._scene, self.backend.viewpoint_m)
        check_plan(self.config, plan)
        result = self.backend.attempt(action, plan)
        self._outcome = self._sample(np.asarray(result.outcome, dtype=np.float32))
        self._scene = self._sample(np.asarray(result.scene, dtype=np.float32))
        self._previous_action = np.asarray(result.executed_action, dtype=np.float32)
        self._has_outcome = True
        self.last_result = result
        return {name: float(value) for name, value in zip(self.action_names, self._previous_action)}

    @property
    def num_recorded_episodes(self) -> int | None:
        return self.backend.num_episodes

    @property
    def attempts_left(self) -> int | None:
        return self.backend.attempts_left

    def _draw_index(self, count: int) -> np.ndarray:
        n = self.config.num_points
        if count == n:
            return np.arange(n)
        return np.sort(self._rng.choice(count, size=n, replace=count < n))

    def _sample(self, points: np.ndarray) -> np.ndarray:
        """Exactly N points: the episode's fixed subset (ordered backends), else a fresh draw (live clouds)."""
        if len(points) == 0:
            raise ValueError("a cloud with no points reached the robot; backends must raise instead")
        if self._point_index is None or len(points) != self._point_count:
            return points[self._draw_index(len(points))].astype(np.float32)
        return points[self._point_index].astype(np.float32)
