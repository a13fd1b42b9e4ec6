"""Generic checks of every SCOUT task against docs/interaction_contract.md and the shared env spec.

Each test is parametrized over every task of `TASKS`; a task module that fails to import fails its tests (no
skips). The door's expert needs several attempts by design, so its expert check lives in tests/test_envs_door.py.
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

TASKS = list(scout_envs.TASKS)
ENV_TYPE = {task: env_type for task, (_, env_type) in scout_envs.TASKS.items()}
ONE_ATTEMPT_TASKS = [task for task in TASKS if ENV_TYPE[task] != "scout_ambiguous_door"]


def task_of_type(env_type: str) -> str:
    """The current gym task name of a LeRobot env type (versions change, env types stay)."""
    return next(task for task in TASKS if ENV_TYPE[task] == env_type)


@pytest.mark.parametrize("task", TASKS)
def test_task_module_imports(task: str) -> None:
    """A broken task module must fail here (and in every test that makes it), never turn into skips."""
    module, class_name = scout_envs.TASKS[task][0].split(":")
    assert hasattr(importlib.import_module(module), class_name)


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


# One-attempt successes of uniform random actions on the 100 episodes of `test_random_actions_rarely_succeed`,
# measured with `python benchmarks/task_success_rates.py` (that test's seeds): Pick Bar 0, Push Bar 0, Slide
# Brick 12, Open Box 9, Turn Faucet 2, door 0. Bounds: 1.5 x the measured count, rounded down.
RANDOM_EPISODES = 100
RANDOM_MAX_SUCCESSES = {
    "scout_pick_bar": 0,
    "scout_push_bar": 0,
    "scout_slide_brick": 18,
    "scout_open_box": 13,
    "scout_turn_faucet": 3,
    "scout_ambiguous_door": 2,  # the door's own figure (tests/test_envs_door.py)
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
    keys = {"is_success", "action_clipped", "physics_unstable"}
    # reset's info carries no privileged value (SAME_STEP autoreset would hand it to the finished episode)
    assert set(info) == keys and all(isinstance(info[k], bool) for k in keys)
    action = env.unwrapped.expert_action()
    assert action.dtype == np.float32 and env.action_space.contains(action)
    obs, reward, terminated, truncated, info = env.step(action)
    assert env.observation_space.contains(obs)
    assert set(info) == keys | {"privileged"} and all(isinstance(info[k], bool) for k in keys)
    assert info["privileged"] == {"hidden_param": env.unwrapped.hidden_param}
    assert isinstance(info["privileged"]["hidden_param"], float)
    assert obs["agent_pos"][-1] == 1.0 and np.array_equal(obs["agent_pos"][:-1], action)
    assert reward == attempt_reward(info["is_success"]) and terminated == info["is_success"] and not truncated
    env.close()


def test_default_num_points() -> None:
    env = gym.make(f"{scout_envs.NAMESPACE}/{task_of_type('scout_pick_bar')}")
    obs, _ = env.reset(seed=0)
    assert obs["environment_state"].shape == (2, 1200, 3)
    env.close()


@pytest.mark.parametrize("task", TASKS)
def test_same_seed_reproduces_exactly(task: str) -> None:
    env_a, env_b = make(task), make(task)
    obs_a, info_a = env_a.reset(seed=7)
    obs_b, info_b = env_b.reset(seed=7)
    assert info_a == info_b and env_a.unwrapped.hidden_param == env_b.unwrapped.hidden_param
    assert all(np.array_equal(obs_a[k], obs_b[k]) for k in obs_a)
    env_a.action_space.seed(3)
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
        env.reset(seed=3, options={"hidden_param": value})
        obs, _, _, _, info = env.step(action)
        assert info["privileged"]["hidden_param"] == pytest.approx(value)
        outcomes.append(obs["environment_state"][1])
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
    if sabotage == "negative_damping" and ENV_TYPE[task] == "scout_slide_brick":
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
    assert successes <= RANDOM_MAX_SUCCESSES[ENV_TYPE[task]], successes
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


def push_bar_candidates(action: np.ndarray, scene: np.ndarray, outcome: np.ndarray) -> np.ndarray:
    """The two CoM offsets (along the bar, from its middle) that explain one push, from the bar's planar rigid
    motion under viscous, load-proportional friction: the pole P of the motion, the contact a and the CoM c
    satisfy (P - c)(a - c) = -k^2 along the bar (k^2 = L^2 / 12). Its two roots are the exact e <-> k^2 / e
    ambiguity documented in push_bar.py: one within k of the contact, one beyond."""
    axis, middle, length_m = _bar_frame(scene)
    turned, moved_middle, _ = _bar_frame(outcome)
    contact_m = (action[:2] - middle) @ axis
    yaw_change_rad = np.arctan2(axis[0] * turned[1] - axis[1] * turned[0], axis @ turned)
    if abs(yaw_change_rad) < 1e-4:  # a pure translation: pushed right at the CoM
        return np.array([contact_m, contact_m])
    cos_yaw, sin_yaw = np.cos(yaw_change_rad), np.sin(yaw_change_rad)
    rotation = np.array([[cos_yaw, -sin_yaw], [sin_yaw, cos_yaw]])
    pole_m = (np.linalg.solve(np.eye(2) - rotation, moved_middle - rotation @ middle) - middle) @ axis
    root = np.sqrt(max((pole_m - contact_m) ** 2 - 4.0 * length_m**2 / 12.0, 0.0))
    return (pole_m + contact_m + np.array([-1.0, 1.0]) * np.sign(pole_m - contact_m) * root) / 2.0


def push_bar_features(attempts: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> np.ndarray:
    """Two pushes: each gives two candidate CoMs; the true one is (up to noise) common to both, so take the
    mean of the closest pair of candidates."""
    first, second = (push_bar_candidates(*attempt) for attempt in attempts)
    gap, estimate = min((abs(a - b), (a + b) / 2.0) for a in first for b in second)
    return np.array([1.0, estimate])


def pick_bar_features_of(attempts: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> np.ndarray:
    return pick_bar_features(*attempts[0])


def slide_brick_features(attempts: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> np.ndarray:
    """Coulomb sliding: the in-plane travel after release d ~ v^2 / (2 mu g) for a level release, so 1/mu is
    about linear in d; a lifted release (height h) adds terms in h."""
    action, _, outcome = attempts[0]
    release_m = action[:2] + np.array([0.07, 0.0])  # the brick centre at release (hand + its offset)
    travel_m = max(float(np.linalg.norm(outcome[:, :2].mean(axis=0) - release_m)), 1e-3)
    lift_m = float(action[2]) - 0.025
    return np.array([1.0, 1.0 / travel_m, lift_m / travel_m, lift_m, travel_m])


def on_bar_action(env: gym.Env, rng: np.random.Generator, index: int = 0) -> np.ndarray:
    """A grasp point uniform along the bar's axis (the visible bar only; nothing privileged)."""
    task = env.unwrapped
    along_m = rng.uniform(-task.bar_length_m / 2.0 + 0.03, task.bar_length_m / 2.0 - 0.03)
    return task.bar_point(along_m, 0.0, 0.0).astype(np.float32)


