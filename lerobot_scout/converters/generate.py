"""Meta-training data from the SCOUT MuJoCo tasks: histories of random failures and expert attempts.

Every episode is one task instance (one hidden value) and `attempts_per_episode` frames. At each frame the
generator records the observation, labels it with the privileged `expert_action()` for the current scene
(the training target, docs/interaction_contract.md), then executes the expert action (probability
`expert_fraction`), a near miss (probability `near_miss_fraction` of the rest: the expert's position moved by
`NEAR_MISS_STD_M` Gaussian noise, see `near_miss_action`) or an informative failure (mostly a random point on the
observed object, else uniform in the action space, at least `MIN_FAILURE_DISTANCE_M` from the expert; see
`random_failure_action`), so histories contain the mispredicted attempts the policy must learn to adapt from
(paper, "Offline Data Generation"), including the 2-5 cm misses that decide an episode's last attempts at test
time. The first frame always executes an informative failure.

An episode ends at its first success after the first frame (`stop_at_success`, the default), as a test-time
episode does: every training history then holds failures only, as at test time (with fixed-length episodes
about 60 % of training queries had a success in their history). Episodes are therefore 2 to
`attempts_per_episode` frames long. `stop_at_success=False` keeps every frame (fixed length).

Reproducible: episode i draws its env seed and its action choices from `SeedSequence(seed, spawn_key=(i,))`,
so the dataset is identical for any worker count. Episodes are simulated in worker processes and written in
episode order through `write_dataset`, which builds the dataset aside and moves it to `root` only once it is
complete: an error, a Ctrl-C, a SIGTERM or a dead worker (`BrokenProcessPool`) leaves nothing at `root`; workers
die with a SIGKILLed parent, whose staging folder the next run to the same root removes (docs/hardening.md).

Usage: scout-generate --task PickBar-v1 --root DIR --episodes 200 --attempts 10 --expert-fraction 0.3 \
           --seed 0 --num-points 1200 --workers 2
"""

from __future__ import annotations

import ctypes
import itertools
import json
import math
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering, also inherited by the worker processes

import gymnasium as gym
import numpy as np

from lerobot_scout.converters.cli import OneLineArgumentParser, run_cli
from lerobot_scout.converters.lerobot_writer import DEFAULT_FPS, check_new_root, write_dataset
from lerobot_scout.converters.rollout_format import MAX_ATTEMPTS, MAX_POINTS, Episode, InputError
from lerobot_scout.envs import NAMESPACE, TASKS, segment_tasks, task_outcome_type
from lerobot_scout.hub import check_hub_dataset_id, push_dataset

# A random attempt whose position is closer than this to the expert's is redrawn: it would often succeed by
# chance and tell the model little about the hidden value (HAVE avoids +-0.1 of the CoM for the same reason).
MIN_FAILURE_DISTANCE_M = 0.05
# A near miss: the expert's position plus this Gaussian noise per axis (a policy's late attempts in an episode
# land a few centimetres off; Pick Bar's success window is about +-1.8 cm).
NEAR_MISS_STD_M = 0.03
ON_OBJECT_FRACTION = 0.75
ON_OBJECT_JITTER_M = 0.01
DEFAULT_EXPERT_FRACTION = 0.1
DEFAULT_NEAR_MISS_FRACTION = 0.3
_MAX_REJECTIONS = 10_000
DEFAULT_SEGMENT_COUNT = 5  # the paper's OOD split cuts each hidden range into R1..R5
# Fault injection for the tests: a worker process dies (os._exit) when it reaches this episode index.
FAULT_EPISODE_ENV = "SCOUT_GENERATE_FAULT_EPISODE"
# Episodes per task sent to a worker: a chunk is ~1 s of work at 10 attempts per episode, so load stays balanced and
# an interrupted run has little to throw away, while the process round trip (~1 ms) stays negligible.
_MAX_CHUNK_EPISODES = 2

_env_cache: dict[tuple, gym.Env] = {}  # one env per process and configuration, reused across episodes


def _get_env(task: str, num_points: int, point_noise_std_m: float | None) -> gym.Env:
    """The unwrapped env (no TimeLimit: an episode may record more than 20 attempts)."""
    key = (task, num_points, point_noise_std_m)
    if key not in _env_cache:
        noise = {} if point_noise_std_m is None else {"point_noise_std_m": point_noise_std_m}  # None: the task's default
        env = gym.make(f"{NAMESPACE}/{task}", num_points=num_points, **noise)
        _env_cache[key] = env.unwrapped
    return _env_cache[key]


