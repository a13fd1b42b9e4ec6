"""Ambiguous Door calibration: attempts to open >= 90 % for the env's expert, the best mode-aware scripted
controllers we could write, and uniform random actions (each within the 20-attempt limit), plus attempts per
CPU-second at N points.

Controllers (all but random know the hidden mode; see `AmbiguousDoorEnv.arc_action`):
- expert: `env.expert_action()`, the rule the datasets are labelled with.
- greedy lookahead (the best mode-aware controller we found): `env.greedy_lookahead_action()`, which at every
  attempt simulates every `arc_action(radius, 0.5, tilt)` of a grid of radii and inward tilts from the current
  state and executes the one that opens the door furthest.

Usage: MUJOCO_GL=egl python benchmarks/door_calibration.py [--doors 100] [--greedy-doors 40]
       [--random-doors 100] [--speed-attempts 60] [--num-points 1200]
Seeds start at --first-seed (default 500000, apart from the data generator's seeds).
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from lerobot_scout.envs import MAX_ATTEMPTS
from lerobot_scout.envs.ambiguous_door import AmbiguousDoorEnv

Controller = Callable[[AmbiguousDoorEnv], np.ndarray]


def run_episodes(env: AmbiguousDoorEnv, controller: Controller, seeds: range) -> list[tuple[int | None, bool]]:
    """Per door: attempts to success (None: not open within MAX_ATTEMPTS) and whether it is a pull door."""
    results: list[tuple[int | None, bool]] = []
    for seed in seeds:
        env.reset(seed=seed)
        outcome = None
        for attempt in range(1, MAX_ATTEMPTS + 1):
            _, _, terminated, _, _ = env.step(controller(env))
            if terminated:
                outcome = attempt
                break
        results.append((outcome, env.door.pull))
    return results


def summary(name: str, results: list[tuple[int | None, bool]]) -> str:
    steps = [r for r, _ in results if r is not None]
    rate = len(steps) / len(results)
    line = f"{name:<30} success within {MAX_ATTEMPTS}: {len(steps):>3}/{len(results):<3} ({rate:.2f})"
    if not steps:
        return line + "  mean attempts of successes: n/a"
    by_kind = {
        kind: [r for r, pull in results if r is not None and pull == (kind == "pull")] for kind in ("pull", "push")
    }
    kinds = ", ".join(f"{kind} {np.mean(v):.2f}" for kind, v in by_kind.items() if v)
    return line + f"  mean attempts of successes: {np.mean(steps):5.2f} (min {min(steps)}, max {max(steps)}; {kinds})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--doors", type=int, default=100, help="doors for the expert")
    parser.add_argument("--greedy-doors", type=int, default=40, help="doors for the greedy lookahead (slower)")
    parser.add_argument("--random-doors", type=int, default=100)
    parser.add_argument("--speed-attempts", type=int, default=60)
    parser.add_argument("--num-points", type=int, default=1200)
    parser.add_argument("--first-seed", type=int, default=500_000)
    args = parser.parse_args()
    first = args.first_seed
    env = AmbiguousDoorEnv(num_points=args.num_points)

    expert = run_episodes(env, AmbiguousDoorEnv.expert_action, range(first, first + args.doors))
    print(summary("expert", expert), flush=True)

    greedy_seeds = range(first, first + args.greedy_doors)
    greedy = run_episodes(env, AmbiguousDoorEnv.greedy_lookahead_action, greedy_seeds)
    print(summary("greedy lookahead", greedy), flush=True)
    expert_same = expert[: args.greedy_doors]
    print(summary("expert on the greedy's doors", expert_same), flush=True)

    rng = np.random.default_rng(0)
    space = env.action_space
    random = run_episodes(
        env, lambda _: rng.uniform(space.low, space.high).astype(np.float32), range(first, first + args.random_doors)
    )
    print(summary("uniform random actions", random), flush=True)

    env.reset(seed=first)
    start_cpu, start_wall = time.process_time(), time.perf_counter()
    for attempt in range(args.speed_attempts):
        _, _, terminated, _, _ = env.step(env.expert_action())
        if terminated:
            env.reset(seed=first + attempt + 1)  # resets are included here (a lower bound on attempts/s)
    cpu_s, wall_s = time.process_time() - start_cpu, time.perf_counter() - start_wall
    print(
        f"speed at N={args.num_points}: {args.speed_attempts / cpu_s:.1f} attempts per CPU-second "
        f"({args.speed_attempts / wall_s:.1f} per wall-second on this machine, resets included)"
    )
    env.close()


if __name__ == "__main__":
    main()
