"""Cells of the benchmark (task x method): settings, seeds, datasets, training, evaluation, resumable cell files.

Layout of a benchmark folder `DIR`:

    DIR/benchmark.json                    the protocol (sizes, seeds, OOD flag): a rerun with other ones is refused
    DIR/datasets/<task>/                  one LeRobotDataset per task, written by `scout-generate` (reused)
    DIR/train/<task>/<method>/            `lerobot-train --output_dir` of a learned method; TRAINED.json once done
    DIR/train/<task>/<method>.log         its log
    DIR/cells/<task>/<method>.json        a finished (or failed) cell: per-episode seeds, attempts, successes
    DIR/report.md, report.csv, results.json, *.png   regenerated from the cells (see report.py)

A cell file is written atomically once the cell is over, so an interrupt loses at most the running cell; a rerun
skips every cell whose file says "done" and retries failed ones.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lerobot_scout.benchmark.agents import CheckpointMismatch, check_checkpoint
from lerobot_scout.benchmark.counting import count_episodes, rollout_attempts
from lerobot_scout.converters.generate import DEFAULT_EXPERT_FRACTION, DEFAULT_NEAR_MISS_FRACTION, episode_env_seed
from lerobot_scout.envs import MAX_ATTEMPTS, TASKS, segment_tasks

# Method name -> registered LeRobot policy type (None: a reference agent, not learned).
METHODS: dict[str, str | None] = {
    "scout": "scout",
    "raw_gmm": "scout_raw_gmm",
    "history_gmm": "scout_history_gmm",
    "pearl": "scout_pearl",
    "expert": None,
    "random": None,
    "oracle": None,
}
DOOR_ENV_TYPE = "scout_ambiguous_door"
DOOR_ADAPTATION_STEPS = (1, 5)  # SCOUT on the door is evaluated with both (the paper's Table 2)
TRAINED_MARKER = "TRAINED.json"
CELL_FORMAT = 1
# Separates the evaluation seed stream from anything else drawn from the benchmark seed.
_EVALUATION_STREAM = 0x5C0E7
_VALIDATION_STREAM = 0x5C0E8
# The OOD split (paper, "Generalization to OOD Dynamics"): each hidden range cut into R1..R5, training data from
# R1/R3/R5 only, evaluation on all five (R2/R4 held out).
OOD_SEGMENT_COUNT = 5
OOD_TRAINING_SEGMENTS = (1, 3, 5)


class BenchmarkError(ValueError):
    """A user error (bad name, mismatched folder, wrong checkpoint): the CLI prints it on one line, exit 2."""


@dataclass(frozen=True)
class Sizes:
    """Everything that decides a cell's numbers; stored in DIR/benchmark.json."""

    dataset_episodes: int = 600
    attempts_per_episode: int = 10
    expert_fraction: float = DEFAULT_EXPERT_FRACTION
    near_miss_fraction: float = DEFAULT_NEAR_MISS_FRACTION
    num_points: int = 256
    train_steps: int = 1000
    batch_size: int = 16
    history_length: int = 9  # every attempt before the query (episodes are at most 10 attempts long)
    eval_episodes: int = 400
    eval_batch_size: int = 50
    oracle_grid_size: int = 33
    seed: int = 0


FULL = Sizes()
QUICK = Sizes(dataset_episodes=200, train_steps=200, eval_episodes=100, eval_batch_size=50, oracle_grid_size=17)


def canonical_task(name: str) -> str:
    """A `TASKS` key from a task name with or without its version suffix (`PickBar` -> `PickBar-v1` if that is
    the registered version); unknown names list the valid ones."""
    if name in TASKS:
        return name
    matches = [task for task in TASKS if task.rsplit("-v", 1)[0] == name.rsplit("-v", 1)[0]]
    if len(matches) == 1 and "-v" not in name:
        return matches[0]
    raise BenchmarkError(f"unknown task {name!r}; valid tasks: {', '.join(TASKS)} (the version suffix may be left out)")


def parse_methods(names: list[str]) -> list[str]:
    unknown = [name for name in names if name not in METHODS]
    if unknown:
        raise BenchmarkError(f"unknown method(s) {', '.join(map(repr, unknown))}; valid methods: {', '.join(METHODS)}")
    return list(dict.fromkeys(names))


