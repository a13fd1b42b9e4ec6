"""Generic checks of every SCOUT task against docs/interaction_contract.md and the shared env spec.

Each test is parametrized over the tasks whose module imports (a missing module is reported as a skip). The
door's expert needs several attempts by design, so its one-attempt expert check lives in tests/test_envs_door.py.
"""

from __future__ import annotations

import importlib
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import numpy as np
import pytest

import lerobot_scout.envs as scout_envs
from lerobot_scout.envs.base import attempt_reward

NUM_POINTS = 400  # smaller clouds keep the suite fast; the default (1200) is covered by test_default_num_points


def _importable(task: str) -> bool:
    module = scout_envs.TASKS[task][0].split(":")[0]
    try:
        importlib.import_module(module)
    except ImportError:
        return False
    return True


TASKS = [
    pytest.param(task, marks=() if _importable(task) else pytest.mark.skip(reason=f"{task}: module missing"))
    for task in scout_envs.TASKS
]
ONE_ATTEMPT_TASKS = [param for param in TASKS if param.values[0] != "AmbiguousDoor-v0"]


def make(task: str, **kwargs) -> gym.Env:
    return gym.make(f"{scout_envs.NAMESPACE}/{task}", num_points=NUM_POINTS, **kwargs)


def two_hidden_values(env: gym.Env) -> tuple[float, float]:
    """Two clearly different hidden values valid for the instance the env was just reset to."""
    task = env.unwrapped
    if hasattr(task, "bar_length_m"):  # Pick Bar, Push Bar: CoM offsets near either end of their range
        limit_m = 0.9 * task.bar_length_m / 2.0 - 0.05
        return -0.8 * limit_m, 0.8 * limit_m
    if type(task).__name__ == "SlideBrickEnv":
        return 0.3, 0.7  # friction coefficients
    if type(task).__name__ == "AmbiguousDoorEnv":
        return 0.0, 2.0  # pull vs push, same hinge side
    return 0.0, 1.0  # the two mechanisms / turning directions


# One-attempt successes of uniform random actions, measured on these 100 seeds: Pick Bar 0, Push Bar 0 (2/300 on
# other seeds), Slide Brick 6, Open Box 19, Turn Faucet 5, door 0 (two-option tasks: a random target rarely
# reaches far enough along the right option). The bounds leave room for other seeds and platforms.
RANDOM_EPISODES = 100
RANDOM_MAX_SUCCESSES = {
    "PickBar-v0": 3,
    "PushBar-v0": 4,
    "SlideBrick-v0": 15,
    "OpenBox-v0": 30,
    "TurnFaucet-v0": 15,
    "AmbiguousDoor-v0": 2,
}


@pytest.mark.parametrize("task", TASKS)
def test_spaces_info_and_time_limit(task: str) -> None:
    env = make(task)
    assert env.spec.max_episode_steps == scout_envs.MAX_ATTEMPTS
    assert env.unwrapped.metadata["render_fps"] == 4
    obs, info = env.reset(seed=0)
    action_dim = env.action_space.shape[0]
    assert env.observation_space.contains(obs)
    assert obs["environment_state"].shape == (2, NUM_POINTS, 3) and obs["environment_state"].dtype == np.float32
    assert obs["agent_pos"].shape == (action_dim + 1,) and obs["agent_pos"].dtype == np.float32
    assert not obs["environment_state"][1].any() and not obs["agent_pos"].any()  # nothing attempted yet
    keys = {"is_success", "hidden_param", "action_clipped", "physics_unstable"}
    assert keys <= info.keys() and isinstance(info["hidden_param"], float)
    action = env.unwrapped.expert_action()
    assert action.dtype == np.float32 and env.action_space.contains(action)
    obs, reward, terminated, truncated, info = env.step(action)
    assert env.observation_space.contains(obs)
    assert keys <= info.keys() and all(isinstance(info[k], bool) for k in keys - {"hidden_param"})
    assert obs["agent_pos"][-1] == 1.0 and np.array_equal(obs["agent_pos"][:-1], action)
    assert reward == attempt_reward(info["is_success"]) and terminated == info["is_success"] and not truncated
    env.close()


