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


CHECKPOINTS = Path(__file__).resolve().parents[1] / "checkpoints"
SHIPPED = sorted(p for p in CHECKPOINTS.iterdir() if (p / "config.json").exists()) if CHECKPOINTS.exists() else []
MAX_CHECKPOINT_BYTES = 5 * 1024 * 1024


def shipped_env_type(checkpoint: Path) -> str:
    """`checkpoints/<task>/` is named after its env type without the `scout_` prefix (pick_bar: scout_pick_bar)."""
    return f"scout_{checkpoint.name}"


def test_checkpoints_are_shipped() -> None:
    assert SHIPPED, f"no trained checkpoint under {CHECKPOINTS}"


@pytest.mark.parametrize("checkpoint", SHIPPED, ids=lambda p: p.name)
def test_shipped_checkpoint_runs_in_stock_lerobot_eval(checkpoint: Path, tmp_path: Path) -> None:
    """On a fresh clone, `lerobot-eval --policy.path=checkpoints/<task>` works without training."""
    size = sum(f.stat().st_size for f in checkpoint.iterdir())
    assert size <= MAX_CHECKPOINT_BYTES, f"{checkpoint} is {size / 2**20:.1f} MB, over 5 MB"
    env_type = shipped_env_type(checkpoint)
    assert env_type in ENV_CONFIGS, f"{checkpoint.name} names no task (expected one of {sorted(ENV_CONFIGS)})"
    policy = ScoutPolicy.from_pretrained(checkpoint)  # strict: every weight present and used
    assert policy.config.action_dim == ENV_CONFIGS[env_type].action_dim
    out = tmp_path / "eval"
    run_cli("lerobot-eval", f"--policy.path={checkpoint}", f"--env.type={env_type}",
            f"--env.num_points={policy.config.num_points}", "--eval.n_episodes=2", "--eval.batch_size=2",
            "--policy.device=cpu", f"--output_dir={out}", cwd=tmp_path)
    assert json.loads((out / "eval_info.json").read_text())["overall"]["n_episodes"] == 2
