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

import lerobot_scout.envs as scout_envs  # noqa: E402  (registers the gym ids)
from lerobot_scout.envs.base import attempt_reward  # noqa: E402
from lerobot_scout.envs.finger_push import blind_search_actions, both_mode_actions  # noqa: E402

GRAVITY_M_S2 = 9.81
# The current gym task of each env type (versions change, env types stay).
TASK = {env_type: task for task, (_, env_type) in scout_envs.TASKS.items()}
SLIDE_BRICK, OPEN_BOX, TURN_FAUCET = TASK["scout_slide_brick"], TASK["scout_open_box"], TASK["scout_turn_faucet"]
BINARY_TASKS = {OPEN_BOX: "lid", TURN_FAUCET: "handle"}  # task -> the body the hand must move


def make(task: str, **kwargs) -> gym.Env:
    return gym.make(f"lerobot_scout/{task}", **kwargs)


@pytest.mark.parametrize("task, hidden_values", [(SLIDE_BRICK, (0.2, 0.8)), (OPEN_BOX, (0, 1)), (TURN_FAUCET, (0, 1))])
def test_hidden_value_is_invisible(task: str, hidden_values: tuple[float, float]) -> None:
    """The same seed shows the same scene (and picture) whatever the hidden value."""
    env = make(task)
    observations, frames = [], []
    for value in hidden_values:
        obs, _ = env.reset(seed=7, options={"hidden_param": value})
        assert env.unwrapped.hidden_param == pytest.approx(value)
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
    """After a level release the brick slides v^2 / (2 mu g) (within 10 %): the outcome measures the friction."""
    env = make(SLIDE_BRICK)
    unwrapped = env.unwrapped
    env.reset(seed=3)
    release = np.array([0.15, unwrapped._brick_start_m[1], unwrapped.BRICK_HALF_HEIGHT_M], dtype=np.float32)
    rest_x_m = {mu: brick_rest_x_m(env, mu, release) for mu in (0.2, 0.4, 0.6, 0.8)}
    travels = np.array(list(rest_x_m.values())) - release[0]
    assert np.all(np.diff(travels) < -0.01), f"travel must shrink with friction: {rest_x_m}"
    # Differences between frictions cancel the fixed hand-to-brick offset at release.
    speed = unwrapped.SLIDE_SPEED_M_S
    predicted = np.array([speed**2 / (2 * mu * GRAVITY_M_S2) for mu in rest_x_m])
    np.testing.assert_allclose(travels - travels[-1], predicted - predicted[-1], rtol=0.1)
    env.close()


def test_slide_brick_every_action_coordinate_matters() -> None:
    """x (how far), y (the aim) and z (the release height) each move where the brick comes to rest."""
    env = make(SLIDE_BRICK)
    base = np.array([0.2, 0.0, 0.025], dtype=np.float32)
    rest = {}
    for name, change in (("base", (0, 0, 0)), ("x", (0.03, 0, 0)), ("y", (0, 0.1, 0)), ("z", (0, 0, 0.04))):
        brick_rest_x_m(env, 0.5, base + np.array(change, dtype=np.float32))
        rest[name] = env.unwrapped.data.body("brick").xpos[:2].copy()
    for name in ("x", "y", "z"):
        assert np.linalg.norm(rest[name] - rest["base"]) > 0.01, (name, rest)
    # The aim and the height change the reach along the slide too, not only the sideways position.
    assert abs(rest["y"][0] - rest["base"][0]) > 0.003 and abs(rest["z"][0] - rest["base"][0]) > 0.01, rest
    env.close()


