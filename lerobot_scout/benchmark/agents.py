"""The agents the harness evaluates, all behind `counting.Agent`: learned LeRobot checkpoints and three references.

- `PolicyAgent`: any LeRobot checkpoint, through LeRobot's public API only (`preprocess_observation`,
  `add_envs_task`, the checkpoint's pre/post processors from `make_pre_post_processors`, `select_action`, `reset`),
  as `lerobot-eval`'s rollout does it.
- `ExpertAgent`: the privileged `expert_action()` of each env. Must need exactly 1 attempt everywhere: it checks
  the harness (counting, seeding, success flags), not a method.
- `RandomAgent`: uniform over the action box, seeded per episode.
- `OracleAgent`: the physical-limit reference. It knows the prior over the hidden value and has the simulator, not
  the hidden value (see its docstring).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from scipy.spatial import cKDTree

from lerobot_scout.benchmark.priors import hidden_candidates
from lerobot_scout.envs import NAMESPACE

# The oracle of a state-keeping task (the door) holds one simulator per candidate mode for every parallel env, each
# with its own depth renderer (about 0.1 GB): 50 envs x 4 modes took over 20 GB and were OOM-killed. Its episodes
# do not depend on how many run side by side, so it runs at most this many.
STATEFUL_ORACLE_MAX_ENVS = 8


def _unwrapped_envs(env: gym.vector.VectorEnv) -> list[Any]:
    if not hasattr(env, "envs"):
        raise TypeError("the reference agents need a SyncVectorEnv (they read each env's simulator)")
    return [e.unwrapped for e in env.envs]


class ExpertAgent:
    """Privileged: every env's own `expert_action()` (knows the hidden value)."""

    def reset(self, env: gym.vector.VectorEnv, seeds: list[int], observation: dict, info: dict) -> None:
        self._envs = _unwrapped_envs(env)

    def act(self, observation: dict) -> np.ndarray:
        return np.stack([e.expert_action() for e in self._envs]).astype(np.float32)

    def observe(self, actions: np.ndarray, observation: dict, successes: np.ndarray, done: np.ndarray) -> None:
        pass


class RandomAgent:
    """Uniform over the action box; episode seeded by its env seed (plus `seed`), so reruns are identical."""

    def __init__(self, seed: int = 0) -> None:
        self.seed = int(seed)

    def reset(self, env: gym.vector.VectorEnv, seeds: list[int], observation: dict, info: dict) -> None:
        space = env.single_action_space
        self._low, self._high = np.asarray(space.low), np.asarray(space.high)
        self._rngs = [np.random.default_rng([self.seed, s]) for s in seeds]

    def act(self, observation: dict) -> np.ndarray:
        return np.stack([rng.uniform(self._low, self._high) for rng in self._rngs]).astype(np.float32)

    def observe(self, actions: np.ndarray, observation: dict, successes: np.ndarray, done: np.ndarray) -> None:
        pass


class PolicyAgent:
    """A LeRobot checkpoint driven exactly as `lerobot-eval`'s rollout drives it."""

    def __init__(self, policy: Any, preprocessor: Any, postprocessor: Any) -> None:
        self.policy, self.preprocessor, self.postprocessor = policy, preprocessor, postprocessor

    def reset(self, env: gym.vector.VectorEnv, seeds: list[int], observation: dict, info: dict) -> None:
        """A new batch of episodes; torch's global RNG (which a policy samples its mixture with) is seeded from
        the batch's env seeds, so the same seeds give the same actions in every run."""
        import torch

        self._env = env
        torch.manual_seed(int(np.random.SeedSequence([int(s) for s in seeds]).generate_state(1)[0]))
        self.policy.reset()

    def act(self, observation: dict) -> np.ndarray:
        import torch
        from lerobot.envs.utils import add_envs_task, preprocess_observation

        batch = add_envs_task(self._env, preprocess_observation(observation))
        batch = self.preprocessor(batch)
        with torch.inference_mode():
            action = self.policy.select_action(batch)
        return self.postprocessor(action).to("cpu").numpy()

    def observe(self, actions: np.ndarray, observation: dict, successes: np.ndarray, done: np.ndarray) -> None:
        pass


class CheckpointMismatch(ValueError):
    """A checkpoint of another policy type or point count than the cell needs."""


def checkpoint_summary(checkpoint: Path) -> dict[str, Any]:
    """Type and point count of a checkpoint's `config.json`, without loading any weights."""
    config_path = Path(checkpoint) / "config.json"
    if not config_path.is_file():
        raise CheckpointMismatch(f"{checkpoint} is not a LeRobot checkpoint (no config.json)")
    config = json.loads(config_path.read_text())
    return {"type": config.get("type"), "num_points": config.get("num_points")}