def random_failure_action(rng: np.random.Generator, low: np.ndarray, high: np.ndarray, expert: np.ndarray,
                          scene_points: np.ndarray) -> np.ndarray:
    """A failed attempt that still tells something: with probability `ON_OBJECT_FRACTION` its position is a
    random point of the observed object (plus `ON_OBJECT_JITTER_M` noise), otherwise uniform in [low, high];
    redrawn while its position part (first 3 dims) is near the expert's. Uniform actions alone mostly miss a
    bar entirely, an outcome that says nothing about the hidden value, and a policy's own mistakes touch it."""
    for _ in range(_MAX_REJECTIONS):
        action = rng.uniform(low, high)
        if rng.random() < ON_OBJECT_FRACTION:
            point = scene_points[rng.integers(len(scene_points))]
            action[:3] = point + rng.normal(0.0, ON_OBJECT_JITTER_M, size=3)
        action = np.clip(action, low, high).astype(np.float32)
        if np.linalg.norm(action[:3] - expert[:3]) >= MIN_FAILURE_DISTANCE_M:
            return action
    raise RuntimeError(f"no action at least {MIN_FAILURE_DISTANCE_M} m from the expert in {_MAX_REJECTIONS} draws")


def near_miss_action(rng: np.random.Generator, low: np.ndarray, high: np.ndarray, expert: np.ndarray) -> np.ndarray:
    """The expert action with `NEAR_MISS_STD_M` Gaussian noise on its position (its direction kept), clipped to
    the action box. It may succeed; the episode then ends there (`stop_at_success`)."""
    action = expert.astype(np.float64).copy()
    action[:3] += rng.normal(0.0, NEAR_MISS_STD_M, size=3)
    return np.clip(action, low, high).astype(np.float32)


def generate_episode(index: int, task: str, seed: int, attempts: int, expert_fraction: float, num_points: int,
                     point_noise_std_m: float | None, near_miss_fraction: float = DEFAULT_NEAR_MISS_FRACTION,
                     stop_at_success: bool = True, hidden_segments: tuple[int, ...] | None = None,
                     segment_count: int = DEFAULT_SEGMENT_COUNT, continue_fraction: float = 0.0) -> Episode:
    """Episode `index` of the dataset seeded by `seed` (depends on nothing else, e.g. not on the worker).
    `hidden_segments`: draw the hidden value from one of these segments (1-based, of `segment_count`) of the
    prior, picked uniformly per episode from a third seed stream (the OOD split; the env and action streams, and
    so every dataset made without segments, are unchanged). `continue_fraction`: once the expert has been executed
    in the episode, each later attempt is the expert again with this probability (else drawn as usual): a task
    that keeps its state (the door) then shows the steps after the mode is found, as a test-time episode does."""
    _, action_sequence, segment_sequence = np.random.SeedSequence(seed, spawn_key=(index,)).spawn(3)
    rng = np.random.default_rng(action_sequence)
    env = _get_env(task, num_points, point_noise_std_m)
    options = None
    if hidden_segments:
        segment = int(np.random.default_rng(segment_sequence).choice(hidden_segments))
        options = {"hidden_param_segment": (segment, segment_count)}
    observation, info = env.reset(seed=episode_env_seed(seed, index), options=options)
    action_dim = env.action_space.shape[0]
    environment_state = np.empty((attempts, 2, num_points, 3), np.float32)
    state = np.empty((attempts, action_dim + 1), np.float32)
    action = np.empty((attempts, action_dim), np.float32)
    reward = np.empty(attempts, np.float32)
    success = np.empty(attempts, bool)
    hidden_param = np.empty(attempts, np.float32)
    low, high = env.action_space.low, env.action_space.high
    length = attempts
    expert_executed = False
    for t in range(attempts):
        environment_state[t] = observation["environment_state"]
        state[t] = observation["agent_pos"]
        action[t] = env.expert_action()
        use_expert, use_near_miss = rng.random() < expert_fraction, rng.random() < near_miss_fraction
        if continue_fraction > 0.0 and expert_executed:  # a draw only then: other datasets keep their stream
            use_expert = use_expert or rng.random() < continue_fraction
        if t > 0 and use_expert:
            executed = action[t]
            expert_executed = True
        elif t > 0 and use_near_miss:
            executed = near_miss_action(rng, low, high, action[t])
        else:
            executed = random_failure_action(rng, low, high, action[t], observation["environment_state"][0])
        observation, reward[t], _, _, info = env.step(executed)
        success[t] = info["is_success"]
        hidden_param[t] = info["privileged"]["hidden_param"]  # this step's episode (no autoreset here)
        if stop_at_success and t > 0 and success[t]:
            length = t + 1
            break
    return Episode(environment_state=environment_state[:length], state=state[:length], action=action[:length],
                   reward=reward[:length], success=success[:length], hidden_param=hidden_param[:length],
                   task=f"{NAMESPACE}/{task}")