def back_face_push(env: gym.Env, rng: np.random.Generator, index: int) -> np.ndarray:
    """A push low on the bar's back face, uniform along one half of the visible bar (the first attempt the -x
    half, the second the +x half, so that two pushes land apart; nothing privileged)."""
    task = env.unwrapped
    half_m = task.bar_length_m / 2.0
    along_m = rng.uniform(-half_m, 0.0) if index == 0 else rng.uniform(0.0, half_m)
    return task.bar_point(along_m, -task.bar_width_m / 2.0, -task.bar_width_m / 4.0).astype(np.float32)


# env type -> (features of the episode's attempts, how a probing action is drawn, attempts per episode,
# the R^2 bound). Measured held-out R^2 (this test prints it): see docs/tasks.md.
REGRESSION = {
    "scout_pick_bar": (pick_bar_features_of, on_bar_action, 1, 0.9),
    "scout_push_bar": (push_bar_features, back_face_push, 2, 0.9),
    "scout_slide_brick": (slide_brick_features, lambda env, rng, index: env.action_space.sample(), 1, 0.9),
}


def fit_r2(features: np.ndarray, targets: np.ndarray, num_train: int, ridge: float = 1e-6) -> float:
    """Held-out R^2 of a ridge regression trained on the first `num_train` pairs."""
    x_train, y_train = features[:num_train], targets[:num_train]
    weights = np.linalg.solve(x_train.T @ x_train + ridge * np.eye(x_train.shape[1]), x_train.T @ y_train)
    residual = targets[num_train:] - features[num_train:] @ weights
    return 1.0 - residual.var() / targets[num_train:].var()