def check_checkpoint(checkpoint: Path, expected_type: str, num_points: int) -> None:
    """Refuse a checkpoint of another policy type or point count than the cell needs, naming both."""
    summary = checkpoint_summary(checkpoint)
    if summary["type"] != expected_type:
        raise CheckpointMismatch(f"checkpoint {checkpoint} is a '{summary['type']}' policy; this cell needs "
                         f"--policy.type={expected_type}")
    if summary["num_points"] is not None and int(summary["num_points"]) != int(num_points):
        raise CheckpointMismatch(f"checkpoint {checkpoint} takes environment_state of shape (2, {summary['num_points']}, 3); "
                         f"this cell's env gives (2, {num_points}, 3) (num_points={num_points})")


def load_policy_agent(checkpoint: Path, expected_type: str, num_points: int,
                      config_overrides: dict[str, Any] | None = None) -> PolicyAgent:
    """Load a checkpoint on CPU with its saved processors (after `check_checkpoint`); `config_overrides` sets
    config fields such as `eval_inner_steps`."""
    import lerobot_scout  # noqa: F401  (registers the plugin's policy types)
    from lerobot.configs.policies import PreTrainedConfig
    from lerobot.policies.factory import get_policy_class, make_pre_post_processors

    check_checkpoint(checkpoint, expected_type, num_points)
    config = PreTrainedConfig.from_pretrained(checkpoint)
    config.device = "cpu"
    for key, value in (config_overrides or {}).items():
        if not hasattr(config, key):
            raise ValueError(f"policy type {config.type!r} has no config field {key!r}")
        setattr(config, key, value)
    policy = get_policy_class(config.type).from_pretrained(checkpoint, config=config, strict=True)
    policy.eval()
    preprocessor, postprocessor = make_pre_post_processors(
        config, pretrained_path=str(checkpoint),
        preprocessor_overrides={"device_processor": {"device": "cpu"}},
    )
    return PolicyAgent(policy, preprocessor, postprocessor)


def chamfer_distance_m(a: np.ndarray, b: np.ndarray) -> float:
    """Symmetric mean nearest-neighbour distance between two point sets (any dimension, same units)."""
    return 0.5 * (float(cKDTree(b).query(a)[0].mean()) + float(cKDTree(a).query(b)[0].mean()))


class _OracleEpisode:
    """The posterior of one env's episode: candidates, log weights, and for state-keeping tasks one simulator per
    candidate that has replayed every action so far."""

    def __init__(self, seed: int, candidates: np.ndarray, log_weights: np.ndarray,
                 candidate_envs: list[Any] | None) -> None:
        self.seed, self.candidates, self.log_weights = seed, candidates, log_weights
        self.candidate_envs = candidate_envs
        self.done = False


