"""A synthetic tilting-bar task for tests and the quick demo: the hidden value shows only in the outcomes.

A bar (points on a box) lies at a random pose; its centre of mass sits at a hidden offset `u` along it. An
action is a grasp point; after the lift the bar hangs tilted about the grasp by an angle proportional to
(u - s), s being the grasp's position along the bar. So one look at the scene says nothing about u, while each
outcome says where u lies relative to the attempt. The expert grasps at u. Pure numpy, seeded, cheap; the
MuJoCo tasks in `lerobot_scout.envs` are the real benchmark.
"""

from __future__ import annotations

import numpy as np

from lerobot_scout.converters.rollout_format import Episode
from lerobot_scout.envs.base import attempt_reward

TASK = "pick up the bar level (synthetic)"
LIFT_HEIGHT_M = 0.1
TILT_RAD_PER_M = 4.0
MAX_TILT_RAD = 1.0
SUCCESS_TOLERANCE_M = 0.02


def _bar_points(rng: np.random.Generator, center: np.ndarray, yaw: float, length_m: float, num_points: int) -> np.ndarray:
    local = rng.uniform([-length_m / 2, -0.015, -0.015], [length_m / 2, 0.015, 0.015], size=(num_points, 3))
    return _place(local, center, yaw, 0.0, 0.0)


def _place(local: np.ndarray, center: np.ndarray, yaw: float, pivot_s: float, tilt: float) -> np.ndarray:
    """Rotate bar-frame points by `tilt` about the bar-frame pivot (pivot_s, 0, 0), then by yaw, then shift."""
    x, y, z = local[:, 0] - pivot_s, local[:, 1], local[:, 2]
    xt, zt = x * np.cos(tilt) - z * np.sin(tilt), x * np.sin(tilt) + z * np.cos(tilt)
    xt = xt + pivot_s
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([c * xt - s * y, s * xt + c * y, zt], axis=-1) + center


def generate_episode(rng: np.random.Generator, num_points: int = 256, attempts: int = 8,
                     expert_fraction: float = 0.3) -> Episode:
    """One episode: `attempts` frames, executing random grasps (and the expert's with `expert_fraction`)."""
    length_m = rng.uniform(0.4, 0.6)
    com_offset_m = rng.uniform(-0.35, 0.35) * length_m
    center = np.array([rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), 0.02])
    yaw = rng.uniform(-np.pi, np.pi)
    axis = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    expert = (center + com_offset_m * axis + [0, 0, 0.015]).astype(np.float32)

    env_state = np.zeros((attempts, 2, num_points, 3), np.float32)
    state = np.zeros((attempts, 4), np.float32)
    reward = np.zeros(attempts, np.float32)
    success = np.zeros(attempts, bool)
    for t in range(attempts):
        env_state[t, 0] = _bar_points(rng, center, yaw, length_m, num_points)
        if rng.random() < expert_fraction:
            executed = expert.copy()
        else:  # an informative failure: a grasp at least 5 cm from the centre of mass
            s = rng.uniform(-0.45, 0.45) * length_m
            while abs(s - com_offset_m) < 0.05:
                s = rng.uniform(-0.45, 0.45) * length_m
            executed = (center + s * axis + [0, 0, 0.015]).astype(np.float32)
        grasp_s = float(np.dot(executed - center, axis))
        success[t] = abs(grasp_s - com_offset_m) < SUCCESS_TOLERANCE_M
        reward[t] = attempt_reward(bool(success[t]))
        if t + 1 < attempts:
            tilt = float(np.clip(TILT_RAD_PER_M * (com_offset_m - grasp_s), -MAX_TILT_RAD, MAX_TILT_RAD))
            local = rng.uniform([-length_m / 2, -0.015, -0.015], [length_m / 2, 0.015, 0.015], size=(num_points, 3))
            env_state[t + 1, 1] = _place(local, center + [0, 0, LIFT_HEIGHT_M], yaw, grasp_s, tilt)
            state[t + 1] = [*executed, 1.0]
    return Episode(
        environment_state=env_state, state=state, action=np.tile(expert, (attempts, 1)), reward=reward,
        success=success, hidden_param=np.full(attempts, com_offset_m, np.float32), task=TASK,
    )


def generate_episodes(num_episodes: int, seed: int, num_points: int = 256, attempts: int = 8,
                      expert_fraction: float = 0.3) -> list[Episode]:
    rng = np.random.default_rng(seed)
    return [generate_episode(rng, num_points, attempts, expert_fraction) for _ in range(num_episodes)]