@pytest.mark.parametrize("env_type", list(REGRESSION))
def test_outcome_reveals_hidden_value(env_type: str) -> None:
    """Probing actions drawn without the hidden value (uniform along the bar / over the action box): a small
    physics-based estimator recovers the hidden value from (action, scene, outcome) on held-out episodes."""
    featurize, sample_action, attempts_per_episode, min_r2 = REGRESSION[env_type]
    env = make(task_of_type(env_type))
    env.action_space.seed(1)
    rng = np.random.default_rng(1)
    features, targets = [], []
    for seed in range(200):
        obs, _ = env.reset(seed=2000 + seed)
        attempts = []
        for index in range(attempts_per_episode):
            action = sample_action(env, rng, index)
            next_obs, _, _, _, info = env.step(action)
            attempts.append((next_obs["agent_pos"][:-1], obs["environment_state"][0], next_obs["environment_state"][1]))
        features.append(featurize(attempts))
        targets.append(info["privileged"]["hidden_param"])
    r2 = fit_r2(np.array(features), np.array(targets), num_train=150)
    print(f"{env_type}: held-out R^2 = {r2:.3f} ({attempts_per_episode} probing attempt(s) per episode)")
    assert r2 >= min_r2, r2
    env.close()


# ---------------------------------------------------------------- LeRobot config


@pytest.mark.parametrize("task", TASKS)
def test_lerobot_env_config_matches_env(task: str) -> None:
    pytest.importorskip("lerobot")
    from lerobot.envs.configs import EnvConfig

    config = EnvConfig.get_choice_class(ENV_TYPE[task])(num_points=NUM_POINTS)
    assert config.gym_id == f"{scout_envs.NAMESPACE}/{task}" and config.package_name == "lerobot_scout"
    assert isinstance(config.gym_kwargs, dict) and config.fps == 4
    env = gym.make(config.gym_id, **config.gym_kwargs)
    obs, _ = env.reset(seed=0)
    assert config.features["environment_state"].shape == obs["environment_state"].shape
    assert config.features["agent_pos"].shape == obs["agent_pos"].shape
    assert config.features["action"].shape == env.action_space.shape
    assert set(config.features_map) == set(config.features)
    env.close()


# ---------------------------------------------------------------- privileged info, validation, the oracle promise


@pytest.mark.parametrize("task", TASKS)
def test_same_seed_same_visible_instance_for_any_hidden_value(task: str) -> None:
    """The physical-limit oracle re-simulates candidates with reset(seed=s, options={"hidden_param": v}): the
    visible instance (scene cloud, action box) must not depend on v."""
    env = make(task)
    env.reset(seed=11)
    scenes = []
    for value in two_hidden_values(env):
        obs, _ = env.reset(seed=11, options={"hidden_param": value})
        assert env.unwrapped.hidden_param == pytest.approx(value)
        scenes.append(obs["environment_state"][0])
    np.testing.assert_allclose(scenes[0], scenes[1], atol=1e-6)
    env.close()