def episode_env_seed(seed: int, index: int) -> int:
    """The env seed of episode `index` of a dataset seeded by `seed` (the harness's `training_env_seeds` mirrors
    it, so evaluation seeds avoid every training episode, scripted or on-policy)."""
    return int(np.random.SeedSequence(seed, spawn_key=(index,)).spawn(1)[0].generate_state(1)[0])


def on_policy_episodes(task: str, checkpoint: Path, seed: int, first_index: int, count: int, attempts: int,
                       num_points: int, batch_size: int = 25) -> Iterator[Episode]:
    """DAgger-style episodes (issue 13): a trained policy (`checkpoint`, a `pretrained_model` folder) acts as at
    test time and every attempt is labelled with the expert action for the scene it was made in, so the histories
    hold the policy's own failures (e.g. the same miss repeated), which scripted failures never show. Episode j
    uses the env seed of dataset episode `first_index + j` and ends at its first success or after `attempts`;
    one that succeeds at once has no history to learn from and is left out. The task's LeRobot env runs through
    LeRobot's vector env and the benchmark's exact-counting loop, `batch_size` episodes at a time."""
    import torch
    from lerobot.envs.factory import make_env

    from lerobot_scout.analysis import RecordingAgent
    from lerobot_scout.benchmark.agents import load_policy_agent
    from lerobot_scout.benchmark.counting import rollout_attempts
    from lerobot_scout.envs.base import attempt_reward
    from lerobot_scout.envs.lerobot_config import ENV_CONFIGS

    torch.manual_seed(seed)
    loaded = load_policy_agent(Path(checkpoint), _checkpoint_type(checkpoint), num_points)
    env_type = TASKS[task][1]
    env = make_env(ENV_CONFIGS[env_type](num_points=num_points), n_envs=max(1, min(batch_size, count)),
                   use_async_envs=False)[env_type][0]
    try:
        for start in range(0, count, env.num_envs):
            seeds = [episode_env_seed(seed, first_index + j) for j in range(start, min(count, start + env.num_envs))]
            agent = RecordingAgent(loaded.policy, loaded.preprocessor, loaded.postprocessor)
            rollout_attempts(env, agent, seeds)
            for record in agent.episodes[:len(seeds)]:
                first = record.first_success
                length = min(attempts, len(record.successes) if first is None else first + 1)
                if length < 2:
                    continue
                yield Episode(environment_state=np.stack(record.environment_state[:length]).astype(np.float32),
                              state=np.stack(record.state[:length]).astype(np.float32),
                              action=np.stack(record.expert_action[:length]).astype(np.float32),
                              reward=np.array([attempt_reward(x) for x in record.successes[:length]], np.float32),
                              success=np.array(record.successes[:length], bool),
                              hidden_param=np.full(length, record.hidden_param, np.float32),
                              task=f"{NAMESPACE}/{task}")
    finally:
        env.close()


def _checkpoint_type(checkpoint: Path) -> str:
    from lerobot_scout.benchmark.agents import checkpoint_summary

    kind = checkpoint_summary(Path(checkpoint))["type"]
    if not str(kind).startswith("scout"):
        raise InputError(f"policy checkpoint {checkpoint}: expected a policy of this plugin (type scout*), got {kind!r}")
    return kind


_PR_SET_PDEATHSIG = 1  # linux/prctl.h
_PARENT_POLL_S = 1.0