class OracleAgent:
    """Physical-limit reference: a grid posterior over the hidden value, updated by re-simulation.

    It knows the prior (`priors.hidden_candidates`: the task's range, given the visible instance, as a grid of
    `grid_size` values, or its discrete modes) and has the simulator, but not the hidden value. For every
    candidate v it re-simulates from the episode's seed with `reset(seed, options={"hidden_param": v})` and the
    same actions, and scores the observed outcome cloud against the simulated one with the chamfer distance under
    a Gaussian noise model, `log p(o | v) = -0.5 (d / sigma)^2`; sigma is calibrated per episode as the median
    chamfer distance between the observed scene at reset and the re-simulated scenes (pure point-sampling and
    sensor noise, since the visible instance is the same), floored at `min_noise_m`. The scene comparison at reset
    is also the first likelihood term (a visible door handle rules out hinge sides). A simulated success flag that
    disagrees with the observed one costs `log(mismatch_probability)` (soft, so an off-grid true value never
    empties the posterior). For the door (the state persists between attempts) each candidate mode keeps its own
    simulator that has replayed the whole action sequence, so outcomes are compared from the same door state.

    It acts with the expert action of the posterior mode (ties broken towards the posterior mean): the expert
    action of the most likely instance is the action most likely to succeed when the success regions of
    neighbouring candidates overlap, and it needs one expert call instead of scoring every (action, candidate)
    pair, which would cost grid_size^2 simulations per attempt. Cost per attempt: one reset + one attempt
    simulation per live candidate (non-state tasks) or one attempt per candidate mode (door), plus one expert
    call; `seconds_per_attempt` measures it.
    """

    def __init__(self, task: str, num_points: int, grid_size: int = 33, min_noise_m: float = 1e-3,
                 mismatch_probability: float = 1e-3, prune_log_weight: float = -30.0) -> None:
        self.task, self.num_points, self.grid_size = task, int(num_points), int(grid_size)
        self.min_noise_m, self.prune_log_weight = float(min_noise_m), float(prune_log_weight)
        self.mismatch_log_probability = float(np.log(mismatch_probability))
        self._scratch = self._make_env()
        self._pools: dict[int, list[Any]] = {}
        self._episodes: list[_OracleEpisode] = []
        self.keeps_state = bool(self._scratch.keeps_state)
        # At most this many envs in parallel (None: any): the state-keeping pools grow with the envs.
        self.max_parallel_envs = STATEFUL_ORACLE_MAX_ENVS if self.keeps_state else None
        self.simulated_attempts = 0
        self.seconds = 0.0
        self.attempts = 0

    @property
    def seconds_per_attempt(self) -> float:
        return self.seconds / max(1, self.attempts)

    def _make_env(self) -> Any:
        return gym.make(f"{NAMESPACE}/{self.task}", num_points=self.num_points).unwrapped

    def _candidate_reset(self, env: Any, seed: int, value: float) -> dict:
        observation, _ = env.reset(seed=int(seed), options={"hidden_param": float(value)})
        return observation

    def reset(self, env: gym.vector.VectorEnv, seeds: list[int], observation: dict, info: dict) -> None:
        start = time.perf_counter()
        envs = _unwrapped_envs(env)
        self._episodes = []
        self._previous_scene = np.array(observation["environment_state"][:, 0])
        for i, (real_env, seed) in enumerate(zip(envs, seeds)):
            candidates = hidden_candidates(real_env, self.grid_size)
            observed_scene = observation["environment_state"][i, 0]
            distances = []
            candidate_envs = None
            if self.keeps_state:  # one simulator per candidate mode, kept per env slot across batches
                pool = self._pools.setdefault(i, [])
                pool.extend(self._make_env() for _ in range(len(candidates) - len(pool)))
                candidate_envs = pool[:len(candidates)]
            for k, value in enumerate(candidates):
                sim_env = candidate_envs[k] if self.keeps_state else self._scratch
                simulated = self._candidate_reset(sim_env, seed, value)
                distances.append(chamfer_distance_m(observed_scene, simulated["environment_state"][0]))
            distances = np.array(distances)
            episode = _OracleEpisode(seed, candidates, np.zeros(len(candidates)), candidate_envs)
            episode.noise_m = max(self.min_noise_m, float(np.median(distances)))
            episode.log_weights = -0.5 * (distances / episode.noise_m) ** 2
            self._episodes.append(episode)
        self.seconds += time.perf_counter() - start

    def posterior(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """(candidates, normalised probabilities) of env `index`'s current episode."""
        episode = self._episodes[index]
        weights = np.exp(episode.log_weights - episode.log_weights.max())
        return episode.candidates, weights / weights.sum()

    def _mode_index(self, index: int) -> int:
        candidates, probabilities = self.posterior(index)
        best = np.flatnonzero(probabilities >= probabilities.max() * (1 - 1e-9))
        mean = float((candidates * probabilities).sum())
        return int(best[np.argmin(np.abs(candidates[best] - mean))])

    def act(self, observation: dict) -> np.ndarray:
        start = time.perf_counter()
        actions = []
        for i, episode in enumerate(self._episodes):
            k = self._mode_index(i)
            if self.keeps_state:
                sim_env = episode.candidate_envs[k]
            else:
                sim_env = self._scratch
                self._candidate_reset(sim_env, episode.seed, episode.candidates[k])
            actions.append(sim_env.expert_action())
        self.seconds += time.perf_counter() - start
        return np.stack(actions).astype(np.float32)

    def observe(self, actions: np.ndarray, observation: dict, successes: np.ndarray, done: np.ndarray) -> None:
        start = time.perf_counter()
        for i, episode in enumerate(self._episodes):
            if episode.done:
                continue
            self.attempts += 1
            if done[i]:  # the episode is over; the observation is already the next episode's
                episode.done = True
                continue
            observed = observation["environment_state"][i]
            observed_outcome = self._outcome_set(self._previous_scene[i], observed[1])
            for k, value in enumerate(episode.candidates):
                if episode.log_weights[k] - episode.log_weights.max() < self.prune_log_weight and not self.keeps_state:
                    continue  # negligible: not worth a simulation (door modes are always replayed: state)
                if self.keeps_state:
                    sim_env = episode.candidate_envs[k]
                    before = sim_env.scene_cloud.points.copy()
                else:
                    sim_env = self._scratch
                    before = self._candidate_reset(sim_env, episode.seed, value)["environment_state"][0]
                simulated, _, _, _, sim_info = sim_env.step(actions[i])
                self.simulated_attempts += 1
                distance = chamfer_distance_m(observed_outcome, self._outcome_set(before, simulated["environment_state"][1]))
                episode.log_weights[k] += -0.5 * (distance / episode.noise_m) ** 2
                if bool(sim_info["is_success"]) != bool(successes[i]):
                    episode.log_weights[k] += self.mismatch_log_probability
            self._previous_scene[i] = observed[0]
        self.seconds += time.perf_counter() - start

    def _outcome_set(self, scene_before: np.ndarray, outcome: np.ndarray) -> np.ndarray:
        """The point set compared between real and simulated outcomes: the outcome cloud itself, or for a
        state-keeping task (whose outcome is a per-point flow of the previous scene) the 6-D (point, flow) pairs."""
        if self.keeps_state:
            return np.concatenate([scene_before, outcome], axis=1)
        return outcome

    def close(self) -> None:
        self._scratch.close()
        for pool in self._pools.values():
            for env in pool:
                env.close()