@pytest.mark.parametrize("task", TASKS)
def test_bad_reset_options_are_refused(task: str) -> None:
    env = make(task)
    with pytest.raises(ValueError, match=r"unknown reset option.*hidden_parm"):
        env.reset(seed=0, options={"hidden_parm": 0.0})
    for bad in (float("nan"), float("inf"), "0.1", True):
        with pytest.raises(ValueError, match=r'"hidden_param" must be a finite number, got'):
            env.reset(seed=0, options={"hidden_param": bad})
    env.close()


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"num_points": 1.7}, "num_points must be a positive integer, got 1.7"),
        ({"num_points": True}, "num_points must be a positive integer, got True"),
        ({"num_points": 0}, "num_points must be a positive integer, got 0"),
        ({"point_noise_std_m": float("nan")}, "point_noise_std_m must be a finite number, got nan"),
        ({"point_noise_std_m": float("inf")}, "point_noise_std_m must be a finite number, got inf"),
        ({"point_noise_std_m": -0.001}, "point_noise_std_m must be >= 0.0, got -0.001"),
    ],
)
@pytest.mark.parametrize("task", TASKS)
def test_bad_constructor_arguments_are_refused(task: str, kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        gym.make(f"{scout_envs.NAMESPACE}/{task}", **kwargs)


def test_same_step_autoreset_keeps_the_finished_episodes_value() -> None:
    """Under SAME_STEP autoreset the terminal step's top-level info is the reset's: it must carry no hidden value
    (the next episode's would mislabel the finished one); final_info has the finished episode's."""
    task = task_of_type("scout_pick_bar")
    vector_env = gym.vector.SyncVectorEnv(
        [lambda: make(task)], autoreset_mode=gym.vector.AutoresetMode.SAME_STEP
    )
    vector_env.reset(seed=[5])
    single = vector_env.envs[0].unwrapped
    finished_value = single.hidden_param
    _, _, terminated, _, infos = vector_env.step(single.expert_action()[None])
    assert terminated[0] and single.hidden_param != finished_value  # it was reset to a new episode
    assert "privileged" not in infos or not infos["_privileged"][0]
    assert infos["final_info"]["privileged"]["hidden_param"][0] == finished_value
    vector_env.close()


def _project_to_view(env: gym.Env, point_m: np.ndarray) -> tuple[int, int]:
    """Pixel (row, column) of a world point in the task's viewing camera (pinhole with the camera's fovy)."""
    task = env.unwrapped
    camera = task.model.camera(task.view_camera_name)
    rotation = task.data.cam_xmat[camera.id].reshape(3, 3)
    in_camera = rotation.T @ (point_m - task.data.cam_xpos[camera.id])
    focal_px = 0.5 * task.view_height_px / np.tan(np.radians(camera.fovy[0]) / 2.0)
    column = task.view_width_px / 2.0 + focal_px * in_camera[0] / -in_camera[2]
    row = task.view_height_px / 2.0 - focal_px * in_camera[1] / -in_camera[2]
    return int(round(row)), int(round(column))


def test_render_shows_the_executed_action_attempt_number_and_success() -> None:
    """Stock lerobot-eval videos must show what happened: a magenta marker at the executed point, the attempt
    number in the corner, a green tint after a success."""
    env = make(task_of_type("scout_pick_bar"))
    env.reset(seed=0)
    before = env.render().astype(int)
    miss = np.array([-0.5, 0.35, 0.0], dtype=np.float32)  # empty table, away from any bar
    _, _, _, _, info = env.step(miss)
    assert not info["is_success"]
    after = env.render().astype(int)
    row, column = _project_to_view(env, miss.astype(np.float64))
    patch = after[row - 2 : row + 3, column - 2 : column + 3].reshape(-1, 3).mean(axis=0)
    patch_before = before[row - 2 : row + 3, column - 2 : column + 3].reshape(-1, 3).mean(axis=0)
    assert patch[0] - patch[1] > 80 and patch[2] - patch[1] > 80, patch  # magenta where the marker is
    assert not (patch_before[0] - patch_before[1] > 80 and patch_before[2] - patch_before[1] > 80)
    corner = (slice(8, 33), slice(8, 20))  # the digit "1" (5 px cells)
    assert (after[corner] == 255).all(axis=-1).sum() > 50 and (before[corner] == 255).all(axis=-1).sum() == 0
    failed_frame = after
    env.step(env.unwrapped.expert_action())
    success_frame = env.render().astype(int)
    greenness = lambda frame: (frame[..., 1] - frame[..., 0]).mean()  # noqa: E731
    assert greenness(success_frame) > greenness(failed_frame) + 20
    env.close()
