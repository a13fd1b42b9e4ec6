"""`scout-analyze CHECKPOINT --task T`: what the adapted belief q holds, from rollouts of a SCOUT checkpoint.

The paper's analyses (Section 5 and Appendix "belief probe"), measured on this package's tasks:
- `belief_pca.png`: q at the first attempt (q0), the third, and the last (success or give-up) of every episode,
  projected on the top two principal components of all of them, coloured by the hidden value (or mode);
- the probe: an MLP (hidden 128 and 64, ReLU) regressing the hidden value (for the bars: the centre of mass offset
  from the bar's middle) from q at the successful attempt, five-fold cross-validated R^2 over episodes, episodes
  that succeed at their first attempt (q still q0) or never excluded. Written in torch with our own folds
  (scikit-learn is not a dependency); `probe.png` plots out-of-fold predictions against the truth;
- `action_distribution.png`: the mixture over the scene cloud at each attempt of one episode (means drawn top-down,
  size and colour by weight, executed and expert actions marked);
- the door only: cross-trajectory transfer. q adapted on door A's three failed attempts is used on another door B
  with the same mode, in B's closed pose; NLL of B's expert action and top-100 mode accuracy (the share of the
  100 heaviest components that open B fastest under its true mode, see `mode_of_directions`), against q0 and q
  adapted on B itself.
Everything goes to `OUT/analysis.json`; the first `--save-rollouts` episodes go to `OUT/rollouts/*.npz` in the
rollout format plus the executed actions and the mixtures, for `scout-viz --npz`.

Rollouts use LeRobot's vector env and the checkpoint's processors, as `lerobot-eval` does, with attempts counted
from per-attempt `info["is_success"]` (`benchmark.counting.rollout_attempts`). Env seeds come from their own seed
stream (`SeedSequence([seed, ANALYSIS_STREAM])`), not from `scout-generate`'s per-episode stream.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lerobot_scout.envs import MAX_ATTEMPTS, NAMESPACE, TASKS

ANALYSIS_STREAM = 0xA7A1  # separates the analysis seeds from anything else drawn from --seed
PROBE_HIDDEN_UNITS = (128, 64)
PROBE_FOLDS = 5
PROBE_EPOCHS = 400
PROBE_LR = 3e-3
PROBE_WEIGHT_DECAY = 1e-4
TOP_COMPONENTS = 100
DOOR_FAILURES = 3
MIN_PROBE_SAMPLES = 2 * PROBE_FOLDS


class AnalysisInputError(ValueError):
    """A checkpoint or option that cannot be analysed; the CLI prints it on one line and exits 2."""


@dataclass
class RolloutEpisode:
    """One analysed episode: per attempt the observation, the expert label, the executed action, the belief the
    action was chosen with and the mixture it was drawn from, plus the success flags."""

    seed: int
    hidden_param: float
    environment_state: list[np.ndarray] = field(default_factory=list)
    state: list[np.ndarray] = field(default_factory=list)
    expert_action: list[np.ndarray] = field(default_factory=list)
    executed_action: list[np.ndarray] = field(default_factory=list)
    belief: list[np.ndarray] = field(default_factory=list)
    mixture_means: list[np.ndarray] = field(default_factory=list)
    mixture_log_weights: list[np.ndarray] = field(default_factory=list)
    successes: list[bool] = field(default_factory=list)

    @property
    def first_success(self) -> int | None:
        """Index of the first successful attempt, None if none."""
        return next((t for t, s in enumerate(self.successes) if s), None)

    def save_npz(self, path: Path, task: str) -> None:
        """The rollout format (`converters.rollout_format`) plus `executed_action` and the mixture per attempt."""
        from lerobot_scout.envs.base import attempt_reward

        length = len(self.successes)
        np.savez(path, task=np.array(task),
                 environment_state=np.stack(self.environment_state[:length]).astype(np.float32),
                 state=np.stack(self.state[:length]).astype(np.float32),
                 action=np.stack(self.expert_action[:length]).astype(np.float32),
                 reward=np.array([attempt_reward(s) for s in self.successes], np.float32),
                 success=np.array(self.successes, bool),
                 hidden_param=np.full(length, self.hidden_param, np.float32),
                 executed_action=np.stack(self.executed_action[:length]).astype(np.float32),
                 mixture_means=np.stack(self.mixture_means[:length]).astype(np.float32),
                 mixture_log_weights=np.stack(self.mixture_log_weights[:length]).astype(np.float32))


def belief_and_mixture(policy: Any, scene_points: Any) -> tuple[Any, Any]:
    """(q (B, d), GaussianMixture) the policy acts with right now: q adapted over its buffers (q0 where an env
    has no attempt yet, or with `adapt_belief=false`), the mixture on the given scene clouds (B, N, 3)."""
    import torch

    with torch.inference_mode(False), torch.enable_grad():
        belief = policy._adapted_belief() if policy.config.adapt_belief else None
        with torch.no_grad():
            if belief is None:
                belief = policy.model.initial_beliefs(scene_points.shape[0])
            scene = policy.model.encode_scene(scene_points.clone())
            return belief.detach().clone(), policy.model.policy(belief, scene)


class RecordingAgent:
    """`benchmark.agents.PolicyAgent` that also records, per env and attempt, what `RolloutEpisode` holds."""

    def __init__(self, policy: Any, preprocessor: Any, postprocessor: Any) -> None:
        from lerobot_scout.benchmark.agents import PolicyAgent

        self._agent = PolicyAgent(policy, preprocessor, postprocessor)
        self.policy = policy
        self.episodes: list[RolloutEpisode] = []

    def reset(self, env: Any, seeds: list[int], observation: dict, info: dict) -> None:
        from lerobot_scout.benchmark.counting import hidden_param_of

        self._agent.reset(env, seeds, observation, info)
        self._envs = [e.unwrapped for e in env.envs]
        hidden = [hidden_param_of(info, i) for i in range(len(seeds))]
        self._batch = [RolloutEpisode(seed=s, hidden_param=float(self._envs[i].hidden_param if h is None else h))
                       for i, (s, h) in enumerate(zip(seeds, hidden))]
        self._done = np.zeros(len(seeds), dtype=bool)
        self.episodes.extend(self._batch)

    def act(self, observation: dict) -> np.ndarray:
        import torch

        experts = [e.expert_action() for e in self._envs]
        actions = self._agent.act(observation)
        points = torch.as_tensor(observation["environment_state"][:, 0], dtype=torch.float32)
        belief, mixture = belief_and_mixture(self.policy, points)
        for i in np.flatnonzero(~self._done):
            record = self._batch[i]
            record.environment_state.append(np.asarray(observation["environment_state"][i]))
            record.state.append(np.asarray(observation["agent_pos"][i]))
            record.expert_action.append(np.asarray(experts[i]))
            record.executed_action.append(np.asarray(actions[i]))
            record.belief.append(belief[i].numpy())
            record.mixture_means.append(mixture.means[i].numpy())
            record.mixture_log_weights.append(mixture.log_weights[i].numpy())
        return actions

    def observe(self, actions: np.ndarray, observation: dict, successes: np.ndarray, done: np.ndarray) -> None:
        for i in np.flatnonzero(~self._done):
            self._batch[i].successes.append(bool(successes[i]))
        self._done |= done


def analysis_seeds(seed: int, count: int) -> list[int]:
    """`count` distinct env seeds from the analysis stream of `seed`."""
    states = np.random.SeedSequence([seed, ANALYSIS_STREAM]).generate_state(count * 2)
    return list(dict.fromkeys(int(s) for s in states))[:count]


def rollout(policy: Any, preprocessor: Any, postprocessor: Any, task: str, num_episodes: int, seed: int,
            batch_size: int) -> list[RolloutEpisode]:
    """`num_episodes` recorded episodes of `task` (a `TASKS` key), `batch_size` envs at a time."""
    from lerobot.envs.factory import make_env

    from lerobot_scout.benchmark.counting import rollout_attempts
    from lerobot_scout.envs.lerobot_config import ENV_CONFIGS

    env_type = TASKS[task][1]
    num_envs = max(1, min(batch_size, num_episodes))
    env = make_env(ENV_CONFIGS[env_type](num_points=policy.config.num_points), n_envs=num_envs,
                   use_async_envs=False)[env_type][0]
    agent = RecordingAgent(policy, preprocessor, postprocessor)
    try:
        records = rollout_attempts(env, agent, analysis_seeds(seed, num_episodes))
    finally:
        env.close()
    episodes = agent.episodes[:len(records)]
    for record, episode in zip(records, episodes):
        if record.attempt_successes != episode.successes:
            raise RuntimeError(f"seed {record.seed}: recorded successes {episode.successes} differ from the "
                               f"harness's {record.attempt_successes}")
    return episodes


def is_discrete(values: np.ndarray) -> bool:
    """Modes (door, box, faucet) are small integer indices; centres of mass and frictions are not."""
    return bool(np.all(values == np.round(values)) and len(np.unique(values)) <= 10)


# ----------------------------------------------------------------------------------------------- PCA


def pca_stages(episodes: list[RolloutEpisode]) -> dict[str, Any]:
    """Beliefs at the first, third and last attempt projected on the top two PCs of all of them."""
    stages = {"attempt 1 (q0)": 0, "attempt 3": 2, "last attempt": -1}
    rows, labels, hidden = [], [], []
    for name, index in stages.items():
        for episode in episodes:
            if index < len(episode.belief):
                rows.append(episode.belief[index])
                labels.append(name)
                hidden.append(episode.hidden_param)
    beliefs = np.stack(rows)
    centred = beliefs - beliefs.mean(0)
    _, singular, components = np.linalg.svd(centred, full_matrices=False)
    variance = singular**2 / max(float((singular**2).sum()), 1e-12)
    return {"projected": centred @ components[:2].T, "stage": np.array(labels), "hidden": np.array(hidden),
            "explained_variance_ratio": variance[:2].tolist(), "stages": list(stages)}


def plot_pca(pca: dict[str, Any], path: Path, task: str, hidden_name: str, label: str = "") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    discrete = is_discrete(pca["hidden"])
    fig, axes = plt.subplots(1, len(pca["stages"]), figsize=(4 * len(pca["stages"]), 3.8), sharex=True, sharey=True)
    for ax, stage in zip(axes, pca["stages"]):
        keep = pca["stage"] == stage
        colour = pca["hidden"][keep]
        scatter = ax.scatter(*pca["projected"][keep].T, c=colour, s=14, cmap="tab10" if discrete else "viridis",
                             vmin=pca["hidden"].min(), vmax=pca["hidden"].max())
        ax.set_title(f"{stage} ({keep.sum()} episodes)")
        ax.set_xlabel("PC 1")
    axes[0].set_ylabel("PC 2")
    fig.colorbar(scatter, ax=axes, label=hidden_name)
    fig.suptitle(f"{task}: adapted belief q{label}", y=1.0 + 0.06 * (1 + label.count("\n")))
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


# --------------------------------------------------------------------------------------------- probe


def probe_samples(episodes: list[RolloutEpisode]) -> tuple[np.ndarray, np.ndarray]:
    """(q at the successful attempt, hidden value) of every episode that succeeded after at least one failure."""
    rows = [(e.belief[e.first_success], e.hidden_param) for e in episodes if e.first_success not in (None, 0)]
    if not rows:
        return np.zeros((0, 0)), np.zeros(0)
    return np.stack([r[0] for r in rows]), np.array([r[1] for r in rows])


def _fit_mlp(x: Any, y: Any, seed: int) -> Any:
    import torch
    from torch import nn

    torch.manual_seed(seed)
    sizes = (x.shape[1], *PROBE_HIDDEN_UNITS)
    layers: list[nn.Module] = []
    for fan_in, fan_out in zip(sizes[:-1], sizes[1:]):
        layers += [nn.Linear(fan_in, fan_out), nn.ReLU()]
    model = nn.Sequential(*layers, nn.Linear(sizes[-1], 1))
    optimizer = torch.optim.Adam(model.parameters(), lr=PROBE_LR, weight_decay=PROBE_WEIGHT_DECAY)
    for _ in range(PROBE_EPOCHS):
        optimizer.zero_grad()
        loss = (model(x).squeeze(-1) - y).square().mean()
        loss.backward()
        optimizer.step()
    return model


def probe_r2(features: np.ndarray, targets: np.ndarray, seed: int, folds: int = PROBE_FOLDS) -> dict[str, Any]:
    """Five-fold cross-validated R^2 of the MLP probe: out-of-fold predictions pooled over the folds (inputs and
    target standardised with the training folds' statistics). `per_fold` gives each fold's own R^2."""
    import torch

    n = len(targets)
    if n < max(MIN_PROBE_SAMPLES, 2 * folds):
        return {"r2": None, "samples": n, "reason": f"needs at least {max(MIN_PROBE_SAMPLES, 2 * folds)} episodes "
                                                   "that succeed after a failure"}
    order = np.random.default_rng(seed).permutation(n)
    predictions = np.zeros(n)
    per_fold = []
    for k, test in enumerate(np.array_split(order, folds)):
        train = np.setdiff1d(order, test)
        x_mean, x_std = features[train].mean(0), features[train].std(0) + 1e-8
        y_mean, y_std = targets[train].mean(), targets[train].std() + 1e-8
        as_x = lambda rows: torch.as_tensor((features[rows] - x_mean) / x_std, dtype=torch.float32)  # noqa: E731
        model = _fit_mlp(as_x(train), torch.as_tensor((targets[train] - y_mean) / y_std, dtype=torch.float32),
                         seed + k)
        with torch.no_grad():
            predictions[test] = model(as_x(test)).squeeze(-1).numpy() * y_std + y_mean
        per_fold.append(r2_score(targets[test], predictions[test]))
    return {"r2": r2_score(targets, predictions), "per_fold": per_fold, "samples": n, "folds": folds,
            "predictions": predictions.tolist(), "targets": targets.tolist()}


def r2_score(truth: np.ndarray, predicted: np.ndarray) -> float:
    total = float(np.square(truth - truth.mean()).sum())
    return 1.0 - float(np.square(truth - predicted).sum()) / max(total, 1e-12)


def plot_probe(probe: dict[str, Any], path: Path, task: str, hidden_name: str, label: str = "") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    truth, predicted = np.array(probe["targets"]), np.array(probe["predictions"])
    fig, ax = plt.subplots(figsize=(4.2, 4))
    ax.scatter(truth, predicted, s=12)
    low, high = float(min(truth.min(), predicted.min())), float(max(truth.max(), predicted.max()))
    ax.plot([low, high], [low, high], color="grey", lw=1)
    ax.set_xlabel(f"true {hidden_name}")
    ax.set_ylabel("probe prediction (out of fold)")
    ax.set_title(f"{task}: MLP probe of q, R$^2$ = {probe['r2']:.3f} ({probe['samples']} episodes){label}",
                 fontsize=9)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


# --------------------------------------------------------------------------- action distribution


def plot_action_distribution(episode: RolloutEpisode, path: Path, task: str, max_panels: int = 5,
                             label: str = "") -> None:
    """Mixture means over the scene (top-down x-y), size and colour by weight, one panel per attempt."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = min(max_panels, len(episode.successes))
    fig, axes = plt.subplots(1, panels, figsize=(3.6 * panels, 3.8), squeeze=False)
    for t, ax in enumerate(axes[0]):
        scene = episode.environment_state[t][0]
        weights = np.exp(episode.mixture_log_weights[t])
        means = episode.mixture_means[t]
        order = np.argsort(weights)
        ax.scatter(scene[:, 0], scene[:, 1], s=2, color="0.75")
        ax.scatter(means[order, 0], means[order, 1], c=weights[order], cmap="magma_r", s=4 + 400 * weights[order],
                   vmin=0.0, vmax=max(float(weights.max()), 1e-6))
        ax.scatter(*episode.expert_action[t][:2], marker="D", s=70, facecolor="none", edgecolor="green", lw=2,
                   label="expert")
        ax.scatter(*episode.executed_action[t][:2], marker="x", s=70, color="red", lw=2, label="executed")
        ax.set_title(f"attempt {t + 1}: {'success' if episode.successes[t] else 'failure'}")
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
    axes[0][0].set_ylabel("y (m)")
    axes[0][0].legend(loc="lower left", fontsize=7)
    fig.suptitle(f"{task}: action distribution per attempt (hidden value {episode.hidden_param:.3f}){label}",
                 y=1.0 + 0.06 * (1 + label.count("\n")))
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)


