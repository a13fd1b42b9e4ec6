"""`scout-benchmark`: every method on every task on the same held-out seeds, resumable, with the paper's report.

    scout-benchmark --tasks PickBar,TurnFaucet --methods scout,raw_gmm,history_gmm,pearl,expert,random,oracle \\
        --episodes 400 --out benchmarks/results
    scout-benchmark --quick --tasks PickBar --out /tmp/quick          # small sizes: one task in <= 30 min
    scout-benchmark --report-only --out benchmarks/results            # regenerate the report from the cells
    scout-benchmark --readme-table benchmarks/results                 # print the README's markdown table

Per task it generates (or reuses) one dataset with `scout-generate`, trains each learned method with stock
`lerobot-train` subprocesses, and evaluates every method with exact attempt counting (`counting.py`). A rerun skips
finished cells; Ctrl-C or SIGTERM loses at most the running cell; a folder made with other sizes or seeds is
refused. See docs/benchmark.md.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import signal
import sys
import time
from pathlib import Path

from lerobot_scout.benchmark.harness import (FULL, METHODS, QUICK, BenchmarkError, CellFailed, Protocol,
                                             canonical_task, cell_is_done, ensure_dataset, open_benchmark_dir,
                                             parse_methods)
from lerobot_scout.benchmark.launchers import LAUNCHERS, run_cells
from lerobot_scout.envs import TASKS, segment_tasks


def _csv(text: str) -> list[str]:
    return [part.strip() for part in text.split(",") if part.strip()]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="scout-benchmark", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--tasks", default=",".join(TASKS), help=f"comma-separated; default all: {','.join(TASKS)}")
    parser.add_argument("--methods", default=",".join(METHODS), help=f"comma-separated; default {','.join(METHODS)}")
    parser.add_argument("--out", type=Path, help="benchmark folder (created, or resumed if made with these settings)")
    parser.add_argument("--quick", action="store_true",
                        help="small sizes (%s)" % ", ".join(f"{k}={v}" for k, v in dataclasses.asdict(QUICK).items()))
    parser.add_argument("--episodes", type=int, help="evaluation episodes per cell (default 400, --quick 100)")
    parser.add_argument("--train-steps", type=int, help="lerobot-train steps per learned method")
    parser.add_argument("--dataset-episodes", type=int, help="training episodes generated per task")
    parser.add_argument("--num-points", type=int, help="points per cloud (dataset, policies, envs)")
    parser.add_argument("--eval-batch-size", type=int, help="envs evaluated in parallel (one vector env)")
    parser.add_argument("--oracle-grid-size", type=int, help="candidates of the oracle's posterior grid")
    parser.add_argument("--seed", type=int, help="benchmark seed (datasets, training, evaluation seeds)")
    parser.add_argument("--ood", action="store_true",
                        help="OOD split: training data from segments R1/R3/R5 of the hidden range, evaluation on "
                             "R1..R5 (Pick Bar, Push Bar, Slide Brick)")
    parser.add_argument("--checkpoint", action="append", default=[], metavar="TASK/METHOD=PATH",
                        help="evaluate this pretrained_model folder for the cell instead of training (repeatable)")
    parser.add_argument("--jobs", type=int, default=1, help="cells run in parallel in local processes")
    parser.add_argument("--launcher", choices=LAUNCHERS, default="local",
                        help="local processes, SLURM through submitit, or submitit's local executor")
    parser.add_argument("--slurm-partition", help="SLURM partition (with --launcher slurm)")
    parser.add_argument("--report-only", action="store_true", help="only regenerate the report from the cells")
    parser.add_argument("--readme-table", type=Path, metavar="DIR",
                        help="print the README's markdown results table from DIR/results.json and exit")
    return parser


def _sizes(args: argparse.Namespace):
    base = QUICK if args.quick else FULL
    overrides = {"eval_episodes": args.episodes, "train_steps": args.train_steps,
                 "dataset_episodes": args.dataset_episodes, "num_points": args.num_points,
                 "eval_batch_size": args.eval_batch_size, "oracle_grid_size": args.oracle_grid_size,
                 "seed": args.seed}
    for key, value in overrides.items():
        if value is not None and key != "seed" and value < 1:
            raise BenchmarkError(f"--{key.replace('_', '-')} must be >= 1, got {value}")
    return dataclasses.replace(base, **{k: v for k, v in overrides.items() if v is not None})


def _parse_checkpoints(values: list[str], tasks: list[str], methods: list[str]) -> dict[tuple[str, str], str]:
    """`--checkpoint TASK/METHOD=PATH` values -> {(task, method): path}, for cells of this run only."""
    checkpoints = {}
    for value in values:
        cell, _, path = value.partition("=")
        task, _, method = cell.partition("/")
        if not path or not method:
            raise BenchmarkError(f"--checkpoint expects TASK/METHOD=PATH, got {value!r}")
        key = (canonical_task(task), parse_methods([method])[0])
        if key[0] not in tasks or key[1] not in methods:
            raise BenchmarkError(f"--checkpoint {value!r}: cell {key[0]}/{key[1]} is not in --tasks/--methods")
        if METHODS[key[1]] is None:
            raise BenchmarkError(f"--checkpoint {value!r}: {key[1]} is a reference agent and takes no checkpoint")
        checkpoints[key] = path
    return checkpoints


def _raise_keyboard_interrupt(signum, frame) -> None:
    raise KeyboardInterrupt(f"signal {signum}")


def run(args: argparse.Namespace) -> int:
    from tqdm.auto import tqdm

    from lerobot_scout.benchmark.report import folder_selection, readme_table, write_report

    if args.readme_table is not None:
        results = args.readme_table / "results.json"
        if not results.exists():
            raise BenchmarkError(f"--readme-table: {results} does not exist; run scout-benchmark --out "
                                 f"{args.readme_table} first")
        print(readme_table(json.loads(results.read_text())))
        return 0
    if args.out is None:
        raise BenchmarkError("--out DIR is required")
    tasks = [canonical_task(name) for name in _csv(args.tasks)]
    if args.ood and not args.report_only:
        outside = [task for task in tasks if task not in segment_tasks()]
        if outside:
            raise BenchmarkError(f"--ood runs on {', '.join(segment_tasks())} (the tasks whose hidden value is drawn by "
                                 f"segment), not {', '.join(outside)}")
    methods = parse_methods(_csv(args.methods))  # cells run in this order; the report lists them in METHODS order
    report_methods = sorted(methods, key=list(METHODS).index)
    if args.report_only:  # the folder's own protocol, whatever the size flags say
        if not (args.out / "benchmark.json").exists():
            raise BenchmarkError(f"--report-only: {args.out} holds no benchmark (no benchmark.json)")
        write_report(args.out, tasks, report_methods)
        print(f"report: {args.out / 'report.md'}")
        return 0
    sizes = _sizes(args)
    checkpoints = _parse_checkpoints(args.checkpoint, tasks, methods)
    open_benchmark_dir(args.out, Protocol(sizes=sizes, ood=args.ood))

    signal.signal(signal.SIGTERM, _raise_keyboard_interrupt)
    cells = [(t, m) for t in tasks for m in methods]
    todo = [(t, m) for t, m in cells if not cell_is_done(args.out, t, m)]
    print(f"scout-benchmark: {len(cells)} cells in {args.out}, {len(cells) - len(todo)} already done, "
          f"{len(todo)} to run", flush=True)
    bar = tqdm(total=len(cells), initial=len(cells) - len(todo), desc="cells", unit="cell", position=0,
               dynamic_ncols=True)
    failed = []
    start = time.perf_counter()
    try:
        for task in dict.fromkeys(t for t, m in todo if METHODS[m] is not None and (t, m) not in checkpoints):
            bar.set_postfix_str(f"dataset {task}")
            try:
                ensure_dataset(args.out, task, sizes)
            except CellFailed as error:  # every learned cell of this task fails with this message
                print(f"\n{error}", file=sys.stderr)

        def on_start(task: str, method: str) -> None:
            bar.set_postfix_str(f"running {task}/{method}")

        slurm = {"slurm_partition": args.slurm_partition} if args.slurm_partition else None
        for cell in run_cells(todo, args.out, sizes, args.launcher, args.jobs, slurm, on_start, checkpoints):
            bar.update(1)
            if cell["status"] != "done":
                failed.append(cell)
                tqdm.write(f"cell {cell['task']}/{cell['method']} failed: {cell['error']}", file=sys.stderr)
            else:
                tqdm.write(f"cell {cell['task']}/{cell['method']}: {sum(cell['attempts']) / len(cell['attempts']):.2f} "
                           f"attempts, {cell['wall_seconds']:.0f} s")
    except KeyboardInterrupt:
        bar.close()
        print(f"\ninterrupted after {time.perf_counter() - start:.0f} s; finished cells are kept, rerun the same "
              "command to resume", file=sys.stderr)
        return 130
    bar.close()
    write_report(args.out, *folder_selection(args.out, tasks, report_methods))
    print(f"report: {args.out / 'report.md'} ({time.perf_counter() - start:.0f} s; {len(failed)} failed cells)")
    return 1 if failed else 0


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return run(args)
    except BenchmarkError as error:
        print(f"scout-benchmark: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