def versions() -> dict[str, str]:
    """Versions of what a cell's numbers depend on."""
    from importlib.metadata import PackageNotFoundError, version

    found = {"python": platform.python_version()}
    for package in ("lerobot", "lerobot_policy_scout", "torch", "mujoco", "gymnasium", "numpy"):
        try:
            found[package] = version(package)
        except PackageNotFoundError:
            found[package] = "absent"
    return found


def training_env_seeds(seed: int, num_episodes: int) -> set[int]:
    """The env seeds `scout-generate --seed seed` resets its episodes 0..num_episodes-1 with (`episode_env_seed`;
    on-policy episodes continue the numbering; tests/test_benchmark.py checks that the generator uses them)."""
    return {episode_env_seed(seed, index) for index in range(num_episodes)}


def _held_out_seeds(seed: int, stream: int, count: int, excluded: set[int]) -> list[int]:
    sequence = np.random.SeedSequence([seed, stream])
    seeds: list[int] = []
    drawn = 0
    while len(seeds) < count:
        batch = sequence.generate_state(count + drawn + 16)[drawn:]
        drawn += len(batch)
        seeds.extend(int(s) for s in batch if int(s) not in excluded and int(s) not in seeds)
    return seeds[:count]


def evaluation_seeds(sizes: Sizes) -> list[int]:
    """`eval_episodes` held-out env seeds, the same for every task and method, none of them a training seed."""
    return _held_out_seeds(sizes.seed, _EVALUATION_STREAM, sizes.eval_episodes,
                           training_env_seeds(sizes.seed, sizes.dataset_episodes))


def validation_seeds(sizes: Sizes) -> list[int]:
    """`eval_episodes` env seeds for choosing settings (e.g. a test-time option), disjoint from the training
    seeds and from `evaluation_seeds`, so that a choice made on them is not fitted to the reported figures."""
    excluded = training_env_seeds(sizes.seed, sizes.dataset_episodes) | set(evaluation_seeds(sizes))
    return _held_out_seeds(sizes.seed, _VALIDATION_STREAM, sizes.eval_episodes, excluded)


def evaluation_segments(num_episodes: int) -> list[int]:
    """The OOD segment (1..OOD_SEGMENT_COUNT) of each evaluation episode, in seed order: round robin, so every
    segment gets `num_episodes / 5` of the held-out seeds."""
    return [index % OOD_SEGMENT_COUNT + 1 for index in range(num_episodes)]


def is_ood_folder(out: Path) -> bool:
    """Whether DIR's protocol (`benchmark.json`) is the OOD split; its cells follow it wherever they run."""
    manifest = Path(out) / "benchmark.json"
    return manifest.exists() and bool(json.loads(manifest.read_text()).get("ood"))


@dataclass
class Protocol:
    """What DIR/benchmark.json pins: a folder is only ever filled with one protocol."""

    sizes: Sizes
    ood: bool = False

    def to_dict(self) -> dict[str, Any]:
        return {"sizes": dataclasses.asdict(self.sizes), "ood": self.ood, "max_attempts": MAX_ATTEMPTS}


def open_benchmark_dir(out: Path, protocol: Protocol) -> None:
    """Create DIR with its protocol, or check that an existing DIR was made with the same one."""
    manifest = Path(out) / "benchmark.json"
    wanted = protocol.to_dict()
    if manifest.exists():
        found = json.loads(manifest.read_text())
        if found != wanted:
            differences = [f"{key}: folder has {found.get('sizes', {}).get(key, found.get(key))!r}, "
                           f"this run wants {value!r}"
                           for key, value in {**wanted["sizes"], "ood": wanted["ood"],
                                              "max_attempts": wanted["max_attempts"]}.items()
                           if found.get("sizes", {}).get(key, found.get(key)) != value]
            raise BenchmarkError(f"{out} was made with other settings ({'; '.join(differences)}); use a new --out "
                                 "folder or the same settings, results are never mixed")
        return
    Path(out).mkdir(parents=True, exist_ok=True)
    write_json_atomic(manifest, wanted)