def test_default_num_points() -> None:
    env = gym.make(f"{scout_envs.NAMESPACE}/PickBar-v0")
    obs, _ = env.reset(seed=0)
    assert obs["environment_state"].shape == (2, 1200, 3)
    env.close()


@pytest.mark.parametrize("task", TASKS)
def test_same_seed_reproduces_exactly(task: str) -> None:
    env_a, env_b = make(task), make(task)
    obs_a, info_a = env_a.reset(seed=7)
    obs_b, info_b = env_b.reset(seed=7)
    assert info_a == info_b
    assert all(np.array_equal(obs_a[k], obs_b[k]) for k in obs_a)
    action = env_a.action_space.sample()
    step_a, step_b = env_a.step(action), env_b.step(action)
    assert all(np.array_equal(step_a[0][k], step_b[0][k]) for k in obs_a) and step_a[1:] == step_b[1:]
    obs_c, _ = env_a.reset(seed=7)  # same env, reset again
    assert all(np.array_equal(obs_a[k], obs_c[k]) for k in obs_a)
    env_a.close()
    env_b.close()


@pytest.mark.parametrize("task", TASKS)
def test_hidden_value_changes_outcome(task: str) -> None:
    env = make(task)
    env.reset(seed=3)
    low, high = two_hidden_values(env)
    env.reset(seed=3, options={"hidden_param": low})
    action = env.unwrapped.expert_action()
    outcomes = []
    for value in (low, high):
        obs, info = env.reset(seed=3, options={"hidden_param": value})
        assert info["hidden_param"] == pytest.approx(value)
        outcomes.append(env.step(action)[0]["environment_state"][1])
    # Same instance and action; the outcome clouds (or flows) differ by more than 1 cm on average. Points are
    # resampled per observation, so compare the sets through their means and spreads, not point by point.
    first, second = outcomes
    difference_m = np.abs(first.mean(axis=0) - second.mean(axis=0)).max() + np.abs(
        first.std(axis=0) - second.std(axis=0)
    ).max()
    assert difference_m > 0.01, difference_m
    env.close()


@pytest.mark.parametrize("task", TASKS)
def test_bad_actions(task: str) -> None:
    env = make(task)
    env.reset(seed=0)
    too_far = env.action_space.high + 1.0
    obs, _, _, _, info = env.step(too_far)
    assert info["action_clipped"] and np.all(obs["agent_pos"][:-1] <= env.action_space.high)
    _, _, _, _, info = env.step(env.unwrapped.expert_action())
    assert not info["action_clipped"]
    for bad, word in ((np.nan, "NaN"), (np.inf, "inf"), (-np.inf, "inf")):
        action = env.unwrapped.expert_action().copy()
        action[0] = bad
        with pytest.raises(ValueError, match=word):
            env.step(action)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(env.action_space.shape[0] + 1, dtype=np.float32))
    env.close()


@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("sabotage", ["nan_gravity", "negative_damping"])
def test_physics_blow_up_is_flagged(task: str, sabotage: str) -> None:
    if sabotage == "negative_damping" and task == "SlideBrick-v0":
        pytest.skip("its implicit integration freezes the brick (finite, no warning): not a blow-up to flag")
    env = make(task)  # a fresh env: model edits persist across resets
    env.reset(seed=0)
    model = env.unwrapped.model
    if sabotage == "nan_gravity":
        model.opt.gravity[:] = np.nan
    else:
        model.dof_damping[:] = -1.0e6
    obs, reward, terminated, _, info = env.step(env.unwrapped.expert_action())
    assert info["physics_unstable"] and not info["is_success"] and reward == -1.0 and not terminated
    assert all(np.isfinite(v).all() for v in obs.values())
    env.close()


