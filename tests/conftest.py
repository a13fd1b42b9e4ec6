"""Shared fixtures: small SCOUT configs and contract-shaped batches built from the synthetic task."""

from __future__ import annotations

import os
import sys
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("MUJOCO_GL", "egl")

import pytest  # noqa: E402
import torch  # noqa: E402
from lerobot.configs.types import FeatureType, PolicyFeature  # noqa: E402

from lerobot_scout.policies.scout.configuration_scout import ScoutConfig  # noqa: E402
from lerobot_scout.synthetic import generate_episodes  # noqa: E402

SMALL_POINTS = 96


def cli_path(name: str) -> str:
    """A console script of this environment (`lerobot-train`, `scout-generate`, ...), found next to the running
    interpreter, so the tests need no activated venv and never pick up another install's script on PATH."""
    path = Path(sys.executable).parent / name
    if not path.is_file():
        raise FileNotFoundError(f"console script {name!r} not found next to {sys.executable}; "
                                "install the package in this interpreter (pip install -e '.[test]')")
    return str(path)


def contract_features(num_points: int, action_dim: int = 3) -> dict:
    return dict(
        input_features={
            "observation.environment_state": PolicyFeature(FeatureType.ENV, (2, num_points, 3)),
            "observation.state": PolicyFeature(FeatureType.STATE, (action_dim + 1,)),
        },
        output_features={"action": PolicyFeature(FeatureType.ACTION, (action_dim,))},
    )


def small_config(num_points: int = SMALL_POINTS, action_dim: int = 3, **overrides) -> ScoutConfig:
    sizes = dict(d_model=32, num_heads=2, num_groups=12, group_size=12, policy_layers=1, dynamics_layers=1,
                 encoder_layers=1, belief_dim=8, outcome_dim=8, history_length=4, inner_steps=2)
    sizes.update(overrides)
    return ScoutConfig(num_points=num_points, device="cpu", **contract_features(num_points, action_dim), **sizes)


def synthetic_batch(num_episodes: int, history_length: int, num_points: int = SMALL_POINTS, seed: int = 0) -> dict:
    """Windows of frames 0..H of synthetic episodes, shaped like LeRobot's delta-timestamp batches."""
    episodes = generate_episodes(num_episodes, seed, num_points, attempts=history_length + 1)
    return {
        "observation.environment_state": torch.stack([torch.from_numpy(e.environment_state) for e in episodes]),
        "observation.state": torch.stack([torch.from_numpy(e.state) for e in episodes]),
        "action": torch.stack([torch.from_numpy(e.action[-1]) for e in episodes]),
    }


def episode_frames(seed: int, attempts: int = 5, num_envs: int = 1) -> list[dict]:
    """The frames of `num_envs` synthetic episodes as `select_action` batches, (num_envs, ...) per frame."""
    episodes = generate_episodes(num_envs, seed, SMALL_POINTS, attempts)
    return [
        {
            "observation.environment_state": torch.stack([torch.from_numpy(e.environment_state[t]) for e in episodes]),
            "observation.state": torch.stack([torch.from_numpy(e.state[t]) for e in episodes]),
        }
        for t in range(attempts)
    ]


@pytest.fixture
def config() -> ScoutConfig:
    return small_config()