def write_json_atomic(path: Path, payload: dict[str, Any]) -> None:
    """Whole or not at all: written beside `path`, then renamed over it (an interrupt leaves no half file)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    tmp.write_text(json.dumps(payload, indent=1))
    os.replace(tmp, path)


def cell_path(out: Path, task: str, method: str) -> Path:
    return Path(out) / "cells" / task / f"{method}.json"


def read_cell(out: Path, task: str, method: str) -> dict[str, Any] | None:
    path = cell_path(out, task, method)
    return json.loads(path.read_text()) if path.exists() else None


def cell_is_done(out: Path, task: str, method: str) -> bool:
    cell = read_cell(out, task, method)
    return cell is not None and cell.get("status") == "done"


def cli_path(name: str) -> str:
    """A console script of this environment (next to `sys.executable`), so subprocesses use the same install."""
    candidate = Path(sys.executable).parent / name
    return str(candidate) if candidate.exists() else (shutil.which(name) or name)


def subprocess_env() -> dict[str, str]:
    return {**os.environ, "HF_HUB_OFFLINE": "1", "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
            "WANDB_MODE": os.environ.get("WANDB_MODE", "disabled")}


def dataset_path(out: Path, task: str) -> Path:
    return Path(out) / "datasets" / task


def ensure_dataset(out: Path, task: str, sizes: Sizes) -> Path:
    """Generate the task's training dataset with `scout-generate` unless it is already there (the generator only
    moves a complete dataset into place, so an existing folder is complete)."""
    root = dataset_path(out, task)
    if (root / "meta" / "info.json").exists():
        return root
    if root.exists():
        shutil.rmtree(root)
    log = root.with_suffix(".log")
    log.parent.mkdir(parents=True, exist_ok=True)
    ood_flags = (["--hidden-segments", ",".join(map(str, OOD_TRAINING_SEGMENTS)), "--segment-count",
                  str(OOD_SEGMENT_COUNT)] if is_ood_folder(out) else [])
    run_logged(generate_command(task, root, sizes, ood_flags), log, what=f"dataset generation for {task}")
    return root


# Generation flags of one task over the sizes' (they come after them, so they win). The door keeps its state and
# opens over ~10 expert attempts (docs/tasks.md): its episodes are 20 attempts long (the test-time limit), the mode
# is found sooner (expert fraction 0.3) and, once found, the expert keeps opening (continue fraction 0.9), so the
# data shows the half-open doors a test-time episode reaches; with the ISE settings (10 attempts, expert 0.1) they
# were missing and SCOUT opened 45 % of the doors (benchmarks/results/full, stop 8).
TASK_DATASET_FLAGS: dict[str, list[str]] = {
    "AmbiguousDoor-v1": ["--attempts", "20", "--expert-fraction", "0.3", "--continue-fraction", "0.9"],
}


def generate_command(task: str, root: Path, sizes: Sizes, extra_flags: list[str] | None = None) -> list[str]:
    """The `scout-generate` command of a task's dataset at these sizes, then the task's own flags
    (`TASK_DATASET_FLAGS`); `extra_flags` come last (and win)."""
    return [cli_path("scout-generate"), "--task", task, "--root", str(root),
            "--episodes", str(sizes.dataset_episodes), "--attempts", str(sizes.attempts_per_episode),
            "--expert-fraction", str(sizes.expert_fraction), "--near-miss-fraction", str(sizes.near_miss_fraction),
            "--seed", str(sizes.seed), "--num-points", str(sizes.num_points),
            "--workers", str(max(1, (os.cpu_count() or 1))), *TASK_DATASET_FLAGS.get(task, []), *(extra_flags or [])]


class CellFailed(RuntimeError):
    """A stage of a cell failed (e.g. training crashed); carries the log's last lines for the report."""


def run_logged(command: list[str], log: Path, what: str, on_line: Callable[[str], None] | None = None,
               extra_env: dict[str, str] | None = None) -> None:
    """Run a subprocess with its output in `log`, calling `on_line` with each new log line (live progress); an
    interrupt terminates it; failure raises `CellFailed` with the last lines of the log."""
    with log.open("w") as handle:
        handle.write("$ " + " ".join(command) + "\n")
        handle.flush()
        process = subprocess.Popen(command, stdout=handle, stderr=subprocess.STDOUT,
                                   env={**subprocess_env(), **(extra_env or {})})
        try:
            position = 0
            while process.poll() is None:
                time.sleep(0.5)
                if on_line is not None:
                    with log.open() as reader:
                        reader.seek(position)
                        text = reader.read()
                        position = reader.tell()
                    for line in text.splitlines():
                        on_line(line)
        except BaseException:
            process.terminate()
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                process.kill()
            raise
    if process.returncode != 0:
        tail = "\n".join(log.read_text().splitlines()[-25:])
        raise CellFailed(f"{what} failed (exit {process.returncode}); last lines of {log}:\n{tail}")