def _exit_with_parent(parent_pid: int) -> None:
    """Make this worker die with the parent, even when the parent is SIGKILLed (OOM killer, `kill -9`) and
    cannot stop it: Linux delivers SIGKILL on the parent's death (prctl PR_SET_PDEATHSIG); elsewhere a daemon
    thread polls the parent pid. The check after prctl covers a parent that died before it."""
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG) failed")
    else:
        def watch() -> None:
            while os.getppid() == parent_pid:
                time.sleep(_PARENT_POLL_S)
            os._exit(1)

        threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()
    if os.getppid() != parent_pid:
        os._exit(1)


def _init_worker(parent_pid: int) -> None:
    """Ctrl-C and a SIGTERM to the process group reach the workers too; only the parent handles them (it
    kills the workers and cleans up), and a worker never outlives its parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    _exit_with_parent(parent_pid)


def _generate_chunk(indices: range, args: tuple) -> list[Episode]:
    """Worker entry point: a run of consecutive episodes (`args`: `generate_episode`'s after the index)."""
    fault_episode = os.environ.get(FAULT_EPISODE_ENV)
    episodes = []
    for index in indices:
        if fault_episode is not None and index == int(fault_episode):
            os._exit(1)
        episodes.append(generate_episode(index, *args))
    return episodes


def _terminate_workers(executor: ProcessPoolExecutor) -> None:
    """Stop the worker processes now, with SIGKILL (they ignore SIGTERM and hold nothing that needs cleaning up;
    `ProcessPoolExecutor.kill_workers` exists from Python 3.14 only; this package pins 3.11, whose executor
    keeps its processes in `_processes`)."""
    if hasattr(executor, "kill_workers"):
        executor.kill_workers()
        return
    for process in list((executor._processes or {}).values()):
        process.kill()


def _episodes_in_order(executor: ProcessPoolExecutor, chunks: list[range], args: tuple,
                       max_in_flight: int) -> Iterator[Episode]:
    """Submit chunks a few at a time (bounded memory) and yield their episodes in order; a failed or dead
    worker raises here (`BrokenProcessPool` for a killed process)."""
    pending: deque[Future] = deque()
    chunk_iter = iter(chunks)
    for chunk in itertools.islice(chunk_iter, max_in_flight):
        pending.append(executor.submit(_generate_chunk, chunk, args))
    while pending:
        episodes = pending.popleft().result()
        next_chunk = next(chunk_iter, None)
        if next_chunk is not None:
            pending.append(executor.submit(_generate_chunk, next_chunk, args))
        yield from episodes


def _check_int(name: str, value: object, low: int, high: int | None = None, why: str = "") -> None:
    """`value` must be an int (not a bool) in [low, high]; the error names `name`."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low or (
            high is not None and value > high):
        bounds = f"from {low} to {high}" if high is not None else f">= {low}"
        reason = f" ({why})" if why else ""
        raise InputError(f"{name} must be an integer {bounds}{reason}, got {value!r}")


def check_hidden_segments(task: str, segments: tuple[int, ...], count: int) -> tuple[int, ...]:
    """The OOD segments of a generation, checked: the task must draw its hidden value by segment, and each
    segment must be one of 1..count."""
    _check_int("segment_count", count, 1)
    if task not in segment_tasks():
        raise InputError(f"hidden_segments: task {task} draws no hidden value by segment; tasks that do: "
                         f"{', '.join(segment_tasks())}")
    segments = tuple(segments)
    for segment in segments:
        _check_int("hidden_segments", segment, 1, count, f"segments are numbered R1..R{count}")
    return tuple(sorted(set(segments)))


def generate_dataset(task: str, root: Path, num_episodes: int, attempts_per_episode: int = 10,
                     expert_fraction: float = DEFAULT_EXPERT_FRACTION, seed: int = 0, num_points: int = 1200,
                     workers: int | None = None, repo_id: str | None = None, point_noise_std_m: float | None = None,
                     progress: bool = True, near_miss_fraction: float = DEFAULT_NEAR_MISS_FRACTION,
                     stop_at_success: bool = True, hidden_segments: tuple[int, ...] | None = None,
                     segment_count: int = DEFAULT_SEGMENT_COUNT, continue_fraction: float = 0.0,
                     policy_checkpoint: Path | None = None, policy_episodes: int = 0) -> Path:
    """Simulate `num_episodes` episodes of `task` (a `TASKS` key such as "PickBar-v1") and write them as a
    LeRobotDataset at `root` (which must not exist); returns `root`. `workers=1` runs in this process.
    `attempts_per_episode` is the longest episode (with `stop_at_success`, episodes end at their first success).
    `hidden_segments` (e.g. (1, 3, 5) of `segment_count` 5): hidden values only from those segments of the prior
    (the OOD split; tasks with `supports_hidden_segments`), recorded as `meta/info.json["scout_hidden_segments"]`.
    `continue_fraction`: see `generate_episode`. `policy_checkpoint` and `policy_episodes`: after the scripted
    episodes, up to `policy_episodes` on-policy ones (`on_policy_episodes`, a DAgger round), recorded as
    `meta/info.json["scout_on_policy"]` (checkpoint hash, episodes asked)."""
    if task not in TASKS:
        raise InputError(f"unknown task {task!r}; choose one of {sorted(TASKS)}")
    _check_int("num_episodes", num_episodes, 1)
    _check_int("attempts_per_episode", attempts_per_episode, 2, MAX_ATTEMPTS,
               "an attempt history needs two frames")
    _check_int("num_points", num_points, 1, MAX_POINTS)
    _check_int("seed", seed, 0)
    for name, value in (("expert_fraction", expert_fraction), ("near_miss_fraction", near_miss_fraction),
                        ("continue_fraction", continue_fraction)):
        if not 0.0 <= value <= 1.0:  # also refuses NaN
            raise InputError(f"{name} must be a probability in [0, 1], got {value}")
    if point_noise_std_m is not None and not 0.0 <= point_noise_std_m < math.inf:
        raise InputError(f"point_noise_std_m must be a finite standard deviation >= 0 (metres), "
                         f"got {point_noise_std_m}")
    extra_info = {}
    if hidden_segments:
        hidden_segments = check_hidden_segments(task, hidden_segments, segment_count)
        extra_info["scout_hidden_segments"] = {"segments": list(hidden_segments), "count": segment_count}
    _check_int("policy_episodes", policy_episodes, 0)
    if policy_episodes and policy_checkpoint is None:
        raise InputError("policy_episodes > 0 needs policy_checkpoint (the pretrained_model folder that acts)")
    if policy_checkpoint is not None:
        from lerobot_scout.benchmark.harness import file_sha256

        if not (Path(policy_checkpoint) / "model.safetensors").is_file():
            raise InputError(f"policy_checkpoint {policy_checkpoint}: expected a pretrained_model folder with "
                             "model.safetensors")
        _checkpoint_type(policy_checkpoint)
        extra_info["scout_on_policy"] = {"checkpoint_sha256": file_sha256(Path(policy_checkpoint) / "model.safetensors"),
                                         "episodes_asked": policy_episodes, "first_index": num_episodes}
    root = check_new_root(root)
    workers = (os.cpu_count() or 1) if workers is None else workers
    _check_int("workers", workers, 1)
    repo_id = repo_id or f"local/{TASKS[task][1]}"  # the LeRobot env type, as the main job and the benchmark use
    args = (task, seed, attempts_per_episode, expert_fraction, num_points, point_noise_std_m, near_miss_fraction,
            stop_at_success, hidden_segments or None, segment_count, continue_fraction)

    def write(episodes: Iterator[Episode]) -> Path:
        if policy_episodes:  # after the scripted ones, as episodes num_episodes.. of the same seed
            episodes = itertools.chain(episodes, on_policy_episodes(task, policy_checkpoint, seed, num_episodes,
                                                                    policy_episodes, attempts_per_episode, num_points))
        first = next(episodes)  # the dataset's features need A, which the first episode tells
        return write_dataset(itertools.chain([first], episodes), root, repo_id, num_points, first.action.shape[1],
                             fps=DEFAULT_FPS, total=num_episodes + policy_episodes, progress=progress,
                             env_id=f"{NAMESPACE}/{task}", outcome_type=task_outcome_type(task), extra_info=extra_info)

    if workers == 1:
        return write(generate_episode(index, *args) for index in range(num_episodes))
    chunk_size = max(1, min(_MAX_CHUNK_EPISODES, math.ceil(num_episodes / workers)))
    chunks = [range(start, min(start + chunk_size, num_episodes)) for start in range(0, num_episodes, chunk_size)]
    # spawn: the parent may hold OpenGL contexts and library threads that a forked child must not inherit.
    executor = ProcessPoolExecutor(max_workers=min(workers, len(chunks)),
                                   mp_context=multiprocessing.get_context("spawn"), initializer=_init_worker,
                                   initargs=(os.getpid(),))
    episodes = _episodes_in_order(executor, chunks, args, max_in_flight=2 * workers)
    try:
        return write(episodes)
    except BaseException:
        _terminate_workers(executor)  # their chunks are no longer wanted: do not wait for them
        raise
    finally:
        episodes.close()
        executor.shutdown(wait=True, cancel_futures=True)


def _parse_segments(text: str | None) -> tuple[int, ...] | None:
    if text is None:
        return None
    try:
        return tuple(int(part) for part in text.split(","))
    except ValueError:
        raise InputError(f"--hidden-segments expects comma-separated segment numbers such as 1,3,5, got {text!r}") from None


def main() -> None:
    parser = OneLineArgumentParser(prog="scout-generate",
                                   description="Generate a SCOUT meta-training LeRobotDataset from a MuJoCo task.")
    parser.add_argument("--task", required=True, choices=sorted(TASKS), help="gym id suffix, e.g. PickBar-v1")
    parser.add_argument("--root", required=True, type=Path, help="output dataset folder (must not exist)")
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--attempts", type=int, default=10,
                        help="frames (attempts) per episode, at most (episodes end at their first success)")
    parser.add_argument("--expert-fraction", type=float, default=DEFAULT_EXPERT_FRACTION,
                        help="probability an attempt after the first is the expert's")
    parser.add_argument("--near-miss-fraction", type=float, default=DEFAULT_NEAR_MISS_FRACTION,
                        help=f"probability a non-expert attempt after the first is a near miss (expert + "
                             f"{NEAR_MISS_STD_M} m noise)")
    parser.add_argument("--continue-fraction", type=float, default=0.0,
                        help="probability that an attempt after the episode's first expert attempt is the expert "
                             "again (tasks that keep their state, e.g. the door: the steps after the mode is found)")
    parser.add_argument("--policy", type=Path, default=None, metavar="PRETRAINED_MODEL",
                        help="DAgger round: a trained checkpoint that acts in --policy-episodes extra episodes, "
                             "every attempt labelled with the expert")
    parser.add_argument("--policy-episodes", type=int, default=0)
    parser.add_argument("--keep-frames-after-success", action="store_true",
                        help="fixed-length episodes: keep attempting after a success (default: an episode ends "
                             "at its first success, as at test time)")
    parser.add_argument("--hidden-segments", default=None, metavar="I,J,...",
                        help="OOD split: hidden values only from these segments (1-based) of the prior cut into "
                             "--segment-count equal ones, e.g. 1,3,5 (Pick Bar, Push Bar, Slide Brick)")
    parser.add_argument("--segment-count", type=int, default=DEFAULT_SEGMENT_COUNT)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--num-points", type=int, default=1200)
    parser.add_argument("--point-noise-std-m", type=float, default=None,
                        help="Gaussian noise on the observed points (default: the task's own, 0.002 for Pick Bar, else 0)")
    parser.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    parser.add_argument("--repo-id", default=None, help="dataset repo id (default: local/ + the task's LeRobot env type, "
                        "e.g. local/scout_pick_bar for PickBar-v1)")
    parser.add_argument("--push-to-hub", action="store_true",
                        help="upload the dataset as --repo-id (USER/NAME) with a card that documents the contract")
    args = parser.parse_args()
    if args.push_to_hub:  # checked before the (long) generation
        try:
            check_hub_dataset_id(args.repo_id)
        except ValueError as error:
            parser.exit(2, f"scout-generate: error: {error}\n")

    def body() -> None:
        root = generate_dataset(args.task, args.root, args.episodes, args.attempts, args.expert_fraction,
                                args.seed, args.num_points, args.workers, args.repo_id, args.point_noise_std_m,
                                near_miss_fraction=args.near_miss_fraction,
                                stop_at_success=not args.keep_frames_after_success,
                                hidden_segments=_parse_segments(args.hidden_segments),
                                segment_count=args.segment_count, continue_fraction=args.continue_fraction,
                                policy_checkpoint=args.policy, policy_episodes=args.policy_episodes)
        written = json.loads((root / "meta" / "info.json").read_text())["total_episodes"]
        print(f"wrote {written} episodes of at most {args.attempts} attempts to {root}")
        if args.push_to_hub:
            push_dataset(root, args.repo_id)
            print(f"pushed {root} to https://huggingface.co/datasets/{args.repo_id}")

    run_cli("scout-generate", body)


if __name__ == "__main__":
    main()
