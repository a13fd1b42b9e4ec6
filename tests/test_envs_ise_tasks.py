"""Task-specific physics checks for Slide Brick, Open Box and Turn Faucet (the generic contract checks, e.g. the
expert's 98 % and the random-action rate, are in tests/test_envs.py).

These pin down what makes each task a hidden-physics task: the hidden value is invisible in the scene, the
outcome depends on it the way the physics says it should, and the wrong option fails stably.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import lerobot_scout.envs  # noqa: E402,F401  (registers the gym ids)
from lerobot_scout.envs.base import attempt_reward  # noqa: E402

GRAVITY_M_S2 = 9.81
BINARY_TASKS = {"OpenBox-v0": "lid", "TurnFaucet-v0": "handle"}  # task -> the body the hand must move


def make(task: str) -> gym.Env:
    return gym.make(f"lerobot_scout/{task}")


@pytest.mark.parametrize("task, hidden_values", [("SlideBrick-v0", (0.2, 0.8)), ("OpenBox-v0", (0, 1)),
                                                  ("TurnFaucet-v0", (0, 1))])
def test_hidden_value_is_invisible(task: str, hidden_values: tuple[float, float]) -> None:
    """The same seed shows the same scene (and picture) whatever the hidden value."""
    env = make(task)
    observations, frames = [], []
    for value in hidden_values:
        obs, info = env.reset(seed=7, options={"hidden_param": value})
        assert info["hidden_param"] == pytest.approx(value)
        observations.append(obs["environment_state"][0])
        frames.append(env.render())
    np.testing.assert_array_equal(observations[0], observations[1])
    np.testing.assert_array_equal(frames[0], frames[1])
    env.close()


def brick_rest_x_m(env: gym.Env, friction: float, action: np.ndarray) -> float:
    env.reset(seed=3, options={"hidden_param": friction})
    _, _, _, _, info = env.step(action)
    assert not info["physics_unstable"]
    return float(env.unwrapped.data.body("brick").xpos[0])


def test_slide_brick_travel_follows_coulomb_friction() -> None:
    """After release the brick slides v^2 / (2 mu g) (within 10 %): the outcome measures the friction."""
    env = make("SlideBrick-v0")
    unwrapped = env.unwrapped
    release = np.array([0.15, 0.0, 0.02], dtype=np.float32)
    rest_x_m = {mu: brick_rest_x_m(env, mu, release) for mu in (0.2, 0.4, 0.6, 0.8)}
    travels = np.array(list(rest_x_m.values())) - release[0]
    assert np.all(np.diff(travels) < -0.01), f"travel must shrink with friction: {rest_x_m}"
    # Differences between frictions cancel the fixed hand-to-brick offset at release.
    speed = unwrapped.SLIDE_SPEED_M_S
    predicted = np.array([speed**2 / (2 * mu * GRAVITY_M_S2) for mu in rest_x_m])
    np.testing.assert_allclose(travels - travels[-1], predicted - predicted[-1], rtol=0.1)
    env.close()


def test_slide_brick_ignores_action_y_and_z() -> None:
    """Only the release coordinate along the slide matters."""
    env = make("SlideBrick-v0")
    a = brick_rest_x_m(env, 0.5, np.array([0.2, -0.1, 0.0], dtype=np.float32))
    b = brick_rest_x_m(env, 0.5, np.array([0.2, 0.12, 0.09], dtype=np.float32))
    assert a == b
    env.close()


@pytest.mark.parametrize("friction", [0.2, 0.8])
def test_slide_brick_expert_at_the_ends_of_the_friction_range(friction: float) -> None:
    env = make("SlideBrick-v0")
    for seed in range(3):
        env.reset(seed=seed, options={"hidden_param": friction})
        _, reward, terminated, _, info = env.step(env.unwrapped.expert_action())
        assert info["is_success"] and terminated and reward == attempt_reward(True)
    env.close()


def centroid_shift_m(obs: dict[str, np.ndarray], scene: np.ndarray) -> float:
    """How far the outcome cloud's centroid is from a scene's (the clouds are resampled, so compare centroids)."""
    return float(np.linalg.norm(obs["environment_state"][1].mean(axis=0) - scene.mean(axis=0)))


def body_pose(env: gym.Env, body: str) -> tuple[np.ndarray, np.ndarray]:
    data = env.unwrapped.data.body(body)
    return data.xpos.copy(), data.xquat.copy()


@pytest.mark.parametrize("task, moving_body", BINARY_TASKS.items())
def test_each_option_opens_only_its_own_mode(task: str, moving_body: str) -> None:
    """The expert action of one mode succeeds there and fails in the other mode, stably, leaving the object closed."""
    env = make(task)
    for seed in range(2):
        for mode in (0, 1):
            env.reset(seed=seed, options={"hidden_param": mode})
            right = env.unwrapped.expert_action()
            env.reset(seed=seed, options={"hidden_param": 1 - mode})
            wrong = env.unwrapped.expert_action()

            obs, _ = env.reset(seed=seed, options={"hidden_param": mode})
            closed_scene = obs["environment_state"][0]
            obs, _, _, _, info = env.step(right)
            assert info["is_success"] and not info["physics_unstable"]
            assert centroid_shift_m(obs, closed_scene) > 0.02

            env.reset(seed=seed, options={"hidden_param": mode})
            closed_pos, closed_quat = body_pose(env, moving_body)
            _, _, _, _, info = env.step(wrong)
            assert not info["is_success"] and not info["physics_unstable"]
            # Stalled against the locked joint: the object barely moved (millimetres, a hundredth of a radian).
            pos, quat = body_pose(env, moving_body)
            assert np.linalg.norm(pos - closed_pos) < 0.003
            assert 2 * np.arccos(min(1.0, abs(float(quat @ closed_quat)))) < 0.02
    env.close()


@pytest.mark.parametrize("task, bad_value", [("SlideBrick-v0", 0.0), ("OpenBox-v0", 2), ("TurnFaucet-v0", 0.5)])
def test_invalid_hidden_value_is_refused(task: str, bad_value: float) -> None:
    """A mistyped hidden value must not silently build a different mechanism (e.g. both lid joints unlocked)."""
    env = make(task)
    with pytest.raises(ValueError, match="hidden_param"):
        env.reset(seed=0, options={"hidden_param": bad_value})
    env.close()