def _policy_config_fields(policy_type: str) -> set[str]:
    import lerobot_scout  # noqa: F401  (registers the plugin's policy types)
    from lerobot.configs.policies import PreTrainedConfig

    known = PreTrainedConfig.get_known_choices()
    if policy_type not in known:
        raise CellFailed(f"policy type {policy_type!r} is not registered (known plugin types: "
                         f"{', '.join(sorted(t for t in known if t.startswith('scout')))})")
    return {f.name for f in dataclasses.fields(PreTrainedConfig.get_choice_class(policy_type))}


def training_command(out: Path, task: str, method: str, sizes: Sizes, train_dir: Path,
                     policy_overrides: dict[str, str] | None = None) -> list[str]:
    """The stock `lerobot-train` command of a learned cell (options a policy type lacks are not passed);
    `policy_overrides` sets further `--policy.<field>` values (an ablation's)."""
    policy_type = METHODS[method]
    env_type = TASKS[task][1]
    fields = _policy_config_fields(policy_type)
    # outcome_type, num_components and the door's reconstruction weight come from the dataset (its
    # meta/info.json records the outcome kind and the task), as for any `lerobot-train` user.
    optional = {"preset": "cpu", "num_points": sizes.num_points, "history_length": sizes.history_length}
    unknown = sorted(set(policy_overrides or {}) - fields)
    if unknown:
        raise BenchmarkError(f"policy type {policy_type!r} has no config field(s) {', '.join(unknown)}")
    optional.update(policy_overrides or {})
    policy_args = [f"--policy.{key}={value}" for key, value in optional.items() if key in fields]
    return [cli_path("lerobot-train"), f"--policy.type={policy_type}", *policy_args, "--policy.device=cpu",
            "--policy.push_to_hub=false", f"--dataset.repo_id=local/{env_type}",
            f"--dataset.root={dataset_path(out, task)}", f"--steps={sizes.train_steps}",
            f"--save_freq={sizes.train_steps}", f"--log_freq={max(1, min(100, sizes.train_steps // 10))}",
            f"--batch_size={sizes.batch_size}", f"--num_workers={max(1, min(2, os.cpu_count() or 1))}",
            f"--seed={sizes.seed}", f"--output_dir={train_dir}"]


def file_sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with Path(path).open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


_BIG_NUMBER = re.compile(r"\bstep:(\d+(?:\.\d+)?)([KMBT]?)\b")
_TRAINING_BAR = re.compile(r"Training:.*?\|\s*(\d+)/\d+ ")


def parse_train_step(line: str) -> int | None:
    """The step of a `lerobot-train` log line: its own progress bar (`Training: 50%|... | 3/6 [...]`, every step)
    or a metrics line (`step:1K smpl:...`, every log_freq steps; LeRobot abbreviates big numbers)."""
    bars = _TRAINING_BAR.findall(line)
    if bars:
        return int(bars[-1])
    match = _BIG_NUMBER.search(line)
    if match is None:
        return None
    scale = {"": 1, "K": 1e3, "M": 1e6, "B": 1e9, "T": 1e12}[match.group(2)]
    return int(float(match.group(1)) * scale)


_LOG_TIMESTAMP = re.compile(r"^INFO (\d{4}-\d\d-\d\d \d\d:\d\d:\d\d) ", re.MULTILINE)


def training_log_seconds(log: Path) -> float | None:
    """Seconds from the first to the last timestamped line (`INFO 2026-12-14 08:47:00 ...`) of a `lerobot-train`
    log: the training's wall time, the few seconds of start-up before LeRobot's first log line aside. None without
    two such lines (no log, or a run that never got going)."""
    import datetime

    if not Path(log).exists():
        return None
    stamps = _LOG_TIMESTAMP.findall(Path(log).read_text(errors="replace").replace("\r", "\n"))
    if len(stamps) < 2:
        return None
    first, last = (datetime.datetime.fromisoformat(stamp) for stamp in (stamps[0], stamps[-1]))
    return (last - first).total_seconds()


