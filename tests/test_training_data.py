"""What meta-training sees (issue 13): histories of failures with near misses, the outcome kind and K taken from
the dataset, the inference window equal to the trained one, and tokens that cover the cloud."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
from lerobot.datasets.lerobot_dataset import LeRobotDatasetMetadata

from lerobot_scout.converters import generate
from lerobot_scout.converters.generate import NEAR_MISS_STD_M, generate_dataset, generate_episode
from lerobot_scout.core.layers import group_points
from lerobot_scout.envs import NAMESPACE
from lerobot_scout.policies.scout.configuration_scout import ScoutConfig
from lerobot_scout.policies.scout.modeling_scout import ScoutPolicy
from lerobot_scout.synthetic import generate_episodes

from conftest import contract_features, small_config

PICK_BAR = "PickBar-v1"


def executed_actions(episode) -> np.ndarray:
    """(T-1, A): the action executed at frames 0..T-2, read back from the next frame's `observation.state`."""
    return episode.state[1:, :-1]


def test_episodes_end_at_their_first_success_and_hold_near_misses() -> None:
    """Every history holds failures only (as at test time), and some of them land within a few centimetres of
    the expert (the misses that decide an episode's last attempts)."""
    episodes = [generate_episode(i, PICK_BAR, 3, 10, 0.1, 64, 0.0, near_miss_fraction=0.5, stop_at_success=True)
                for i in range(24)]
    lengths = [e.length for e in episodes]
    assert min(lengths) >= 2 and max(lengths) <= 10
    assert len(set(lengths)) > 2, f"episode lengths {lengths}: expected them to vary"
    for e in episodes:
        assert not e.success[:-1].any(), "a success before the episode's last frame would sit in a history"
        assert e.success[-1] or e.length == 10, "an episode ends at a success or at the attempt limit"
    misses_m = np.concatenate([np.linalg.norm(executed_actions(e)[:, :3] - e.action[:-1, :3], axis=-1)
                               for e in episodes])
    near = (misses_m > 0.005) & (misses_m < generate.MIN_FAILURE_DISTANCE_M)
    assert near.mean() > 0.15, f"only {near.mean():.0%} of the failures are near misses"
    assert np.median(misses_m[near]) < 2.5 * NEAR_MISS_STD_M


def test_first_frame_is_never_the_expert() -> None:
    """With expert_fraction = 1 the first attempt still fails informatively, so no episode is one frame long."""
    episodes = [generate_episode(i, PICK_BAR, 5, 4, 1.0, 64, 0.0, stop_at_success=True) for i in range(4)]
    for e in episodes:
        assert e.length == 2 and not e.success[0] and e.success[1]
        assert np.linalg.norm(executed_actions(e)[0, :3] - e.action[0, :3]) >= generate.MIN_FAILURE_DISTANCE_M


def test_door_data_keeps_opening_once_the_mode_is_found() -> None:
    """With the door's generation flags (`TASK_DATASET_FLAGS`), every attempt after the first expert one is the
    expert again (continue fraction 1 here), so episodes reach the half-open doors of a test-time episode and end
    open; without it the expert comes back only at the base rate."""
    from lerobot_scout.benchmark.harness import TASK_DATASET_FLAGS, Sizes, generate_command

    door = "AmbiguousDoor-v1"
    command = generate_command(door, Path("unused"), Sizes())
    assert command[-len(TASK_DATASET_FLAGS[door]):] == TASK_DATASET_FLAGS[door]  # after the sizes' flags: they win
    assert command[len(command) - 1 - command[::-1].index("--attempts") + 1] == "20"  # the last --attempts

    def expert_streak(continue_fraction: float) -> tuple[list[bool], list[bool]]:
        after_first, opened = [], []
        for index in range(3):
            e = generate_episode(index, door, 0, 20, 0.3, 32, None, continue_fraction=continue_fraction)
            is_expert = np.isclose(executed_actions(e), e.action[:-1], atol=1e-4).all(axis=-1)
            first = int(np.argmax(is_expert)) if is_expert.any() else len(is_expert)
            after_first.extend(is_expert[first + 1:])
            opened.append(bool(e.success[-1]))
        return after_first, opened

    after_first, opened = expert_streak(1.0)
    assert after_first and all(after_first) and all(opened)
    after_first, _ = expert_streak(0.0)
    assert not all(after_first)


