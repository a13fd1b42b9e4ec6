"""Ambiguous Door: the expert opens every door in several attempts, random actions never do, the suction breaks away
and the frame stops the door, the mode shows only in the flow, and the flow is the door's real rigid motion (see
lerobot_scout/envs/ambiguous_door.py; the calibration figures come from benchmarks/door_calibration.py)."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import lerobot_scout.envs  # noqa: E402, F401  (registers the gym ids)
import lerobot_scout.envs.ambiguous_door as door_module  # noqa: E402
from lerobot_scout.envs.ambiguous_door import (  # noqa: E402
    DEFAULT_DIRECTION,
    MODES,
    SUCCESS_OPEN_FRACTION,
    SUCTION_BREAKAWAY_N,
    AmbiguousDoorEnv,
)

GYM_ID = "lerobot_scout/AmbiguousDoor-v1"
PULL_LEFT, PULL_RIGHT, PUSH_LEFT, PUSH_RIGHT = (MODES.index(name) for name in MODES)
FAR_FROM_DOOR = np.array([0.7, 0.7, 1.3, 0.0, 0.0, 1.0], dtype=np.float32)  # touches nothing


def make_env(**kwargs) -> gym.Env:
    return gym.make(GYM_ID, disable_env_checker=True, **kwargs)


@pytest.fixture(scope="module")
def env():
    environment = make_env()
    yield environment
    environment.close()


def door_point_mask(door: AmbiguousDoorEnv) -> np.ndarray:
    """Which points of the latest scene cloud were seen on the door body (panel or handle)."""
    return door.model.geom_bodyid[door.scene_cloud.geom_ids] == door.model.body("door").id


def distance_to_door_surface_m(door: AmbiguousDoorEnv, points: np.ndarray) -> np.ndarray:
    """Unsigned distance of world points to the surface of the nearest present door geom (all are boxes)."""
    nearest = np.full(len(points), np.inf)
    door_body = door.model.body("door").id
    for geom_id in np.flatnonzero(door.model.geom_bodyid == door_body):
        if door.model.geom_contype[geom_id] == 0:  # an absent handle
            continue
        rotation = door.data.geom_xmat[geom_id].reshape(3, 3)
        excess = np.abs((points - door.data.geom_xpos[geom_id]) @ rotation) - door.model.geom_size[geom_id]
        signed = np.linalg.norm(np.maximum(excess, 0.0), axis=1) + np.minimum(excess.max(axis=1), 0.0)
        nearest = np.minimum(nearest, np.abs(signed))
    return nearest


# Measured by `python benchmarks/door_calibration.py` (seeds 500000-500099; see the lead's note for the figures).
EXPERT_DOORS = 16


def test_expert_opens_every_door_in_several_attempts_each_making_progress(env):
    """The full 98-of-100 check is the calibration benchmark's; here 16 doors, every one opened within the limit,
    every attempt opening it further, and several attempts needed on average (HAVE-like, not 2)."""
    door = env.unwrapped
    modes, attempts_of_successes = set(), []
    for seed in range(EXPERT_DOORS):
        env.reset(seed=seed)
        modes.add(door.door.mode)
        for attempt in range(1, 21):
            before = door.open_fraction
            _, reward, terminated, truncated, info = env.step(door.expert_action())
            assert not info["physics_unstable"] and not info["action_clipped"]
            # every expert attempt opens the door further (by >= 3 % of the range; typically 6-17 %)
            assert door.open_fraction >= min(before + 0.03, SUCCESS_OPEN_FRACTION), (seed, attempt)
            if terminated or truncated:
                break
        assert terminated and info["is_success"] and reward == 0.0, seed
        attempts_of_successes.append(attempt)
    assert modes == set(range(len(MODES)))
    assert np.mean(attempts_of_successes) >= 6, attempts_of_successes
    assert max(attempts_of_successes) <= 20


def test_even_a_greedy_mode_aware_controller_needs_several_attempts(env):
    """Knowing the mode and simulating every candidate before acting does not open a door in a few strokes: the
    cup, the servo and the damper bound each attempt (measured with the benchmark's larger grid: ~9 attempts)."""
    door = env.unwrapped
    attempts = []
    for seed, mode in ((40, PULL_LEFT), (41, PUSH_RIGHT), (42, PULL_RIGHT)):
        env.reset(seed=seed, options={"hidden_param": mode})
        for attempt in range(1, 21):
            # a coarser grid than the benchmark's, to stay fast
            action = door.greedy_lookahead_action((0.55, 0.7, 0.85, 0.95), (0.0, 0.15))
            _, _, terminated, _, _ = env.step(action)
            if terminated:
                break
        assert terminated, (seed, MODES[mode])
        attempts.append(attempt)
    assert np.mean(attempts) >= 6, attempts


def test_random_actions_never_open_the_door(env):
    # Uniform actions in the action box opened no door within 20 attempts (measured: 0 / 100 doors, seeds
    # 500000-500099, benchmarks/door_calibration.py); 8 of the 1000-series doors here, none may open.
    rng = np.random.default_rng(0)
    space = env.action_space
    successes = 0
    for seed in range(1000, 1008):
        env.reset(seed=seed)
        for _ in range(20):
            _, _, terminated, truncated, info = env.step(rng.uniform(space.low, space.high).astype(np.float32))
            if terminated or truncated:
                break
        successes += info["is_success"]
    assert successes == 0


def test_suction_breaks_away_when_the_pull_exceeds_its_hold(env, monkeypatch):
    door = env.unwrapped
    env.reset(seed=50, options={"hidden_param": PULL_LEFT, "has_handle": False})
    near_hinge_pull = door.arc_action(0.2, 0.5, 0.0)  # the damper needs far more force this close to the hinge
    env.step(near_hinge_pull)
    record = door.last_attempt
    assert record.engaged and record.detached_by_force
    assert record.peak_suction_force_n > SUCTION_BREAKAWAY_N
    assert door.open_fraction < 0.005  # the cup let go at once (measured: 0.0001)
    env.reset(seed=50, options={"hidden_param": PULL_LEFT, "has_handle": False})
    env.step(door.expert_action())  # farther from the hinge the same damper needs less than the cup holds
    assert door.last_attempt.engaged and not door.last_attempt.detached_by_force
    assert door.open_fraction > 0.04
    # and it is the cup that let go near the hinge: one that never breaks drags the door there (measured: 0.036)
    env.reset(seed=50, options={"hidden_param": PULL_LEFT, "has_handle": False})
    monkeypatch.setattr(door_module, "SUCTION_BREAKAWAY_N", 1.0e6)
    assert door.open_fraction_after(near_hinge_pull) > 0.02


def test_suction_breaks_when_the_motion_fights_the_mechanism(env):
    door = env.unwrapped
    # wrong mode: pulling a push door out of its frame pulls against the door stop
    env.reset(seed=51, options={"hidden_param": PULL_LEFT, "has_handle": False})
    pull_action = door.expert_action()
    env.reset(seed=51, options={"hidden_param": PUSH_LEFT, "has_handle": False})
    env.step(pull_action)
    assert door.last_attempt.engaged and door.last_attempt.detached_by_force
    assert abs(door.open_fraction) < 0.01
    # right mode, wrong direction: pulling a pull door along its face, away from the hinge
    env.reset(seed=51, options={"hidden_param": PULL_LEFT, "has_handle": False})
    along_face = door.expert_action()
    along_face[3:] = (0.0, 1.0, 0.0)  # hinge left: the latch edge is at +y
    env.step(along_face)
    assert door.last_attempt.engaged and door.last_attempt.detached_by_force
    assert door.open_fraction < 0.02


def test_the_frame_stops_the_door_and_the_gripper(env):
    door = env.unwrapped
    # pushing a pull door inwards: the joint would let it swing past closed, the door stop (frame) holds it
    env.reset(seed=52, options={"hidden_param": PULL_RIGHT, "has_handle": False})
    inward_push = door.arc_action(0.9, 0.5, 0.0)
    inward_push[3:] *= -1.0
    env.step(inward_push)
    assert door.last_attempt.touched == "door"
    assert door.open_fraction > -0.01
    # a tip aimed at the jamb lands on it: nothing is attached and the door does not move
    env.reset(seed=52, options={"hidden_param": PULL_RIGHT, "has_handle": False})
    jamb = door.data.geom("jamb_left").xpos.copy()
    env.step(np.array([0.1, jamb[1], 0.5, 1.0, 0.0, 0.0], np.float32))
    assert door.last_attempt.touched == "frame" and not door.last_attempt.engaged
    assert abs(door.open_fraction) < 1e-3


def test_modes_look_identical_but_the_same_action_gives_different_flows(env):
    door = env.unwrapped
    for seed in range(3):
        observations, flows = {}, {}
        for mode in range(len(MODES)):
            observations[mode], _ = env.reset(seed=seed, options={"hidden_param": mode, "has_handle": False})
            if mode == PULL_LEFT:
                pull_left_expert = door.expert_action()
            flows[mode] = env.step(pull_left_expert)[0]["environment_state"][1]
        # the closed doors are indistinguishable: the mode is hidden
        for mode in range(1, len(MODES)):
            np.testing.assert_array_equal(observations[mode]["environment_state"], observations[0]["environment_state"])
        mean_flow_m = {mode: np.linalg.norm(flow, axis=1).mean() for mode, flow in flows.items()}
        assert mean_flow_m[PULL_LEFT] > 0.01  # the right action opens the door (measured: 0.023-0.024 m)
        for mode in (PULL_RIGHT, PUSH_LEFT, PUSH_RIGHT):  # pulling the latch edge of the others: far less motion
            assert np.linalg.norm(flows[mode] - flows[PULL_LEFT], axis=1).mean() > 0.01, (seed, MODES[mode])
        # push doors hinged on opposite sides, pushed at the centre: both open, mirror-image flows
        centre_push = np.array([0.0, 0.0, 0.5, -1.0, 0.0, 0.0], dtype=np.float32)
        push_flows = []
        for mode in (PUSH_LEFT, PUSH_RIGHT):
            env.reset(seed=seed, options={"hidden_param": mode, "has_handle": False})
            push_flows.append(env.step(centre_push)[0]["environment_state"][1])
        assert min(np.linalg.norm(flow, axis=1).mean() for flow in push_flows) > 0.01
        assert np.linalg.norm(push_flows[0] - push_flows[1], axis=1).mean() > 0.01


def test_same_seed_reproduces_observations_exactly(env):
    actions = [np.array([0.0, 0.1, 0.6, 1.0, 0.0, 0.0], np.float32), FAR_FROM_DOOR]

    def rollout(seed: int) -> list[dict]:
        observation, info = env.reset(seed=seed)
        frames = [(observation, info)]
        for action in [env.unwrapped.expert_action(), *actions]:
            frames.append(env.step(action)[::4])  # (observation, info)
        return frames

    first, second, other = rollout(11), rollout(11), rollout(12)
    for (obs_a, info_a), (obs_b, info_b) in zip(first, second):
        for key in obs_a:
            np.testing.assert_array_equal(obs_a[key], obs_b[key])
        assert info_a == info_b
    assert not np.array_equal(first[0][0]["environment_state"], other[0][0]["environment_state"])


def test_shapes_dtypes_and_info_follow_the_contract():
    environment = gym.make(GYM_ID, num_points=500)  # env checker on
    try:
        observation, info = environment.reset(seed=3)
        door = environment.unwrapped
        assert environment.action_space.shape == (6,) and environment.action_space.dtype == np.float32
        assert environment.observation_space.contains(observation)
        assert observation["environment_state"].shape == (2, 500, 3)
        assert observation["environment_state"].dtype == np.float32
        assert observation["agent_pos"].shape == (7,) and observation["agent_pos"].dtype == np.float32
        assert not observation["environment_state"][1].any() and not observation["agent_pos"].any()
        assert door.metadata["render_fps"] == 4 and door.metadata["render_modes"] == ["rgb_array"]
        expected_types = {"is_success": bool, "action_clipped": bool, "physics_unstable": bool}
        assert {key: type(info[key]) for key in expected_types} == expected_types

        action = door.expert_action()
        assert environment.action_space.contains(action)
        assert np.isclose(np.linalg.norm(action[3:]), 1.0)
        observation, reward, terminated, truncated, info = environment.step(action)
        assert environment.observation_space.contains(observation)
        assert {key: type(info[key]) for key in expected_types} == expected_types
        assert info["privileged"]["hidden_param"] == door.door.mode and MODES[door.door.mode]
        np.testing.assert_array_equal(observation["agent_pos"], np.append(action, 1.0).astype(np.float32))
        assert isinstance(reward, float) and reward == float(terminated) - 1.0 and not truncated

        frame = environment.render()
        assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8 and frame.std() > 0
    finally:
        environment.close()


def test_bad_actions_are_clipped_repaired_or_rejected(env):
    env.reset(seed=4)
    door = env.unwrapped
    observation, *_, info = env.step(np.array([2.0, 0.0, 0.5, 3.0, 0.0, 0.0], np.float32))
    assert info["action_clipped"]
    np.testing.assert_array_equal(observation["agent_pos"][:6], np.float32([0.7, 0.0, 0.5, 1.0, 0.0, 0.0]))

    observation, *_, info = env.step(np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0], np.float32))
    assert info["action_clipped"]  # a zero direction cannot be normalised: replaced and reported
    np.testing.assert_array_equal(observation["agent_pos"][3:6], np.float32(DEFAULT_DIRECTION))

    observation, *_, info = env.step(np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.5], np.float32))
    assert not info["action_clipped"]  # a short direction is only normalised
    np.testing.assert_array_equal(observation["agent_pos"][3:6], np.float32([0.0, 0.0, 1.0]))

    fraction = door.open_fraction
    for bad, message in ((np.nan, "NaN"), (np.inf, "inf"), (-np.inf, "inf")):
        action = door.expert_action()
        action[4] = bad
        with pytest.raises(ValueError, match=message):
            env.step(action)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3, np.float32))
    assert door.open_fraction == fraction  # a rejected action leaves the door alone


