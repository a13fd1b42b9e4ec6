"""Attempts per second of `scout-generate` on this machine: simulation, point-cloud rendering and dataset writing,
per task and worker count. `attempts/s` is end to end (worker start-up and the final dataset write included);
`steady` is the rate between the arrivals of episodes E/4 and 3E/4 at the writer (start-up and the drain of the
last chunks excluded, the same number of chunks in flight at both ends), which is what a long run approaches.

Usage: python benchmarks/generation_speed.py [--task PickBar-v1] [--episodes 20] [--attempts 10] [--workers 1 2]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from collections.abc import Iterable, Iterator
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from lerobot_scout.converters import generate
from lerobot_scout.converters.rollout_format import Episode
from lerobot_scout.envs import TASKS

arrival_times_s: list[float] = []  # when each episode reached the writer, in the latest run


def _timed_write_dataset(episodes: Iterable[Episode], *args, **kwargs):
    def timed() -> Iterator[Episode]:
        for episode in episodes:
            arrival_times_s.append(time.perf_counter())
            yield episode

    return write_dataset(timed(), *args, **kwargs)


write_dataset = generate.write_dataset
generate.write_dataset = _timed_write_dataset  # records arrivals; the written dataset is unchanged


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", choices=sorted(TASKS), default=None, help="one task (default: all six)")
    parser.add_argument("--episodes", type=int, default=20, help=">= 4 (for the steady rate)")
    parser.add_argument("--attempts", type=int, default=10)
    parser.add_argument("--num-points", type=int, default=1200)
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = parser.parse_args()
    tasks = [args.task] if args.task else list(TASKS)
    attempts = args.episodes * args.attempts
    print(f"cpu cores: {os.cpu_count()}, {args.episodes} episodes x {args.attempts} attempts, N={args.num_points}")
    print(f"{'task':<18} {'workers':>7} {'wall s':>7} {'attempts/s':>10} {'steady':>7}")
    for task in tasks:
        for workers in args.workers:
            arrival_times_s.clear()
            with tempfile.TemporaryDirectory() as folder:
                start = time.perf_counter()
                generate.generate_dataset(task, Path(folder) / "dataset", args.episodes, args.attempts,
                                          num_points=args.num_points, workers=workers, progress=False)
                wall_s = time.perf_counter() - start
            first, last = args.episodes // 4, 3 * args.episodes // 4
            steady = (last - first) * args.attempts / (arrival_times_s[last] - arrival_times_s[first])
            print(f"{task:<18} {workers:>7} {wall_s:>7.1f} {attempts / wall_s:>10.1f} {steady:>7.1f}")


if __name__ == "__main__":
    main()