def train_cell(out: Path, task: str, method: str, sizes: Sizes, progress: bool = True) -> Path:
    """Train (or reuse) the checkpoint of a learned cell; returns its `pretrained_model` folder."""
    train_dir = Path(out) / "train" / task / method
    checkpoint = train_dir / "checkpoints" / "last" / "pretrained_model"
    if (train_dir / TRAINED_MARKER).exists() and checkpoint.exists():
        return checkpoint
    if train_dir.exists():  # an interrupted training: start it again
        shutil.rmtree(train_dir)
    train_dir.parent.mkdir(parents=True, exist_ok=True)
    command = training_command(out, task, method, sizes, train_dir)
    bar = _bar(total=sizes.train_steps, desc=f"  train {task}/{method}", unit="step", enabled=progress)

    def on_line(line: str) -> None:
        step = parse_train_step(line)
        if step is not None and bar is not None:
            bar.update(max(0, step - bar.n))

    try:
        run_logged(command, train_dir.with_suffix(".log"), what=f"training {task}/{method}", on_line=on_line)
    finally:
        if bar is not None:
            bar.close()
    write_json_atomic(train_dir / TRAINED_MARKER, {"command": command,
                                                    "model_sha256": file_sha256(checkpoint / "model.safetensors")})
    return checkpoint


def _bar(total: int, desc: str, unit: str, enabled: bool):
    if not enabled:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit=unit, leave=False, position=1, dynamic_ncols=True)


def make_vector_env(task: str, sizes: Sizes, num_envs: int):
    """The evaluation vector env through LeRobot's `make_env` (SyncVectorEnv, SAME_STEP autoreset)."""
    from lerobot.envs.factory import make_env

    from lerobot_scout.envs.lerobot_config import ENV_CONFIGS

    env_type = TASKS[task][1]
    env_config = ENV_CONFIGS[env_type](num_points=sizes.num_points)
    return make_env(env_config, n_envs=num_envs, use_async_envs=False)[env_type][0]


def make_agent(task: str, method: str, sizes: Sizes, checkpoint: Path | None,
               config_overrides: dict[str, Any] | None = None):
    from lerobot_scout.benchmark import agents

    if method == "expert":
        return agents.ExpertAgent()
    if method == "random":
        return agents.RandomAgent(seed=sizes.seed)
    if method == "oracle":
        return agents.OracleAgent(task, sizes.num_points, grid_size=sizes.oracle_grid_size)
    return agents.load_policy_agent(checkpoint, METHODS[method], sizes.num_points, config_overrides)


def evaluate(task: str, method: str, sizes: Sizes, seeds: list[int], checkpoint: Path | None = None,
             config_overrides: dict[str, Any] | None = None, progress: bool = True,
             reset_options: dict[str, Any] | None = None) -> dict[str, Any]:
    """Evaluate one method on the given seeds with exact counting; per-episode results. `reset_options` go to
    every episode's reset (e.g. an OOD segment)."""
    agent = make_agent(task, method, sizes, checkpoint, config_overrides)
    env = bar = None
    start = time.perf_counter()
    try:
        # An agent may bound the envs run side by side (the door's oracle: its simulators grow with them).
        limit = getattr(agent, "max_parallel_envs", None) or len(seeds)
        env = make_vector_env(task, sizes, max(1, min(sizes.eval_batch_size, len(seeds), limit)))
        bar = _bar(total=len(seeds), desc=f"  eval {task}/{method}", unit="ep", enabled=progress)
        records = rollout_attempts(env, agent, seeds, on_episode=(lambda _: bar.update(1)) if bar else None,
                                   options=reset_options)
    finally:
        if bar is not None:
            bar.close()
        if env is not None:
            env.close()
        if hasattr(agent, "close"):
            agent.close()
    attempts, successes = count_episodes(records, MAX_ATTEMPTS)
    result = {"seeds": [r.seed for r in records], "attempts": attempts.tolist(), "successes": successes.tolist(),
              "hidden_params": [r.hidden_param for r in records], "eval_seconds": time.perf_counter() - start}
    if hasattr(agent, "seconds_per_attempt"):
        result["agent_seconds_per_attempt"] = agent.seconds_per_attempt
    return result