def test_door_keeps_its_state_between_attempts(env):
    door = env.unwrapped
    env.reset(seed=5, options={"hidden_param": PUSH_RIGHT})
    env.step(door.expert_action())
    opened = door.open_fraction
    assert 0.03 < opened < SUCCESS_OPEN_FRACTION
    observation, *_ = env.step(FAR_FROM_DOOR)  # an attempt that touches nothing leaves the door where it was
    assert abs(door.open_fraction - opened) < 1e-3
    assert np.abs(observation["environment_state"][1]).max() < 1e-5  # (numerical creep only)
    # the new scene shows the door open, not reset: its door points lie on the open door
    door_points = observation["environment_state"][0][door_point_mask(door)]
    assert distance_to_door_surface_m(door, door_points.astype(np.float64)).max() < 1e-3
    env.step(door.expert_action())  # and the next attempt continues from there
    assert door.open_fraction > opened + 0.03


def test_flow_moves_previous_points_onto_the_new_door_surface(env):
    door = env.unwrapped
    rng = np.random.default_rng(1)
    moved_attempts = 0
    for seed, mode in ((20, PULL_LEFT), (21, PULL_RIGHT), (22, PUSH_LEFT), (23, PUSH_RIGHT)):
        observation, _ = env.reset(seed=seed, options={"hidden_param": mode})
        for attempt in range(4):
            previous_points = observation["environment_state"][0].astype(np.float64)
            on_door = door_point_mask(door)
            before = door.open_fraction
            random_action = rng.uniform(env.action_space.low, env.action_space.high).astype(np.float32)
            observation, *_ = env.step(door.expert_action() if attempt % 2 == 0 else random_action)
            flow = observation["environment_state"][1].astype(np.float64)
            assert not flow[~on_door].any()  # frame points stay
            assert distance_to_door_surface_m(door, previous_points[on_door] + flow[on_door]).max() < 1e-3
            if abs(door.open_fraction - before) > 0.03:
                moved_attempts += 1
                assert np.linalg.norm(flow[on_door], axis=1).max() > 0.02
    assert moved_attempts >= 6


