"""Samples per second of the stock `LeRobotDataset` with the attempt-history `delta_timestamps` SCOUT trains with
(frames -H..0 of `observation.environment_state` and `observation.state`), through a torch DataLoader.

Without --root it writes synthetic datasets (`lerobot_scout.synthetic`, the same on-disk layout and sizes as
generated ones; loading speed does not depend on the values) for each --num-points; with --root it measures that
dataset at its own N.

Usage: python benchmarks/loader_speed.py [--root DIR --repo-id ID] [--history 8] [--batch-size 16]
           [--num-workers 0 2] [--num-points 1200 512] [--episodes 50] [--attempts 10]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import torch
from lerobot.datasets.lerobot_dataset import LeRobotDataset

from lerobot_scout.converters.lerobot_writer import write_dataset
from lerobot_scout.synthetic import generate_episodes

HISTORY_KEYS = ("observation.environment_state", "observation.state")


def samples_per_second(root: Path, repo_id: str, history: int, batch_size: int, num_workers: int,
                       max_batches: int) -> tuple[float, float]:
    """(samples/s, MB of history arrays per sample) over up to `max_batches` shuffled batches, after one warm-up
    batch (worker start-up)."""
    probe = LeRobotDataset(repo_id, root=root)
    deltas = [-k / probe.fps for k in range(history, -1, -1)]
    dataset = LeRobotDataset(repo_id, root=root, delta_timestamps={key: deltas for key in HISTORY_KEYS})
    loader = torch.utils.data.DataLoader(dataset, batch_size=batch_size, shuffle=True, num_workers=num_workers,
                                         generator=torch.Generator().manual_seed(0), drop_last=True)
    batches = iter(loader)
    first = next(batches)
    sample_mb = sum(first[key].nbytes for key in HISTORY_KEYS) / batch_size / 1e6
    samples = 0
    start = time.perf_counter()
    for batch in batches:
        samples += batch["action"].shape[0]
        if samples >= max_batches * batch_size:
            break
    return samples / (time.perf_counter() - start), sample_mb


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", type=Path, default=None, help="an existing dataset (default: build synthetic ones)")
    parser.add_argument("--repo-id", default="local/loader_speed")
    parser.add_argument("--history", type=int, default=8, help="attempts of history: frames -H..0")
    parser.add_argument("--batch-size", type=int, default=16)
    parser.add_argument("--num-workers", type=int, nargs="+", default=[0, 2])
    parser.add_argument("--num-points", type=int, nargs="+", default=[1200, 512])
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--attempts", type=int, default=10)
    parser.add_argument("--max-batches", type=int, default=25)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        if args.root is None:
            roots = {}
            for num_points in args.num_points:
                roots[num_points] = write_dataset(
                    generate_episodes(args.episodes, seed=0, num_points=num_points, attempts=args.attempts),
                    Path(folder) / f"n{num_points}", args.repo_id, num_points, action_dim=3, progress=False)
        else:
            shape = LeRobotDataset(args.repo_id, root=args.root).features["observation.environment_state"]["shape"]
            roots = {shape[1]: args.root}
        print(f"history {args.history} (frames -{args.history}..0), batch {args.batch_size}, "
              f"torch threads {torch.get_num_threads()}")
        print(f"{'N points':>8} {'num_workers':>11} {'samples/s':>10} {'MB/s':>7}")
        for num_points, root in roots.items():
            for num_workers in args.num_workers:
                rate, sample_mb = samples_per_second(root, args.repo_id, args.history, args.batch_size, num_workers,
                                          args.max_batches)
                print(f"{num_points:>8} {num_workers:>11} {rate:>10.1f} {rate * sample_mb:>7.1f}")


if __name__ == "__main__":
    main()
