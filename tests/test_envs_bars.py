"""Pick Bar v1 against HAVE (bar length 0.4-1.0 m, the whole bar in view, 2 mm point noise by default), the
LeRobot config following the env's noise default, and datasets recording the env id they came from."""

from __future__ import annotations

import json
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import lerobot_scout.envs as scout_envs  # noqa: E402

PICK_BAR = next(task for task, (_, env_type) in scout_envs.TASKS.items() if env_type == "scout_pick_bar")


def test_pick_bar_lengths_span_have_and_the_whole_bar_is_seen() -> None:
    """Bars of 0.4-1.0 m (HAVE); the fused depth cameras see a bar from end to end, the longest included."""
    env = gym.make(f"lerobot_scout/{PICK_BAR}", num_points=64, point_noise_std_m=0.0)
    task = env.unwrapped
    lengths, coverages = [], []
    for seed in range(40):
        env.reset(seed=seed)
        points, _ = task.capture_cloud()
        axis = np.array([np.cos(task.bar_yaw_rad), np.sin(task.bar_yaw_rad)])
        along = (points[:, :2] - task.bar_centre_m) @ axis
        lengths.append(task.bar_length_m)
        coverages.append((along.max() - along.min()) / task.bar_length_m)
    assert min(lengths) < 0.5 and max(lengths) > 0.9 and 0.4 <= min(lengths) and max(lengths) <= 1.0
    assert min(coverages) > 0.97, min(coverages)
    env.close()


def test_pick_bar_point_noise_defaults_to_2_mm_and_can_be_switched_off() -> None:
    clean = gym.make(f"lerobot_scout/{PICK_BAR}", num_points=400, point_noise_std_m=0.0)
    noisy = gym.make(f"lerobot_scout/{PICK_BAR}", num_points=400)
    assert noisy.unwrapped.point_noise_std_m == 0.002
    clean_obs, _ = clean.reset(seed=4)
    noisy_obs, _ = noisy.reset(seed=4)
    # The same points are drawn (same seed), then the noise: the difference is the noise itself.
    difference_m = noisy_obs["environment_state"][0] - clean_obs["environment_state"][0]
    assert 0.0017 < difference_m.std() < 0.0023, difference_m.std()
    clean.close()
    noisy.close()


def test_lerobot_env_config_noise_follows_the_env_default() -> None:
    pytest.importorskip("lerobot")
    from lerobot.envs.configs import EnvConfig

    config = EnvConfig.get_choice_class("scout_pick_bar")(num_points=64)
    env = gym.make(config.gym_id, **config.gym_kwargs)
    assert env.unwrapped.point_noise_std_m == 0.002
    env.close()
    config = EnvConfig.get_choice_class("scout_pick_bar")(num_points=64, point_noise_std_m=0.0)
    assert config.gym_kwargs["point_noise_std_m"] == 0.0


def test_generated_dataset_records_its_env_id(tmp_path) -> None:
    pytest.importorskip("lerobot")
    from lerobot_scout.converters.generate import generate_dataset

    root = generate_dataset(PICK_BAR, tmp_path / "data", num_episodes=1, attempts_per_episode=2, seed=0,
                            num_points=16, workers=1, progress=False)
    info = json.loads((root / "meta" / "info.json").read_text())
    assert info["scout_env_id"] == f"lerobot_scout/{PICK_BAR}"