def test_dagger_episodes_are_the_policys_attempts_labelled_by_the_expert(tmp_path) -> None:
    """`--policy CHECKPOINT --policy-episodes N`: after the scripted episodes come episodes the shipped Pick Bar
    checkpoint acts in (its own misses in the history), every frame labelled with the expert action, on the env
    seeds of the next episode indices (which the harness's evaluation seeds avoid)."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from lerobot_scout.benchmark.harness import training_env_seeds
    from lerobot_scout.converters.generate import episode_env_seed
    from lerobot_scout.converters.rollout_format import InputError

    root = generate_dataset(PICK_BAR, tmp_path / "dagger", num_episodes=1, attempts_per_episode=3, num_points=256,
                            workers=1, progress=False, seed=4, policy_checkpoint=Path("checkpoints/pick_bar"),
                            policy_episodes=2)
    info = json.loads((root / "meta" / "info.json").read_text())
    assert info["scout_on_policy"]["episodes_asked"] == 2 and info["scout_on_policy"]["first_index"] == 1
    frames = LeRobotDataset("local/x", root=root).hf_dataset.with_format("numpy")
    episode_index = np.asarray(frames["episode_index"]).ravel()
    on_policy = episode_index >= 1
    assert on_policy.any()
    env = gym.make(f"{NAMESPACE}/{PICK_BAR}", num_points=64).unwrapped
    for index in sorted(set(episode_index[on_policy])):
        rows = np.flatnonzero(episode_index == index)
        labels = np.asarray(frames["action"])[rows]
        executed = np.asarray(frames["observation.state"])[rows][1:, :-1]  # the next frame records the action
        env.reset(seed=episode_env_seed(4, int(index)))
        assert np.allclose(labels[0], env.expert_action(), atol=1e-5)  # the expert's label on that seed's scene
        assert not np.allclose(executed, labels[:-1], atol=1e-3)  # ... but the policy's own attempts
    env.close()
    assert episode_env_seed(4, 2) in training_env_seeds(4, 3)
    with pytest.raises(InputError, match="policy_episodes > 0 needs policy_checkpoint"):
        generate_dataset(PICK_BAR, tmp_path / "x", num_episodes=1, policy_episodes=2)


def test_fixed_length_episodes_stay_available() -> None:
    e = generate_episode(0, PICK_BAR, 5, 4, 1.0, 64, 0.0, stop_at_success=False)
    assert e.length == 4 and e.success[1:].all()


@pytest.mark.parametrize("task,kind", [(PICK_BAR, "cloud"), ("AmbiguousDoor-v1", "flow")])
def test_dataset_records_its_outcome_kind(tmp_path, task: str, kind: str) -> None:
    root = generate_dataset(task, tmp_path / "data", num_episodes=1, attempts_per_episode=2, seed=0, num_points=16,
                            workers=1, progress=False)
    info = json.loads((root / "meta" / "info.json").read_text())
    assert info["scout_outcome_type"] == kind and info["scout_env_id"] == f"{NAMESPACE}/{task}"


def written_meta(tmp_path, outcome_type: str = "cloud", env_id: str | None = None) -> LeRobotDatasetMetadata:
    from lerobot_scout.converters.lerobot_writer import write_dataset

    root = write_dataset(generate_episodes(1, seed=0, num_points=16, attempts=2), tmp_path / "d", "local/x", 16, 3,
                         progress=False, env_id=env_id, outcome_type=outcome_type)
    return LeRobotDatasetMetadata("local/x", root=root)


def test_policy_takes_outcome_kind_and_reconstruction_from_the_dataset(tmp_path) -> None:
    meta = written_meta(tmp_path, "flow", f"{NAMESPACE}/AmbiguousDoor-v1")
    policy = ScoutPolicy(small_config(num_points=16), dataset_meta=meta)  # what `make_policy` passes
    assert policy.config.outcome_type == "flow" and policy.model.flow_decoder is not None
    assert policy.config.reconstruction_weight == 1.0  # the paper's lambda for flow outcomes (A.4)
    assert policy.config.num_components == 4


def test_policy_refuses_an_outcome_kind_that_contradicts_the_dataset(tmp_path) -> None:
    meta = written_meta(tmp_path, "flow")
    with pytest.raises(ValueError, match="outcome_type='cloud' contradicts the dataset.*scout_outcome_type='flow'"):
        ScoutPolicy(small_config(num_points=16, outcome_type="cloud"), dataset_meta=meta)


@pytest.mark.parametrize("task,components,selection", [("OpenBox-v1", 2, "argmax"), ("TurnFaucet-v1", 2, "argmax"),
                                                        ("PickBar-v1", 4, "sample")])
def test_binary_tasks_get_two_components(tmp_path, task: str, components: int, selection: str) -> None:
    meta = written_meta(tmp_path, "cloud", f"{NAMESPACE}/{task}")
    policy = ScoutPolicy(small_config(num_points=16), dataset_meta=meta)
    assert policy.config.num_components == components
    assert policy.model.policy.delta_weight.out_features == components
    assert policy.config.reconstruction_weight == 0.0 and policy.model.flow_decoder is None
    # SCOUT acts with the heaviest component on the binary tasks (chosen on validation seeds); a value given
    # wins, and the baselines always sample (the paper's baselines draw their mixture every attempt).
    assert policy.config.action_selection == selection
    given = ScoutPolicy(small_config(num_points=16, action_selection="sample"), dataset_meta=meta)
    assert given.config.action_selection == "sample"
    from lerobot_scout.policies.raw_gmm.configuration_raw_gmm import ScoutRawGmmConfig

    baseline = ScoutRawGmmConfig(num_points=16, num_groups=4)
    baseline.resolve_dataset_defaults(json.loads((meta.root / "meta" / "info.json").read_text()))
    assert baseline.action_selection == "sample"


def test_inference_window_defaults_to_the_trained_history() -> None:
    assert small_config(history_length=6).inference_history_length == 6
    assert small_config(history_length=6, inference_history_length=19).inference_history_length == 19


def test_cpu_preset_tokens_cover_the_cloud() -> None:
    """At N = 1200, 32 groups of 32 nearest neighbours left 22-27 % of the points out of every token."""
    config = ScoutConfig(num_points=1200, device="cpu", **contract_features(1200))
    env = gym.make(f"{NAMESPACE}/OpenBox-v1", num_points=1200)  # the task with the most spread-out cloud
    clouds = torch.tensor(np.stack([env.reset(seed=900 + s)[0]["environment_state"][0] for s in range(3)]))
    env.close()
    groups = group_points(clouds, config.num_groups, config.group_size)
    for row in groups.neighbour_index:
        covered = torch.zeros(1200, dtype=torch.bool)
        covered[row.flatten()] = True
        assert (~covered).float().mean() < 0.03, f"{(~covered).float().mean():.1%} of the points in no token"