@pytest.mark.parametrize("friction", [0.2, 0.8])
def test_slide_brick_whole_success_window_inside_the_action_box(friction: float) -> None:
    """At both ends of the friction prior the level releases that succeed form a window as wide as the target
    zone, strictly inside the action box, and the expert (never clipped) succeeds."""
    env = make(SLIDE_BRICK, num_points=64)
    unwrapped = env.unwrapped
    low_x, high_x = unwrapped.action_space.low[0], unwrapped.action_space.high[0]
    for seed in (0, 2):  # brick starts near either end of their range
        env.reset(seed=seed, options={"hidden_param": friction})
        expert = unwrapped.expert_action()
        # Level releases every 2 mm around the expert's, clipped to the box: the scan must contain the whole
        # window (a failure at both ends) and no clipped release may succeed.
        xs = np.arange(expert[0] - 0.04, expert[0] + 0.041, 0.002, dtype=np.float32)
        ok = np.array([unwrapped.judge_attempt(np.array([x, expert[1], expert[2]], dtype=np.float32)) for x in xs])
        window = xs[ok]
        assert len(window) and not ok[0] and not ok[-1], (seed, window)
        assert window[0] > low_x and window[-1] < high_x, (seed, window)
        assert window[-1] - window[0] >= 2 * unwrapped.TARGET_HALF_WIDTH_M - 0.006, (seed, window)
        _, reward, terminated, _, info = env.step(expert)
        assert info["is_success"] and terminated and reward == attempt_reward(True) and not info["action_clipped"]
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


@pytest.mark.parametrize("task, bad_value", [(SLIDE_BRICK, 0.0), (SLIDE_BRICK, 50.0), (OPEN_BOX, 2), (TURN_FAUCET, 0.5)])
def test_invalid_hidden_value_is_refused(task: str, bad_value: float) -> None:
    """A mistyped hidden value must not silently build a different mechanism (e.g. both lid joints unlocked)."""
    env = make(task)
    with pytest.raises(ValueError, match='reset option "hidden_param"'):
        env.reset(seed=0, options={"hidden_param": bad_value})
    env.close()


# ---------------------------------------------------------------- no blind solutions (issue 8, point 1)

@pytest.mark.parametrize("task", list(BINARY_TASKS))
def test_no_single_action_succeeds_in_both_modes(task: str) -> None:
    """A reduced version of benchmarks/blind_solutions.py (which runs the full 50 instances x 2000 actions):
    5 instances x (a 4^3 grid + 50 random actions + the audit's blind action) find no both-mode action."""
    env = make(task, num_points=64)
    rng = np.random.default_rng(0)
    for seed in range(5):
        env.reset(seed=seed)
        found = both_mode_actions(env.unwrapped, seed, blind_search_actions(env.unwrapped, rng, 4, 50))
        assert len(found) == 0, (seed, found[:3])
    env.close()


# ---------------------------------------------------------------- success only at rest (issue 8, point 2)


def _set_joint(env: gym.Env, joint: str, position: float, velocity: float) -> None:
    data = env.unwrapped.data
    data.joint(joint).qpos[0] = position
    data.joint(joint).qvel[0] = velocity


@pytest.mark.parametrize("task, joint, opened", [(OPEN_BOX, "lid_hinge", 0.78), (OPEN_BOX, "lid_slide", 0.16),
                                                 (TURN_FAUCET, "pivot", 0.8)])
def test_a_part_moving_past_the_threshold_is_no_success(task: str, joint: str, opened: float) -> None:
    """The audit's case: a lid at 0.78 rad swinging at +3.95 rad/s was scored a success. Past the threshold but
    moving is no success; the same pose at rest is."""
    env = make(task, num_points=64)
    mode = 1 if joint == "lid_slide" else 0
    env.reset(seed=0, options={"hidden_param": mode})
    _set_joint(env, joint, opened, 3.95 if joint != "lid_slide" else 0.5)
    assert not env.unwrapped._is_success()
    _set_joint(env, joint, opened, 0.0)
    assert env.unwrapped._is_success()
    env.close()


@pytest.mark.parametrize("task", list(BINARY_TASKS))
def test_successes_are_judged_after_settling(task: str) -> None:
    """Every success among many random attempts is at rest when judged, and stays a success 1 s later with the
    finger held where it stopped: the outcome is captured after settling."""
    env = make(task, num_points=64)
    unwrapped = env.unwrapped
    env.action_space.seed(0)
    successes = 0
    for seed in range(80):
        env.reset(seed=seed)
        _, _, _, _, info = env.step(env.action_space.sample() if seed % 4 else unwrapped.expert_action())
        if info["is_success"]:
            successes += 1
            assert unwrapped.part_speed() < 1.0
            unwrapped.simulate(500)
            assert unwrapped._is_success(), seed
    assert successes >= 20, successes
    env.close()
