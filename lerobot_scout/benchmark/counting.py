"""Exact attempt counting: attempts to success from per-attempt `info["is_success"]` records, never from rewards.

Why not `lerobot-eval`'s `sum_reward`: LeRobot 0.4.4 masks with `arange(n_steps) <= done_index + 1`, and under the
vector env's SAME_STEP autoreset the kept extra step is the *next* episode's first attempt, so every episode but the
last of its batch gets one attempt too many (huggingface/lerobot#4485, see tests/test_counting.py).

`rollout_attempts` is the harness's own evaluation loop. It drives any gymnasium vector env built with SAME_STEP
autoreset (what `lerobot.envs.factory.make_env` returns) and records, for every env of the batch, the success flag
of each attempt up to that env's first `terminated | truncated`: on that step the flag is read from
`info["final_info"]` (the terminal step's info), on every other step from `info`. Steps after an env's first done
(its autoreset into the next episode) are never recorded.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import gymnasium as gym
import numpy as np


@dataclass
class EpisodeRecord:
    """One evaluated episode: its seed, the success flag of each attempt made, and the hidden value (privileged,
    recorded for the report only)."""

    seed: int
    attempt_successes: list[bool] = field(default_factory=list)
    hidden_param: float | None = None


def count_attempts(attempt_successes: Sequence[bool], max_attempts: int) -> tuple[int, bool]:
    """(attempts to success, success within `max_attempts`) of one episode from its per-attempt success flags.

    An episode that never succeeds within the limit counts as `max_attempts` (censored at the limit, as in the
    paper). Flags after the limit are ignored."""
    if max_attempts < 1:
        raise ValueError(f"max_attempts must be >= 1, got {max_attempts}")
    for index, success in enumerate(list(attempt_successes)[:max_attempts]):
        if bool(success):
            return index + 1, True
    return max_attempts, False


def count_episodes(records: Sequence[EpisodeRecord], max_attempts: int) -> tuple[np.ndarray, np.ndarray]:
    """`count_attempts` over episodes: (attempts int array, success bool array), in record order."""
    counted = [count_attempts(record.attempt_successes, max_attempts) for record in records]
    attempts = np.array([c[0] for c in counted], dtype=int)
    successes = np.array([c[1] for c in counted], dtype=bool)
    return attempts, successes


def hidden_param_of(info: dict[str, Any], index: int | None = None) -> float | None:
    """The hidden value from an env info dict: `info["privileged"]["hidden_param"]` (current tasks) or the old
    top-level `info["hidden_param"]`; `index` picks an env of a vector env's stacked info. None if absent."""
    source = info.get("privileged", info)
    if not isinstance(source, dict) or "hidden_param" not in source:
        source = info
    if "hidden_param" not in source:
        return None
    value = source["hidden_param"]
    if index is not None:
        value = np.asarray(value)[index]
    return float(value)


class Agent(Protocol):
    """What `rollout_attempts` drives: one action per env of the batch per attempt."""

    def reset(self, env: gym.vector.VectorEnv, seeds: list[int], observation: dict, info: dict) -> None:
        """Called once per batch, after `env.reset(seed=seeds)`."""

    def act(self, observation: dict) -> np.ndarray:
        """(num_envs, action_dim) float array for the current observations."""

    def observe(self, actions: np.ndarray, observation: dict, successes: np.ndarray, done: np.ndarray) -> None:
        """Called after each step with that step's actions, the new observations (for a done env: the autoreset
        one, so agents must ignore it), the attempt's success flags and which envs finished on this step."""


def step_successes(info: dict[str, Any], finished: np.ndarray) -> np.ndarray:
    """Per-env success flag of the attempt just made: from `final_info` for envs that finished on this step
    (their top-level info is already the next episode's reset info), from `info` for the others."""
    num_envs = len(finished)
    successes = np.zeros(num_envs, dtype=bool)
    if "is_success" in info:
        successes[:] = np.asarray(info["is_success"], dtype=bool)
    if finished.any():
        if "final_info" not in info or "is_success" not in info["final_info"]:
            raise KeyError("an env finished but info['final_info']['is_success'] is missing: the harness needs a "
                           "SAME_STEP-autoreset vector env whose envs return is_success in every info")
        final = np.asarray(info["final_info"]["is_success"], dtype=bool)
        successes[finished] = final[finished]
    elif "is_success" not in info:
        raise KeyError("info['is_success'] is missing: every attempt must report is_success")
    return successes


def rollout_attempts(env: gym.vector.VectorEnv, agent: Agent, seeds: Sequence[int],
                     on_episode: Callable[[EpisodeRecord], None] | None = None,
                     options: dict[str, Any] | None = None) -> list[EpisodeRecord]:
    """Evaluate `agent` on one episode per seed, `env.num_envs` episodes at a time; returns the records in seed
    order. The last batch may be partial: its spare envs get the last seed again and are not recorded. `options`
    go to every batch's `env.reset` (the same for all its envs)."""
    seeds = [int(s) for s in seeds]
    num_envs = env.num_envs
    max_steps = int(env.call("_max_episode_steps")[0])
    records: list[EpisodeRecord] = []
    for start in range(0, len(seeds), num_envs):
        batch = seeds[start:start + num_envs]
        padded = batch + [batch[-1]] * (num_envs - len(batch))
        observation, info = env.reset(seed=padded, options=options)
        batch_records = [EpisodeRecord(seed=s, hidden_param=hidden_param_of(info, i)) for i, s in enumerate(padded)]
        agent.reset(env, padded, observation, info)
        done = np.zeros(num_envs, dtype=bool)
        for _ in range(max_steps):
            if done.all():
                break
            actions = agent.act(observation)
            observation, _, terminated, truncated, info = env.step(actions)
            finished = (np.asarray(terminated) | np.asarray(truncated)) & ~done
            successes = step_successes(info, finished)
            for i in np.flatnonzero(~done):
                batch_records[i].attempt_successes.append(bool(successes[i]))
                # The tasks report the hidden value only on steps (never at reset); a finished env's own info
                # is in `final_info` (its top-level info is already the next episode's reset info).
                step_info = info["final_info"] if finished[i] and "final_info" in info else info
                value = hidden_param_of(step_info, i)
                if value is not None:
                    batch_records[i].hidden_param = value
            agent.observe(actions, observation, successes, finished)
            done |= finished
        for record in batch_records[:len(batch)]:
            records.append(record)
            if on_episode is not None:
                on_episode(record)
    return records
