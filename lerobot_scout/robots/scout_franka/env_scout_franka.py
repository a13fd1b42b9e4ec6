"""`--env.type=scout_franka`: the `scout_franka` robot as a gymnasium env, so the stock `lerobot-eval` runs a SCOUT
checkpoint (or a baseline) on the robot or on a recording (LeRobot's precedent: `lerobot.rl.gym_manipulator.RobotEnv`
with `HILSerlRobotEnvConfig` nesting a `RobotConfig`). In LeRobot 0.4.4 this is the one stock loop that delivers the
(2, N, 3) cloud to a third-party policy (`lerobot-record` and async inference cannot carry it).

One step is one attempt (`ScoutFranka.send_action`), rewarded like the simulated tasks. The action is clipped to the
box whose whole plan stays in the workspace (`info["action_clipped"]`), as the simulated tasks clip to theirs.
`reset(seed=s)` on a recording serves recorded episode `s % num_episodes` (or `options["episode_index"]`), so
`--eval.n_episodes=k * num_episodes` evaluates every recorded instance k times.

Attempts are counted exactly from per-attempt records, never from `lerobot-eval`'s `sum_reward` (which takes one
step of the next episode, LeRobot 0.4.4): with `--env.attempt_log_dir=DIR` every attempt appends a JSON line to
`DIR/attempts.jsonl`, and every seeded episode keeps its observations in `DIR/observations_seed<seed>.npz` (what the
policy saw, for the belief probe). Episodes that a vector env starts by autoreset (no seed) are logged with seed
null and not counted.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import register, registry
from lerobot.configs.types import PolicyFeature
from lerobot.envs.configs import EnvConfig
from lerobot.robots.utils import make_robot_from_config

from lerobot_scout.benchmark.counting import EpisodeRecord
from lerobot_scout.envs import NAMESPACE
from lerobot_scout.envs.base import attempt_reward
from lerobot_scout.envs.lerobot_config import ScoutGymEnvIds, contract_env_features
from lerobot_scout.robots.scout_franka.config_scout_franka import ScoutFrankaConfig

GYM_TASK = "ScoutFranka-v0"
DEFAULT_MAX_ATTEMPTS = 10  # the paper's real-robot budget
ATTEMPT_LOG_FILE = "attempts.jsonl"

if f"{NAMESPACE}/{GYM_TASK}" not in registry:
    register(id=f"{NAMESPACE}/{GYM_TASK}", entry_point=f"{__name__}:ScoutFrankaEnv",
             max_episode_steps=DEFAULT_MAX_ATTEMPTS)


class ScoutFrankaEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, robot_config: ScoutFrankaConfig | None = None, attempt_log_dir: str | Path | None = None,
                 render_mode: str | None = "rgb_array", robot: Any = None) -> None:
        self.robot_config = robot_config if robot_config is not None else ScoutFrankaConfig()
        self.robot = robot if robot is not None else make_robot_from_config(self.robot_config)
        self.render_mode = "rgb_array"
        self.attempt_log_dir = None if attempt_log_dir is None else Path(attempt_log_dir)
        config = self.robot_config
        a, n = config.action_dim, config.num_points
        low = np.array(config.workspace_min_m, dtype=np.float32)
        high = np.array(config.workspace_max_m, dtype=np.float32)
        if config.task != "door":  # the approach and lift waypoints rise above the commanded point
            high[2] -= max(config.approach_height_m, config.lift_height_m if config.task == "pick_bar" else 0.0)
        if a == 6:
            low, high = np.append(low, [-1.0] * 3), np.append(high, [1.0] * 3)
        self.action_space = spaces.Box(low=low.astype(np.float32), high=high.astype(np.float32), dtype=np.float32)
        self.observation_space = spaces.Dict({
            "environment_state": spaces.Box(-np.inf, np.inf, shape=(2, n, 3), dtype=np.float32),
            "agent_pos": spaces.Box(-np.inf, np.inf, shape=(a + 1,), dtype=np.float32)})
        if not self.robot.is_connected:
            self.robot.connect()
        self._seed: int | None = None
        self._episode_index: int | None = None
        self._attempt = 0
        self._frames: list[dict[str, np.ndarray]] = []
        self._resets = 0

    def _observation(self) -> dict[str, np.ndarray]:
        raw = self.robot.get_observation()
        state = np.array([raw[name] for name in self.robot.state_names], dtype=np.float32)
        return {"environment_state": raw["environment_state"].astype(np.float32), "agent_pos": state}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        num_episodes = self.robot.num_recorded_episodes
        episode_index = options.get("episode_index")
        if episode_index is None and num_episodes:
            episode_index = (seed if seed is not None else self._resets) % num_episodes
        self.robot.start_episode(episode_index, options.get("hidden_param"), seed=seed)
        self._seed, self._episode_index, self._attempt = seed, episode_index, 0
        self._resets += 1
        observation = self._observation()
        self._frames = [observation]
        return observation, {"is_success": False, "action_clipped": False}

    def step(self, action: np.ndarray):
        action = np.asarray(action, dtype=np.float32)
        clipped = np.clip(action, self.action_space.low, self.action_space.high)
        executed = self.robot.send_action(dict(zip(self.robot.action_names, clipped.tolist())))
        result = self.robot.last_result
        self._attempt += 1
        observation = self._observation()
        self._frames.append(observation)
        attempts_left = self.robot.attempts_left
        info = {"is_success": bool(result.is_success), "action_clipped": bool((clipped != action).any()),
                "commanded_distance_m": float(result.details.get("commanded_distance_m", 0.0)),
                "privileged": {"hidden_param": float(result.hidden_param)}}
        self._log_attempt(action, executed, result, info)
        truncated = attempts_left is not None and attempts_left <= 0 and not result.is_success
        return observation, attempt_reward(result.is_success), bool(result.is_success), truncated, info

    def _log_attempt(self, commanded: np.ndarray, executed: dict, result, info: dict) -> None:
        if self.attempt_log_dir is None:
            return
        self.attempt_log_dir.mkdir(parents=True, exist_ok=True)
        record = {"seed": self._seed, "episode_index": self._episode_index, "attempt": self._attempt,
                  "commanded": commanded.tolist(), "executed": list(executed.values()),
                  "served_attempt": result.details.get("served_attempt"),
                  "commanded_distance_m": info["commanded_distance_m"], "is_success": info["is_success"],
                  "hidden_param": float(result.hidden_param), "pid": os.getpid()}
        with open(self.attempt_log_dir / ATTEMPT_LOG_FILE, "a") as handle:
            handle.write(json.dumps(record) + "\n")
        if self._seed is not None:
            np.savez(self.attempt_log_dir / f"observations_seed{self._seed}.npz",
                     environment_state=np.stack([f["environment_state"] for f in self._frames]),
                     agent_pos=np.stack([f["agent_pos"] for f in self._frames]),
                     hidden_param=np.float32(result.hidden_param))

    def render(self) -> np.ndarray:
        """(240, 320, 3) uint8 top view of the task frame: scene points grey, outcome points red."""
        image = np.full((240, 320, 3), 255, dtype=np.uint8)
        raw = self.robot.get_observation()["environment_state"]
        low, high = np.array(self.robot_config.workspace_min_m[:2]), np.array(self.robot_config.workspace_max_m[:2])
        for cloud, colour in ((raw[0], (90, 90, 90)), (raw[1], (220, 40, 40))):
            if not np.any(cloud):
                continue
            uv = (cloud[:, :2] - low) / (high - low)
            cols = np.clip((uv[:, 0] * 319).astype(int), 0, 319)
            rows = np.clip(((1.0 - uv[:, 1]) * 239).astype(int), 0, 239)
            image[rows, cols] = colour
        return image

    def close(self) -> None:
        if self.robot.is_connected:
            self.robot.disconnect()


def read_attempt_log(log_dir: Path) -> list[EpisodeRecord]:
    """The seeded episodes of an attempt log, in seed order, each with its per-attempt success flags (for
    `lerobot_scout.benchmark.counting.count_episodes`)."""
    records: dict[int, EpisodeRecord] = {}
    path = Path(log_dir) / ATTEMPT_LOG_FILE
    if not path.is_file():
        raise FileNotFoundError(f"no attempt log at {path}; run with --env.attempt_log_dir={log_dir}")
    for line in path.read_text().splitlines():
        entry = json.loads(line)
        if entry["seed"] is None:
            continue
        record = records.setdefault(entry["seed"], EpisodeRecord(seed=entry["seed"], hidden_param=entry["hidden_param"]))
        if entry["attempt"] != len(record.attempt_successes) + 1:
            raise ValueError(f"{path}: seed {entry['seed']} logged attempt {entry['attempt']} after "
                             f"{len(record.attempt_successes)}; the log mixes runs, use a new --env.attempt_log_dir")
        record.attempt_successes.append(bool(entry["is_success"]))
    return [records[seed] for seed in sorted(records)]


@EnvConfig.register_subclass("scout_franka")
@dataclass
class ScoutFrankaEnvConfig(ScoutGymEnvIds, EnvConfig):
    task: str | None = GYM_TASK
    fps: int = 4
    robot: ScoutFrankaConfig = field(default_factory=ScoutFrankaConfig)
    max_attempts: int = DEFAULT_MAX_ATTEMPTS
    attempt_log_dir: Path | None = None
    features: dict[str, PolicyFeature] = field(default_factory=dict)
    features_map: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.features, self.features_map = contract_env_features(self.robot.action_dim, self.robot.num_points)

    @property
    def gym_kwargs(self) -> dict:
        return {"robot_config": self.robot, "attempt_log_dir": self.attempt_log_dir,
                "max_episode_steps": self.max_attempts}
