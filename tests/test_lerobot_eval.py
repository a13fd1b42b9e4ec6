"""The stock `lerobot-eval` runs every task end to end with a (trivial, untrained) SCOUT checkpoint."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import pytest
import torch
from lerobot.policies.factory import make_pre_post_processors

from lerobot_scout.envs import TASKS
from lerobot_scout.envs.lerobot_config import ENV_CONFIGS
from lerobot_scout.policies.scout.modeling_scout import ScoutPolicy

from conftest import small_config
from test_lerobot_cli import run_cli

NUM_POINTS = 128


def trivial_checkpoint(root: Path, action_dim: int) -> Path:
    torch.manual_seed(0)
    config = small_config(num_points=NUM_POINTS, action_dim=action_dim,
                          outcome_type="flow" if action_dim == 6 else "cloud")
    policy = ScoutPolicy(config)
    policy.save_pretrained(root)
    for pipeline in make_pre_post_processors(config):
        pipeline.save_pretrained(root)
    return root


@pytest.mark.parametrize("env_type", [env_type for _, env_type in TASKS.values()])
def test_lerobot_eval_runs_task(env_type: str, tmp_path: Path) -> None:
    checkpoint = trivial_checkpoint(tmp_path / "policy", ENV_CONFIGS[env_type].action_dim)
    out = tmp_path / "eval"
    run_cli("lerobot-eval", f"--policy.path={checkpoint}", f"--env.type={env_type}", f"--env.num_points={NUM_POINTS}",
            "--eval.n_episodes=2", "--eval.batch_size=2", "--policy.device=cpu", f"--output_dir={out}", cwd=tmp_path)
    info = json.loads((out / "eval_info.json").read_text())
    overall = info["overall"]
    assert overall["n_episodes"] == 2
    # Reward 0 for the attempt that succeeds, -1 per failed attempt, at most `max_attempts` attempts: so each
    # episode's success, max reward and return must agree (even with the one-step leak of notes 9.1, which
    # takes reward and success from the same step).
    max_attempts = gym.spec(ENV_CONFIGS[env_type]().gym_id).max_episode_steps
    metrics = info["per_task"][0]["metrics"]
    for sum_reward, max_reward, success in zip(metrics["sum_rewards"], metrics["max_rewards"], metrics["successes"],
                                               strict=True):
        assert max_reward == (0.0 if success else -1.0), (sum_reward, max_reward, success)
        assert sum_reward == int(sum_reward) and -max_attempts <= sum_reward <= 0, sum_reward
        if not success:
            assert sum_reward == -max_attempts  # a failed episode ran out of attempts, all failures
    assert overall["pc_success"] == 100.0 * sum(metrics["successes"]) / 2
    assert len(list((out / "videos").rglob("*.mp4"))) >= 1
