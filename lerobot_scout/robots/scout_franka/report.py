"""What a `scout_franka` evaluation reports: attempts to success per hidden value (counted exactly from the env's
attempt log) and the paper's belief probe (a linear probe from q to the normalised centre of mass at each attempt).

q at attempt t is the policy's adapted belief when it chose attempt t, i.e. after adapting over attempts 0..t-1. It
is recomputed by feeding the logged observations (exactly what `lerobot-eval` gave the policy) through the same
checkpoint: adaptation is deterministic given the attempt history, so this is the belief the policy acted on.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lerobot_scout.benchmark.counting import EpisodeRecord, count_episodes
from lerobot_scout.robots.scout_franka.primitives import principal_axis


def attempts_by_hidden_value(records: list[EpisodeRecord], max_attempts: int) -> dict[float, tuple[np.ndarray,
                                                                                                  np.ndarray]]:
    """hidden value -> (attempts to success, success within the limit) of its episodes (censored at the limit)."""
    attempts, successes = count_episodes(records, max_attempts)
    table: dict[float, tuple[list, list]] = {}
    for record, count, success in zip(records, attempts, successes):
        entry = table.setdefault(round(float(record.hidden_param), 6), ([], []))
        entry[0].append(int(count))
        entry[1].append(bool(success))
    return {value: (np.array(a), np.array(s)) for value, (a, s) in sorted(table.items())}


def normalised_hidden_value(scene_points: np.ndarray, hidden_param_m: float) -> float:
    """The CoM offset divided by half the bar's visible length (-1 and 1 are its ends), measured from the cloud."""
    points = np.asarray(scene_points, dtype=np.float64)
    along = (points - points.mean(axis=0)) @ principal_axis(points)
    return float(hidden_param_m / (0.5 * (along.max() - along.min())))


def belief_trajectories(checkpoint: Path, log_dir: Path, seeds: list[int], num_points: int) -> dict[int, np.ndarray]:
    """seed -> (attempts, belief_dim) q at each attempt of that logged episode."""
    import torch
    from lerobot.envs.utils import preprocess_observation

    from lerobot_scout.benchmark.agents import checkpoint_summary, load_policy_agent

    agent = load_policy_agent(Path(checkpoint), checkpoint_summary(Path(checkpoint))["type"], num_points)
    policy = agent.policy
    trajectories = {}
    for seed in seeds:
        with np.load(Path(log_dir) / f"observations_seed{seed}.npz") as logged:
            environment_state, agent_pos = logged["environment_state"], logged["agent_pos"]
        policy.reset()
        beliefs = []
        for t in range(len(environment_state) - 1):  # the last observation follows the last attempt
            batch = preprocess_observation({"environment_state": environment_state[t][None],
                                            "agent_pos": agent_pos[t][None]})
            batch["task"] = [""]
            with torch.inference_mode():
                policy.select_action(agent.preprocessor(batch))  # records the attempt just observed
            belief = policy._adapted_belief() if policy.config.adapt_belief else None  # needs autograd: no inference mode
            if belief is None:
                belief = policy.model.initial_beliefs(1)
            beliefs.append(belief[0].detach().cpu().numpy().ravel())
        trajectories[seed] = np.stack(beliefs)
    return trajectories


def linear_probe_r2(features: np.ndarray, targets: np.ndarray, ridge: float = 1.0) -> float:
    """Leave-one-out R^2 of a ridge-regularised linear probe (standardised features, intercept unpenalised)."""
    x = np.asarray(features, dtype=np.float64)
    y = np.asarray(targets, dtype=np.float64)
    if len(y) < 3:
        raise ValueError(f"a leave-one-out probe needs at least 3 episodes, got {len(y)}")
    scale = x.std(axis=0)
    x = (x - x.mean(axis=0)) / np.where(scale > 1e-12, scale, 1.0)
    design = np.c_[np.ones(len(y)), x]
    penalty = ridge * np.eye(design.shape[1])
    penalty[0, 0] = 0.0
    hat = design @ np.linalg.solve(design.T @ design + penalty, design.T)
    residuals = (y - hat @ y) / (1.0 - np.diag(hat))
    total = np.sum((y - y.mean()) ** 2)
    return float(1.0 - np.sum(residuals**2) / total) if total > 0 else float("nan")


def probe_by_attempt(trajectories: dict[int, np.ndarray], targets: dict[int, float],
                     min_episodes: int = 3) -> list[tuple[int, int, float]]:
    """(attempt index from 1, episodes still running at it, leave-one-out R^2) for every attempt index that
    at least `min_episodes` episodes reached."""
    rows = []
    longest = max(len(q) for q in trajectories.values())
    for t in range(longest):
        seeds = [s for s, q in trajectories.items() if len(q) > t]
        if len(seeds) < min_episodes:
            break
        r2 = linear_probe_r2(np.stack([trajectories[s][t] for s in seeds]), np.array([targets[s] for s in seeds]))
        rows.append((t + 1, len(seeds), r2))
    return rows