def test_handle_sits_opposite_the_hinge(env):
    door = env.unwrapped
    for mode in range(len(MODES)):
        env.reset(seed=30, options={"hidden_param": mode, "has_handle": True})
        handle_y_m = door.data.geom("handle_bar").xpos[1]
        assert np.sign(handle_y_m) == door.door.latch_side  # hinge at -latch_side * width / 2
        assert np.isin(door.geom_id("handle_bar"), door.scene_cloud.geom_ids)


def test_invalid_mode_is_rejected(env):
    with pytest.raises(ValueError, match="mode index"):
        env.reset(seed=0, options={"hidden_param": 4})


@pytest.mark.parametrize(
    "break_physics",
    [
        lambda model: model.opt.gravity.__setitem__(slice(None), np.nan),
        lambda model: model.dof_damping.__setitem__(slice(None), -1.0e6),
    ],
    ids=["nan_gravity", "negative_damping"],
)
def test_physics_blow_up_is_a_flagged_failure(break_physics):
    environment = make_env()  # the model is edited: a fresh env
    try:
        environment.reset(seed=6)
        door = environment.unwrapped
        break_physics(door.model)
        observation, reward, terminated, _, info = environment.step(door.expert_action())
        assert info["physics_unstable"] and not info["is_success"] and reward == -1.0 and not terminated
        assert np.isfinite(observation["environment_state"]).all()
        assert not observation["environment_state"][1].any()  # the door is back where it was: no flow
        assert door.open_fraction == 0.0
    finally:
        environment.close()
