"""The main job: generate a dataset, meta-train SCOUT with `lerobot-train`, evaluate it with exact attempt counting.

    python examples/main_job.py                  # the embedded default (Pick Bar, about 15 minutes on 2 cores)
    python examples/main_job.py --help

Stages: `scout-generate` writes a LeRobotDataset of Pick Bar episodes that mix informative random failures with
expert attempts; stock `lerobot-train --policy.type=scout` meta-trains the CPU preset, with a live progress bar
(step, elapsed, ETA) read from its log, and with wandb in offline mode so that the adaptation diagnostics it logs
(adapted vs q0 NLL, inner loss before and after) land on disk: they are written to `training_diagnostics.csv`
and `training_diagnostics.png` in the job folder, no wandb account needed (`wandb sync WORKDIR/train/wandb/...`
uploads them later). The checkpoint is then evaluated twice on the same held-out seeds (disjoint from the
training seeds), with adaptation and with `adapt_belief=false` (q kept at q0), through the benchmark harness's
evaluation loop: LeRobot's `make_env` vector env, the checkpoint's processors and `select_action`, with attempts
to success counted from each attempt's `info["is_success"]` (`lerobot_scout.benchmark.counting`), not from
`lerobot-eval`'s `sum_reward`, which adds one attempt to most episodes in LeRobot 0.4.4. An episode that fails
all 20 attempts counts as 20 (censored at the limit). The table shows mean +- standard error, success within 20
and a two-sided Mann-Whitney U test with P_sup.

Resumable: `--workdir DIR` of an interrupted job goes on where it stopped (a complete dataset, a finished
training and each finished evaluation, `DIR/eval/<variant>.json`, are kept; an unfinished training starts
again). `DIR/job.json` records the job's settings; a DIR made with other settings is refused. The results, with
per-episode seeds, attempts and successes, go to `DIR/results.json`; `python examples/main_job.py --readme-table
DIR` prints the README's table from it.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time
from datetime import datetime
from pathlib import Path

from tqdm.auto import tqdm

from lerobot_scout.benchmark import training_log
from lerobot_scout.converters.generate import DEFAULT_EXPERT_FRACTION, DEFAULT_NEAR_MISS_FRACTION
from lerobot_scout.benchmark.harness import (BenchmarkError, CellFailed, Sizes, canonical_task, cli_path, evaluate,
                                             evaluation_seeds, generate_command, parse_train_step, run_logged,
                                             write_json_atomic)
from lerobot_scout.benchmark.statistics import compare, mean_and_standard_error
from lerobot_scout.envs import MAX_ATTEMPTS, TASKS
from lerobot_scout.headless import prepare_headless_run


def run(stage: str, command: list[str], log: Path, timings: dict[str, float], total_steps: int | None = None,
        extra_env: dict[str, str] | None = None) -> None:
    """One stage in a subprocess with its output in `log`; with `total_steps`, a live bar of the training step."""
    print(f"\n== {stage}: {' '.join(command)}\n   (log: {log})", flush=True)
    start = time.perf_counter()
    bar = tqdm(total=total_steps, desc=f"   {stage}", unit="step", dynamic_ncols=True) if total_steps else None

    def on_line(line: str) -> None:
        step = parse_train_step(line)
        if bar is not None and step is not None:
            bar.update(max(0, step - bar.n))

    try:
        run_logged(command, log, what=stage, on_line=on_line, extra_env=extra_env)
    except CellFailed as error:
        sys.exit(str(error))
    finally:
        if bar is not None:
            bar.close()
    timings[stage] = time.perf_counter() - start
    print(f"   done in {timings[stage]:.0f} s", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="PickBar",
                        help=f"a task of {', '.join(TASKS)} (the version suffix may be left out)")
    parser.add_argument("--workdir", type=Path, default=None, help="new folder (default outputs/main_job/<time>)")
    parser.add_argument("--episodes", type=int, default=600, help="training episodes to generate")
    parser.add_argument("--attempts", type=int, default=10,
                        help="attempts (frames) per training episode, at most (an episode ends at its first success)")
    parser.add_argument("--expert-fraction", type=float, default=DEFAULT_EXPERT_FRACTION)
    parser.add_argument("--near-miss-fraction", type=float, default=DEFAULT_NEAR_MISS_FRACTION)
    parser.add_argument("--num-points", type=int, default=256)
    parser.add_argument("--history-length", type=int, default=None,
                        help="attempts of history per training sample and in select_action (default: --attempts - 1, "
                             "every attempt before the query)")
    parser.add_argument("--steps", type=int, default=1000, help="meta-training steps")
    parser.add_argument("--batch-size", type=int, default=16)
    parser.add_argument("--log-freq", type=int, default=50, help="training steps between two diagnostics rows")
    parser.add_argument("--eval-episodes", type=int, default=200)
    parser.add_argument("--eval-batch-size", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--readme-table", type=Path, default=None, metavar="DIR",
                        help="print the README's table from DIR/results.json and exit")
    args = parser.parse_args()
    if args.readme_table is not None:
        results_file = args.readme_table / RESULTS_FILE
        if not results_file.exists():
            parser.error(f"no {results_file}: run the main job with --workdir {args.readme_table} first")
        print(readme_table(json.loads(results_file.read_text())))
        return
    prepare_headless_run()  # one clear line if MuJoCo cannot render; the venv's CLIs on PATH
    try:
        args.task = canonical_task(args.task)
    except BenchmarkError as error:
        parser.error(str(error))

    if args.history_length is None:
        args.history_length = args.attempts - 1
    workdir = args.workdir or Path("outputs/main_job") / datetime.now().strftime("%Y%m%d-%H%M%S")
    settings = {k: v for k, v in vars(args).items() if k not in ("workdir", "workers", "readme_table")}
    try:
        start_or_resume(workdir, settings)
    except ValueError as error:
        parser.error(str(error))
    env_type = TASKS[args.task][1]
    dataset = workdir / "dataset"
    train_dir = workdir / "train"
    timings: dict[str, float] = {}
    # The harness's sizes for the dataset and the evaluation (the same generator command, the same held-out seeds).
    sizes = Sizes(dataset_episodes=args.episodes, attempts_per_episode=args.attempts,
                  expert_fraction=args.expert_fraction, near_miss_fraction=args.near_miss_fraction,
                  num_points=args.num_points, eval_episodes=args.eval_episodes, eval_batch_size=args.eval_batch_size,
                  seed=args.seed)
    print(f"main job in {workdir}: {args.task}, {args.episodes} episodes x {args.attempts} attempts, "
          f"{args.steps} meta-training steps, {args.eval_episodes} eval episodes per variant")

    if (dataset / "meta" / "info.json").exists():  # scout-generate moves only a complete dataset into place
        print(f"\n== generate: kept the complete dataset in {dataset}")
    else:
        run("generate", generate_command(args.task, dataset, sizes, ["--workers", str(args.workers)]),
            workdir / "generate.log", timings)

    checkpoint = train_dir / "checkpoints" / "last" / "pretrained_model"
    if (checkpoint / "model.safetensors").exists():
        print(f"\n== train: kept the finished checkpoint {checkpoint}")
    else:
        shutil.rmtree(train_dir, ignore_errors=True)  # an unfinished run (lerobot-train wants a new folder)
        run("train", [cli_path("lerobot-train"), "--policy.type=scout", "--policy.preset=cpu",
                      f"--policy.num_points={args.num_points}", f"--policy.history_length={args.history_length}",
                      "--policy.device=cpu", "--policy.push_to_hub=false", f"--dataset.repo_id=local/{env_type}",
                      f"--dataset.root={dataset}", f"--steps={args.steps}", f"--save_freq={args.steps}",
                      f"--log_freq={args.log_freq}", f"--batch_size={args.batch_size}",
                      f"--num_workers={args.workers}", f"--seed={args.seed}", f"--output_dir={train_dir}",
                      "--wandb.enable=true", "--wandb.mode=offline", "--wandb.project=lerobot_scout_main_job",
                      "--wandb.disable_artifact=true"],
            workdir / "train.log", timings, total_steps=args.steps,
            extra_env={"WANDB_MODE": "offline", "WANDB_SILENT": "true"})
        write_diagnostics(train_dir, workdir, args.steps // args.log_freq)

    seeds = evaluation_seeds(sizes)  # held out: none of them is a training episode's env seed
    results = {}
    for name, overrides in VARIANTS.items():
        finished = workdir / "eval" / f"{VARIANT_FILES[name]}.json"
        if finished.exists():
            results[name] = json.loads(finished.read_text())
            print(f"\n== eval {name}: kept {finished}")
            continue
        start = time.perf_counter()
        print(f"\n== eval {name}: {len(seeds)} episodes, exact counting", flush=True)
        results[name] = evaluate(args.task, "scout", sizes, seeds, checkpoint, overrides, progress=True)
        timings[f"eval {name}"] = time.perf_counter() - start
        write_json_atomic(finished, results[name])
        print(f"   done in {timings[f'eval {name}']:.0f} s", flush=True)

    adapted, frozen = (result["attempts"] for result in results.values())
    test = compare(args.task, "q0", adapted, frozen)
    summary = {"task": args.task, "settings": settings, "max_attempts": MAX_ATTEMPTS,
               "variants": results, "mann_whitney": {"u": test.u_statistic, "p": test.p_value,
                                                      "p_superiority": test.p_superiority},
               "timings_s": timings}
    write_json_atomic(workdir / RESULTS_FILE, summary)
    print(f"\nAttempts to success on {args.task} ({len(seeds)} episodes each, failures counted as {MAX_ATTEMPTS}):")
    print(readme_table(summary))
    print("\nStage timings (this invocation): " + ", ".join(f"{k} {v:.0f} s" for k, v in timings.items())
          + f"; total {sum(timings.values()) / 60:.1f} min; results in {workdir / RESULTS_FILE}")


RESULTS_FILE = "results.json"
JOB_FILE = "job.json"
VARIANTS = {"SCOUT (adapted q)": None, "same checkpoint, q = q0": {"adapt_belief": False}}
VARIANT_FILES = {"SCOUT (adapted q)": "adapted", "same checkpoint, q = q0": "q0"}


def start_or_resume(workdir: Path, settings: dict) -> None:
    """A new folder gets `job.json`; an existing one must hold the same settings (never mix two jobs)."""
    job = workdir / JOB_FILE
    if job.exists():
        recorded = json.loads(job.read_text())
        if recorded != settings:
            changed = ", ".join(f"{k}: {recorded.get(k)!r} -> {settings.get(k)!r}"
                                for k in sorted(set(recorded) | set(settings)) if recorded.get(k) != settings.get(k))
            raise ValueError(f"{workdir} holds a main job with other settings ({changed}); use another --workdir")
        print(f"resuming the main job in {workdir}")
        return
    if workdir.exists() and any(workdir.iterdir()):
        raise ValueError(f"{workdir} exists and is not a main job folder (no {JOB_FILE}); use another --workdir")
    write_json_atomic(job, settings)


def write_diagnostics(train_dir: Path, workdir: Path, expected_rows: int) -> None:
    run_files = training_log.offline_run_files(train_dir)
    if not run_files:
        print(f"   no offline wandb run under {train_dir}: no diagnostics", file=sys.stderr)
        return
    rows = training_log.wait_for_history(run_files[-1], expected_rows=expected_rows)
    training_log.write_csv(rows, workdir / "training_diagnostics.csv")
    training_log.plot_diagnostics(rows, workdir / "training_diagnostics.png")
    last = rows[-1] if rows else {}
    print(f"   diagnostics: {workdir / 'training_diagnostics.csv'} and .png ({len(rows)} rows; last: "
          + ", ".join(f"{k} {last[k]:.3f}" for k in (*training_log.NLL_KEYS, *training_log.INNER_KEYS) if k in last)
          + ")")


def readme_table(summary: dict) -> str:
    """The markdown table of `results.json` (mean +- s.e., success within the limit, the U test)."""
    lines = [f"| {summary['task']} | mean attempts to success | std err | success within {summary['max_attempts']} "
             f"attempts (%) |", "|---|---|---|---|"]
    for name, result in summary["variants"].items():
        mean, error = mean_and_standard_error(result["attempts"])
        success_pct = 100 * sum(result["successes"]) / len(result["successes"])
        lines.append(f"| {name} | {mean:.2f} | {error:.2f} | {success_pct:.1f} |")
    test = summary["mann_whitney"]
    lines.append("")
    lines.append(f"Mann-Whitney U (two-sided, asymptotic, tie and continuity corrected): U = {test['u']:.0f}, "
                 f"p = {test['p']:.3g}, P_sup = {test['p_superiority']:.2f}; "
                 f"{len(next(iter(summary['variants'].values()))['attempts'])} held-out episodes per variant.")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