@pytest.mark.parametrize("task", TASKS)
def test_render(task: str) -> None:
    env = make(task)
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8 and frame.std() > 0
    env.close()


@pytest.mark.parametrize("task", ONE_ATTEMPT_TASKS)
def test_expert_solves_in_one_attempt(task: str) -> None:
    env = make(task)
    successes = 0
    for seed in range(100):
        env.reset(seed=seed)
        successes += env.step(env.unwrapped.expert_action())[4]["is_success"]
    assert successes >= 98, successes
    env.close()


@pytest.mark.parametrize("task", TASKS)
def test_random_actions_rarely_succeed(task: str) -> None:
    env = make(task)
    env.action_space.seed(0)
    successes = 0
    for seed in range(RANDOM_EPISODES):
        env.reset(seed=1000 + seed)
        successes += env.step(env.action_space.sample())[4]["is_success"]
    assert successes <= RANDOM_MAX_SUCCESSES[task], successes
    env.close()


# ---------------------------------------------------------------- hidden value from (action, outcome)


def _principal_axis(points: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Unit principal axis of a cloud, signed to agree with `reference`."""
    centred = points - points.mean(axis=0)
    axis = np.linalg.svd(centred, full_matrices=False)[2][0]
    return axis if axis @ reference >= 0 else -axis


def _bar_frame(scene: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Horizontal axis (pointing +x), middle and length of a bar seen lying on the table."""
    axis = _principal_axis(scene[:, :2], np.array([1.0, 0.0]))
    along = scene[:, :2] @ axis
    middle = scene[:, :2].mean(axis=0) + ((along.max() + along.min()) / 2.0 - along.mean()) * axis
    return axis, middle, float(along.max() - along.min())


def pick_bar_features(action: np.ndarray, scene: np.ndarray, outcome: np.ndarray) -> np.ndarray:
    axis, middle, _ = _bar_frame(scene)
    grasp_along_m = (action[:2] - middle) @ axis
    pitch_rad = np.arcsin(_principal_axis(outcome, np.append(axis, 0.0))[2])
    # A torsional wrist spring in equilibrium: k * pitch = m g (CoM - grasp) cos(pitch).
    return np.array([1.0, grasp_along_m, pitch_rad / np.cos(pitch_rad)])


def push_bar_features(action: np.ndarray, scene: np.ndarray, outcome: np.ndarray) -> np.ndarray:
    """The CoM estimate from the bar's planar rigid motion under viscous, load-proportional friction: the pole
    P of the motion, the contact a and the CoM c satisfy (P - c)(a - c) = -k^2 along the bar (k^2 = L^2 / 12),
    solved for the root nearest to the contact (|a - c| < k; the other root is the mirror case |a - c| > k)."""
    axis, middle, length_m = _bar_frame(scene)
    turned, moved_middle, _ = _bar_frame(outcome)
    contact_m = (action[:2] - middle) @ axis
    yaw_change_rad = np.arctan2(axis[0] * turned[1] - axis[1] * turned[0], axis @ turned)
    if abs(yaw_change_rad) < 1e-4:  # a pure translation: pushed right at the CoM
        return np.array([1.0, contact_m])
    cos_yaw, sin_yaw = np.cos(yaw_change_rad), np.sin(yaw_change_rad)
    rotation = np.array([[cos_yaw, -sin_yaw], [sin_yaw, cos_yaw]])
    pole_m = (np.linalg.solve(np.eye(2) - rotation, moved_middle - rotation @ middle) - middle) @ axis
    discriminant = max((pole_m - contact_m) ** 2 - 4.0 * length_m**2 / 12.0, 0.0)
    return np.array([1.0, (pole_m + contact_m - np.sign(pole_m - contact_m) * np.sqrt(discriminant)) / 2.0])


def slide_brick_features(action: np.ndarray, scene: np.ndarray, outcome: np.ndarray) -> np.ndarray:
    travel_m = outcome[:, 0].mean() - action[0]  # how far the brick slid past the release point
    return np.array([1.0, travel_m, 1.0 / max(travel_m, 1e-3)])


def on_bar_action(env: gym.Env, rng: np.random.Generator) -> np.ndarray:
    """A grasp point anywhere along the bar's axis, not beyond its ends."""
    task = env.unwrapped
    along_m = rng.uniform(-task.bar_length_m / 2.0 + 0.03, task.bar_length_m / 2.0 - 0.03)
    return task.bar_point(along_m, 0.0, 0.0).astype(np.float32)


def near_com_push(env: gym.Env, rng: np.random.Generator) -> np.ndarray:
    """A push low on the bar's back face within 10 cm of the hidden CoM (an adapting policy's attempt). Farther
    pushes are ambiguous by physics: offsets e and k^2 / e from the CoM (k = L / sqrt(12)) move the bar alike."""
    task = env.unwrapped
    along_m = np.clip(task.hidden_param + rng.uniform(-0.1, 0.1), -task.bar_length_m / 2.0, task.bar_length_m / 2.0)
    return task.bar_point(along_m, -task.bar_width_m / 2.0, -task.bar_width_m / 4.0).astype(np.float32)


REGRESSION = {
    "PickBar-v0": (pick_bar_features, on_bar_action),
    "PushBar-v0": (push_bar_features, near_com_push),
    "SlideBrick-v0": (slide_brick_features, lambda env, rng: env.action_space.sample()),
}


def fit_r2(features: np.ndarray, targets: np.ndarray, num_train: int, ridge: float = 1e-6) -> float:
    """Held-out R^2 of a ridge regression trained on the first `num_train` pairs."""
    x_train, y_train = features[:num_train], targets[:num_train]
    weights = np.linalg.solve(x_train.T @ x_train + ridge * np.eye(x_train.shape[1]), x_train.T @ y_train)
    residual = targets[num_train:] - features[num_train:] @ weights
    return 1.0 - residual.var() / targets[num_train:].var()


@pytest.mark.parametrize("task", [param for param in TASKS if param.values[0] in REGRESSION])
def test_outcome_reveals_hidden_value(task: str) -> None:
    featurize, sample_action = REGRESSION[task]
    env = make(task)
    env.action_space.seed(1)
    rng = np.random.default_rng(1)
    features, targets = [], []
    for seed in range(200):
        obs, info = env.reset(seed=2000 + seed)
        action = sample_action(env, rng)
        next_obs, _, _, _, info = env.step(action)
        features.append(featurize(next_obs["agent_pos"][:-1], obs["environment_state"][0], next_obs["environment_state"][1]))
        targets.append(info["hidden_param"])
    r2 = fit_r2(np.array(features), np.array(targets), num_train=150)
    assert r2 >= 0.9, r2
    env.close()


# ---------------------------------------------------------------- LeRobot config


@pytest.mark.parametrize("task", TASKS)
def test_lerobot_env_config_matches_env(task: str) -> None:
    pytest.importorskip("lerobot")
    from lerobot.envs.configs import EnvConfig

    config = EnvConfig.get_choice_class(scout_envs.TASKS[task][1])(num_points=NUM_POINTS)
    assert config.gym_id == f"{scout_envs.NAMESPACE}/{task}" and config.package_name == "lerobot_scout"
    assert isinstance(config.gym_kwargs, dict) and config.fps == 4
    env = gym.make(config.gym_id, **config.gym_kwargs)
    obs, _ = env.reset(seed=0)
    assert config.features["environment_state"].shape == obs["environment_state"].shape
    assert config.features["agent_pos"].shape == obs["agent_pos"].shape
    assert config.features["action"].shape == env.action_space.shape
    assert set(config.features_map) == set(config.features)
    env.close()