def mixture_summary(episode: RolloutEpisode, top: int = 4) -> list[dict[str, Any]]:
    """The heaviest components at each attempt (means and weights), for the JSON."""
    rows = []
    for t in range(len(episode.successes)):
        weights = np.exp(episode.mixture_log_weights[t])
        best = np.argsort(weights)[::-1][:top]
        rows.append({"attempt": t + 1, "success": episode.successes[t], "weights": weights[best].round(4).tolist(),
                     "means": episode.mixture_means[t][best].round(4).tolist(),
                     "expert_action": episode.expert_action[t].round(4).tolist()})
    return rows


# ------------------------------------------------------------------------------- door transfer


@dataclass
class DoorInstance:
    """A door, its closed-pose observation and expert action, the flow of each mode at given points, and the
    observation after three failed attempts (None if an attempt succeeded by chance)."""

    seed: int
    mode: int
    closed_observation: dict[str, np.ndarray]
    expert_action: np.ndarray
    history: list[dict[str, np.ndarray]] | None


def door_mode_hinges(env: Any, seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """(hinge axis, a point on it) in the world frame of the door of `seed` under every mode, closed."""
    from lerobot_scout.envs.ambiguous_door import MODES

    hinges = []
    for mode in range(len(MODES)):
        env.reset(seed=seed, options={"hidden_param": mode})
        rotation, origin = env.door_pose()
        hinges.append((rotation @ env.model.joint("hinge").axis, origin))
    return hinges


def mode_of_directions(hinges: list[tuple[np.ndarray, np.ndarray]], points: np.ndarray,
                       directions: np.ndarray) -> np.ndarray:
    """For each (point, direction), the mode whose opening flow at that point (the point's velocity per unit of
    opening about that mode's hinge) has the largest component along the direction: the mode this action opens
    fastest. Unit flows alone would tie: at a closed door, pushing moves every point along -x whichever side the
    hinge is on; only the lever arm (the distance to the hinge) tells the sides apart."""
    alignment = [(np.cross(axis, points - origin) * directions).sum(-1) for axis, origin in hinges]
    return np.argmax(np.stack(alignment), axis=0)


def collect_doors(num_doors: int, seed: int, num_points: int) -> list[DoorInstance]:
    """Doors of the analysis seeds, each with a history of `DOOR_FAILURES` informative failed attempts (the
    generator's `random_failure_action`, seeded per door)."""
    import gymnasium as gym

    from lerobot_scout.converters.generate import random_failure_action

    env = gym.make(f"{NAMESPACE}/{next(t for t in TASKS if 'Door' in t)}", num_points=num_points).unwrapped
    doors = []
    try:
        for door_seed in analysis_seeds(seed, num_doors):
            observation, info = env.reset(seed=door_seed)
            rng = np.random.default_rng([seed, door_seed])
            door = DoorInstance(door_seed, int(env.hidden_param), observation, env.expert_action(), [observation])
            for _ in range(DOOR_FAILURES):
                action = random_failure_action(rng, env.action_space.low, env.action_space.high, env.expert_action(),
                                               observation["environment_state"][0])
                observation, _, _, _, info = env.step(action)
                if info["is_success"]:
                    door.history = None
                    break
                door.history.append(observation)
            doors.append(door)
    finally:
        env.close()
    return doors


def _adapted_on(policy: Any, history: list[dict[str, np.ndarray]]) -> Any:
    """q after feeding `history` (the closed-pose observation, then one per failed attempt) to the policy."""
    import torch

    policy.reset()
    with torch.inference_mode():
        for observation in history:
            policy.select_action({"observation.environment_state": torch.as_tensor(observation["environment_state"])[None],
                                  "observation.state": torch.as_tensor(observation["agent_pos"])[None]})
    points = torch.as_tensor(history[-1]["environment_state"][0])[None]
    belief, _ = belief_and_mixture(policy, points)
    return belief


def door_transfer(policy: Any, num_doors: int, seed: int, max_pairs: int) -> dict[str, Any]:
    """NLL and top-100 mode accuracy on door B with q0, q adapted on B, and q adapted on another door A of B's mode."""
    import gymnasium as gym
    import torch

    doors = [d for d in collect_doors(num_doors, seed, policy.config.num_points) if d.history is not None]
    beliefs = {d.seed: _adapted_on(policy, d.history) for d in doors}
    q0 = policy.model.initial_beliefs(1).detach()
    pairs = [(a, b) for b in doors for a in doors if a.seed != b.seed and a.mode == b.mode][:max_pairs]
    env = gym.make(f"{NAMESPACE}/{next(t for t in TASKS if 'Door' in t)}", num_points=policy.config.num_points).unwrapped
    results: dict[str, list[tuple[float, float]]] = {"prior q0": [], "adapted on B": [], "adapted on A (same mode)": []}
    scene_cache: dict[int, Any] = {}
    hinge_cache: dict[int, list] = {}
    try:
        for door_a, door_b in pairs:
            if door_b.seed not in scene_cache:
                points = torch.as_tensor(door_b.closed_observation["environment_state"][0])[None]
                with torch.no_grad():
                    scene_cache[door_b.seed] = policy.model.encode_scene(points)
                hinge_cache[door_b.seed] = door_mode_hinges(env, door_b.seed)
            expert = torch.as_tensor(door_b.expert_action)[None]
            for name, belief in (("prior q0", q0), ("adapted on B", beliefs[door_b.seed]),
                                 ("adapted on A (same mode)", beliefs[door_a.seed])):
                with torch.no_grad():
                    mixture = policy.model.policy(belief, scene_cache[door_b.seed])
                nll = float(mixture.nll(expert))
                top = torch.argsort(mixture.log_weights[0], descending=True)[:TOP_COMPONENTS].numpy()
                means = mixture.means[0, top].numpy().astype(np.float64)
                predicted = mode_of_directions(hinge_cache[door_b.seed], means[:, :3], means[:, 3:])
                results[name].append((nll, float(np.mean(predicted == door_b.mode))))
    finally:
        env.close()
    summary = {name: {"nll": float(np.mean([r[0] for r in rows])) if rows else None,
                      "top_100_mode_accuracy": float(np.mean([r[1] for r in rows])) if rows else None}
               for name, rows in results.items()}
    return {"pairs": len(pairs), "doors": len(doors), "failures_per_history": DOOR_FAILURES,
            "inner_steps": policy.config.eval_inner_steps, "top_components": TOP_COMPONENTS, "beliefs": summary}


# ------------------------------------------------------------------------------------------- CLI


def analyze(checkpoint: str, task: str, out: Path, num_episodes: int, seed: int, batch_size: int,
            save_rollouts: int, door_pairs: int, device: str = "cpu", label: str = "") -> dict[str, Any]:
    """Run every analysis that applies to `task`; write PNGs, rollouts and `analysis.json` into `out`."""
    from lerobot_scout.benchmark.counting import count_attempts
    from lerobot_scout.envs.lerobot_config import ENV_CONFIGS
    from lerobot_scout.hub import load_checkpoint

    if task not in TASKS:
        raise AnalysisInputError(f"--task must be one of {sorted(TASKS)}, got {task!r}")
    policy, preprocessor, postprocessor = load_checkpoint(checkpoint, device=device)
    if policy.config.type != "scout":
        raise AnalysisInputError(f"{checkpoint} is a '{policy.config.type}' checkpoint; the belief analysis needs a "
                                 "'scout' one (the only type with a belief adapted by gradient steps)")
    env_type = TASKS[task][1]
    if ENV_CONFIGS[env_type].action_dim != policy.config.action_dim:
        raise AnalysisInputError(f"{checkpoint} acts in {policy.config.action_dim}-D, but {task} takes "
                                 f"{ENV_CONFIGS[env_type].action_dim}-D actions")
    out.mkdir(parents=True, exist_ok=True)
    import torch

    torch.manual_seed(seed)  # the policy samples its mixture with torch's global RNG (as lerobot-eval seeds it)
    episodes = rollout(policy, preprocessor, postprocessor, task, num_episodes, seed, batch_size)
    hidden_name = "mode index" if is_discrete(np.array([e.hidden_param for e in episodes])) else "hidden value"
    if "Bar" in task:
        hidden_name = "CoM offset from the bar middle (m)"
    attempts = [count_attempts(e.successes, MAX_ATTEMPTS)[0] for e in episodes]
    report: dict[str, Any] = {
        "checkpoint": str(checkpoint), "task": task, "episodes": len(episodes), "seed": seed,
        "num_points": policy.config.num_points, "eval_inner_steps": policy.config.eval_inner_steps,
        "mean_attempts_to_success": float(np.mean(attempts)),
        "success_within_limit": float(np.mean([e.first_success is not None for e in episodes])),
    }
    pca = pca_stages(episodes)
    label = f"\n{label}" if label else ""
    plot_pca(pca, out / "belief_pca.png", task, hidden_name, label)
    report["pca"] = {"explained_variance_ratio": pca["explained_variance_ratio"], "png": "belief_pca.png"}
    features, targets = probe_samples(episodes)
    if is_discrete(np.array([e.hidden_param for e in episodes])):
        report["probe"] = {"r2": None, "reason": "the hidden value is a mode index; the probe regresses a continuous one"}
    else:
        probe = probe_r2(features, targets, seed)
        if probe["r2"] is not None:
            plot_probe(probe, out / "probe.png", task, hidden_name, label)
            probe["png"] = "probe.png"
        report["probe"] = {k: v for k, v in probe.items() if k not in ("predictions", "targets")}
    shown = max(episodes, key=lambda e: min(len(e.successes), 5) + (e.first_success is not None))
    plot_action_distribution(shown, out / "action_distribution.png", task, label=label)
    report["action_distribution"] = {"seed": shown.seed, "hidden_param": shown.hidden_param,
                                     "attempts": mixture_summary(shown), "png": "action_distribution.png"}
    if save_rollouts:
        (out / "rollouts").mkdir(exist_ok=True)
        for i, episode in enumerate(episodes[:save_rollouts]):
            episode.save_npz(out / "rollouts" / f"episode_{i:03d}.npz", f"{NAMESPACE}/{task}")
    if "Door" in task:
        report["door_transfer"] = door_transfer(policy, num_episodes, seed, door_pairs)
    (out / "analysis.json").write_text(json.dumps(report, indent=2))
    return report


def main(argv: list[str] | None = None) -> None:
    """`scout-analyze`; user errors are one line on stderr and exit status 2."""
    parser = argparse.ArgumentParser(prog="scout-analyze", description="Belief analysis of a SCOUT checkpoint: PCA, "
                                     "MLP probe, action distribution per attempt, door transfer.")
    parser.add_argument("checkpoint", help="a pretrained_model folder or a Hub repo id")
    parser.add_argument("--task", required=True, help=f"one of {', '.join(sorted(TASKS))}")
    parser.add_argument("--out", type=Path, default=Path("outputs/analysis"), help="output folder")
    parser.add_argument("--episodes", type=int, default=200, help="rollout episodes (and doors for the transfer)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the analysis env seeds and the probe folds")
    parser.add_argument("--batch-size", type=int, default=10, help="envs stepped together")
    parser.add_argument("--save-rollouts", type=int, default=5, help="episodes saved for scout-viz --npz")
    parser.add_argument("--door-pairs", type=int, default=300, help="most (A, B) door pairs in the transfer")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--label", default="", help="a note added to every picture's title (e.g. the checkpoint)")
    args = parser.parse_args(argv)
    from lerobot_scout.hub import CheckpointError, resolve_checkpoint_folder

    try:
        if args.episodes < 1:
            raise AnalysisInputError(f"--episodes must be >= 1, got {args.episodes}")
        checkpoint = args.checkpoint
        if Path(checkpoint).exists():
            checkpoint = str(resolve_checkpoint_folder(checkpoint))
        elif checkpoint.count("/") != 1:
            raise AnalysisInputError(f"checkpoint {checkpoint} is neither a folder nor a Hub repo id USER/NAME")
        report = analyze(checkpoint, args.task, args.out, args.episodes, args.seed, args.batch_size,
                         args.save_rollouts, args.door_pairs, args.device, args.label)
    except (AnalysisInputError, CheckpointError) as error:
        print(f"scout-analyze: error: {error}", file=sys.stderr)
        raise SystemExit(2) from None
    probe = report["probe"].get("r2")
    print(f"{args.task}: {report['episodes']} episodes, mean attempts {report['mean_attempts_to_success']:.2f}, "
          f"probe R^2 {'n/a' if probe is None else f'{probe:.3f}'}; wrote {args.out / 'analysis.json'}")
    if "door_transfer" in report:
        for name, row in report["door_transfer"]["beliefs"].items():
            print(f"  door transfer, {name}: NLL {row['nll']}, top-100 mode accuracy {row['top_100_mode_accuracy']}")
