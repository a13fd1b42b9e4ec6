"""The `sim` backend: the MuJoCo task stands in for the robot (noisy clouds, real physics), so `scout-record`
makes recordings in exactly the format a real robot session gives (the shipped sample is one)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from lerobot_scout.envs import NAMESPACE, TASKS
from lerobot_scout.robots.scout_franka.backend import AttemptBackend, AttemptResult
from lerobot_scout.robots.scout_franka.config_scout_franka import ScoutFrankaConfig
from lerobot_scout.robots.scout_franka.primitives import Step

# robot task -> the LeRobot env type of the simulated task that stands in for it
SIM_ENV_TYPES = {"pick_bar": "scout_pick_bar", "push_bar": "scout_push_bar", "door": "scout_ambiguous_door"}


def sim_gym_id(task: str) -> str:
    """The registered gym id of the simulated twin of a robot task (looked up in `TASKS`, never hard-coded)."""
    env_type = SIM_ENV_TYPES[task]
    return next(f"{NAMESPACE}/{gym_task}" for gym_task, (_, kind) in TASKS.items() if kind == env_type)


def privileged_hidden_param(env: gym.Env, info: dict) -> float:
    """The hidden value from `info["privileged"]` (current tasks), the old top-level key, or the env itself."""
    source = info.get("privileged", info)
    if "hidden_param" in source:
        return float(source["hidden_param"])
    return float(env.unwrapped.hidden_param)


class SimBackend(AttemptBackend):
    fixed_point_order = True

    def __init__(self, config: ScoutFrankaConfig) -> None:
        self.config = config
        self._env: gym.Env | None = None
        self._hidden_param = float("nan")

    @property
    def is_connected(self) -> bool:
        return self._env is not None

    def connect(self) -> None:
        self._env = gym.make(sim_gym_id(self.config.task), num_points=self.config.num_points,
                             point_noise_std_m=self.config.sim_point_noise_std_m).unwrapped

    def disconnect(self) -> None:
        if self._env is not None:
            self._env.close()
        self._env = None

    def start_episode(self, episode_index: int | None, hidden_param: float | None) -> tuple[np.ndarray, float]:
        """The instance of `sim_seed` (one bar, as on the real table) with the given hidden value."""
        self.require_connected()
        options = {} if hidden_param is None else {"hidden_param": float(hidden_param)}
        observation, _ = self._env.reset(seed=self.config.sim_seed, options=options)
        self._hidden_param = float(self._env.unwrapped.hidden_param)
        return observation["environment_state"][0], self._hidden_param

    def attempt(self, action: np.ndarray, plan: list[Step]) -> AttemptResult:
        self.require_connected()
        observation, _, _, _, info = self._env.step(np.asarray(action, dtype=np.float32))
        a = self.config.action_dim
        return AttemptResult(executed_action=observation["agent_pos"][:a].copy(),
                             outcome=observation["environment_state"][1], scene=observation["environment_state"][0],
                             is_success=bool(info["is_success"]), hidden_param=privileged_hidden_param(self._env, info))
