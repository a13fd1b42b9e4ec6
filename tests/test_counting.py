"""Exact attempt counting against a toy vector env whose episodes succeed at known attempts; and the upstream
`lerobot-eval` `sum_reward` overcount pinned on the same env (LeRobot 0.4.4, huggingface/lerobot#4485)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, SyncVectorEnv

from lerobot_scout.benchmark.counting import EpisodeRecord, count_attempts, count_episodes, rollout_attempts

SUCCESS_AT = {0: 2, 1: 5, 2: 9}  # seed -> the attempt that succeeds
MAX_ATTEMPTS = 20


class ToyAttemptEnv(gym.Env):
    """Succeeds exactly at attempt SUCCESS_AT[seed] whatever the action; reward 0 on success, -1 otherwise (the
    project's attempt reward)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self) -> None:
        self.observation_space = spaces.Dict({"agent_pos": spaces.Box(-1e3, 1e3, (1,), np.float32)})
        self.action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self._target, self._attempt = 1, 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._target, self._attempt = SUCCESS_AT.get(seed, MAX_ATTEMPTS + 5), 0
        return {"agent_pos": np.zeros(1, np.float32)}, {"is_success": False}

    def step(self, action):
        self._attempt += 1
        success = self._attempt == self._target
        observation = {"agent_pos": np.array([self._attempt], np.float32)}
        return observation, 0.0 if success else -1.0, success, False, {"is_success": success}

    def render(self):
        return np.zeros((4, 4, 3), np.uint8)


def toy_vector_env(num_envs: int) -> SyncVectorEnv:
    factory = lambda: gym.wrappers.TimeLimit(ToyAttemptEnv(), max_episode_steps=MAX_ATTEMPTS)  # noqa: E731
    return SyncVectorEnv([factory] * num_envs, autoreset_mode=AutoresetMode.SAME_STEP)


class ZeroAgent:
    def reset(self, env, seeds, observation, info):
        self.num_envs = env.num_envs

    def act(self, observation):
        return np.zeros((self.num_envs, 1), np.float32)

    def observe(self, actions, observation, successes, done):
        pass


def test_count_attempts_first_success_and_censoring() -> None:
    assert count_attempts([False, True, True], MAX_ATTEMPTS) == (2, True)
    assert count_attempts([False] * 20, MAX_ATTEMPTS) == (20, False)
    assert count_attempts([False] * 20 + [True], MAX_ATTEMPTS) == (20, False)  # after the limit: not counted
    attempts, successes = count_episodes([EpisodeRecord(0, [True]), EpisodeRecord(1, [False, False])], 5)
    assert attempts.tolist() == [1, 5] and successes.tolist() == [True, False]


def test_harness_counts_toy_batch_exactly() -> None:
    records = rollout_attempts(toy_vector_env(3), ZeroAgent(), seeds=[0, 1, 2])
    attempts, successes = count_episodes(records, MAX_ATTEMPTS)
    assert attempts.tolist() == [2, 5, 9]
    assert successes.all()
    assert [r.seed for r in records] == [0, 1, 2]


def test_harness_counts_partial_batches_and_failures() -> None:
    # 4 episodes in batches of 3 (the last batch padded), one of them never succeeding.
    records = rollout_attempts(toy_vector_env(3), ZeroAgent(), seeds=[2, 1, 0, 99])
    attempts, successes = count_episodes(records, MAX_ATTEMPTS)
    assert attempts.tolist() == [9, 5, 2, 20]
    assert successes.tolist() == [True, True, True, False]
    # Each record stops at its episode's end: nothing of the autoreset episode that follows is recorded.
    assert [len(r.attempt_successes) for r in records] == [9, 5, 2, 20]


def _zero_policy():
    """The least `lerobot-eval`'s `eval_policy` accepts: a `PreTrainedPolicy` that always acts 0."""
    from dataclasses import dataclass

    from lerobot.configs.policies import PreTrainedConfig
    from lerobot.policies.pretrained import PreTrainedPolicy

    @dataclass
    class ToyConfig(PreTrainedConfig):
        observation_delta_indices = action_delta_indices = reward_delta_indices = None

        def get_optimizer_preset(self):
            return None

        def get_scheduler_preset(self):
            return None

        def validate_features(self) -> None:
            pass

    class ToyPolicy(PreTrainedPolicy):
        config_class, name = ToyConfig, "toy"

        def get_optim_params(self):
            return []

        def reset(self) -> None:
            pass

        def forward(self, batch):
            raise NotImplementedError

        def predict_action_chunk(self, batch):
            return self.select_action(batch)[:, None]

        def select_action(self, batch):
            return torch.zeros(len(batch["observation.state"]), 1)

    return ToyPolicy(ToyConfig(device="cpu"))


def test_stock_lerobot_eval_sum_reward_overcounts_on_the_same_env() -> None:
    """Pins the upstream bug: `1 - sum_reward` gives 3, 6, 9 for episodes that succeed at attempts 2, 5, 9,
    because the metrics mask keeps the next episode's first attempt. If this starts failing, LeRobot fixed it."""
    from lerobot.processor import PolicyProcessorPipeline
    from lerobot.processor.converters import policy_action_to_transition, transition_to_policy_action
    from lerobot.scripts.lerobot_eval import eval_policy

    identity = PolicyProcessorPipeline(steps=[])
    action_identity = PolicyProcessorPipeline(steps=[], to_transition=policy_action_to_transition,
                                              to_output=transition_to_policy_action)
    info = eval_policy(toy_vector_env(3), _zero_policy(), identity, identity, identity, action_identity,
                       n_episodes=3, start_seed=0)
    from_sum_reward = [1 - episode["sum_reward"] for episode in info["per_episode"]]
    assert from_sum_reward == pytest.approx([3, 6, 9])