def evaluate_by_segment(task: str, method: str, sizes: Sizes, seeds: list[int], checkpoint: Path | None = None,
                        config_overrides: dict[str, Any] | None = None, progress: bool = True) -> dict[str, Any]:
    """`evaluate` on the OOD split: episode j in segment `evaluation_segments(...)[j]` (its reset draws the hidden
    value there); the per-episode lists come back in seed order with a `segments` list beside them."""
    segments = evaluation_segments(len(seeds))
    per_episode: list[dict[str, Any] | None] = [None] * len(seeds)
    eval_seconds, agent_costs = 0.0, []
    for segment in sorted(set(segments)):
        indices = [j for j, s in enumerate(segments) if s == segment]
        part = evaluate(task, method, sizes, [seeds[j] for j in indices], checkpoint, config_overrides, progress,
                        {"hidden_param_segment": (segment, OOD_SEGMENT_COUNT)})
        eval_seconds += part["eval_seconds"]
        if "agent_seconds_per_attempt" in part:
            agent_costs.append(part["agent_seconds_per_attempt"])
        for position, j in enumerate(indices):
            per_episode[j] = {key: part[key][position] for key in ("seeds", "attempts", "successes", "hidden_params")}
    result = {key: [episode[key] for episode in per_episode] for key in ("seeds", "attempts", "successes",
                                                                        "hidden_params")}
    result.update(segments=segments, segment_count=OOD_SEGMENT_COUNT, eval_seconds=eval_seconds)
    if agent_costs:
        result["agent_seconds_per_attempt"] = float(np.mean(agent_costs))
    return result


def run_cell(out: str | Path, task: str, method: str, sizes: Sizes, progress: bool = True,
             checkpoint: str | Path | None = None) -> dict[str, Any]:
    """Run one cell to its file (done or failed) and return the cell; skipped (read back) if already done.

    `checkpoint`: evaluate this existing `pretrained_model` folder instead of training (it must be of the cell's
    policy type and point count). A stage failure (a training crash, a refused checkpoint, an exception while
    evaluating, e.g. a policy's non-finite action) is written as a failed cell with its message, and the run goes
    on with the next cell; an interrupt writes nothing (the cell reruns next time, reusing a finished training)."""
    out = Path(out)
    existing = read_cell(out, task, method)
    if existing is not None and existing.get("status") == "done":
        return existing
    start = time.perf_counter()
    cell: dict[str, Any] = {"format": CELL_FORMAT, "task": task, "method": method, "policy_type": METHODS[method],
                            "sizes": dataclasses.asdict(sizes), "max_attempts": MAX_ATTEMPTS, "versions": versions(),
                            "host": platform.node(), "pid": os.getpid()}  # where it ran (local process, SLURM node)
    seeds = evaluation_seeds(sizes)
    try:
        if checkpoint is not None:
            if METHODS[method] is None:
                raise BenchmarkError(f"{method} is a reference agent; it takes no checkpoint")
            checkpoint = Path(checkpoint)
            check_checkpoint(checkpoint, METHODS[method], sizes.num_points)
            cell["checkpoint"] = str(checkpoint.resolve())
        elif METHODS[method] is not None:
            ensure_dataset(out, task, sizes)
            checkpoint = train_cell(out, task, method, sizes, progress)
            cell["checkpoint"] = str(checkpoint.relative_to(out))
        if checkpoint is not None:
            cell["checkpoint_sha256"] = file_sha256(checkpoint / "model.safetensors")
        variants = {}
        if method == "scout" and TASKS[task][1] == DOOR_ENV_TYPE:
            main_steps = DOOR_ADAPTATION_STEPS[-1]
            for steps in DOOR_ADAPTATION_STEPS[:-1]:
                variants[f"adaptation_steps_{steps}"] = evaluate(task, method, sizes, seeds, checkpoint,
                                                                 {"eval_inner_steps": steps}, progress)
            cell.update(evaluate(task, method, sizes, seeds, checkpoint, {"eval_inner_steps": main_steps}, progress))
            cell["adaptation_steps"] = main_steps
            cell["variants"] = variants
        elif is_ood_folder(out):
            if task not in segment_tasks():
                raise BenchmarkError(f"the OOD split runs on {', '.join(segment_tasks())} only, not {task}")
            cell.update(evaluate_by_segment(task, method, sizes, seeds, checkpoint, None, progress))
        else:
            cell.update(evaluate(task, method, sizes, seeds, checkpoint, None, progress))
        cell["status"] = "done"
    except (CellFailed, BenchmarkError, CheckpointMismatch) as error:
        cell["status"] = "failed"
        cell["error"] = str(error)
    except Exception as error:  # anything else that broke this cell: its last frames, for the report
        cell["status"] = "failed"
        cell["error"] = "".join(traceback.format_exception(error, limit=-3)).strip()
    cell["wall_seconds"] = time.perf_counter() - start
    write_json_atomic(cell_path(out, task, method), cell)
    return cell
