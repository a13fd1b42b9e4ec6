"""Attempts per second of each SCOUT task in one process, point-cloud rendering included (one env step = one
attempt; resets are timed separately and not counted as attempts). Two figures: per wall-clock second, and per
CPU second of this process (`time.process_time`, all its threads), which is what one core gives and is less
distorted when the machine is shared. Target (issue 8): >= 40 attempts per second per core at N = 1200.

Usage: MUJOCO_GL=egl python benchmarks/env_attempts_per_second.py [--attempts 50] [--num-points 1200]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym

import lerobot_scout.envs as scout_envs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--attempts", type=int, default=50, help="attempts per task (random actions)")
    parser.add_argument("--num-points", type=int, default=1200)
    parser.add_argument("--tasks", nargs="*", default=list(scout_envs.TASKS))
    args = parser.parse_args()
    print(f"{'task':<20} {'attempts/s':>10} {'attempts/CPU-s':>14} {'ms/attempt':>11} {'ms/reset':>9}")
    for task in args.tasks:
        env = gym.make(f"{scout_envs.NAMESPACE}/{task}", num_points=args.num_points)
        env.action_space.seed(0)
        env.reset(seed=0)  # warm-up: model compilation, GL contexts
        attempt_s = reset_s = attempt_cpu_s = 0.0
        num_resets = 0
        for attempt in range(args.attempts):
            if attempt % scout_envs.MAX_ATTEMPTS == 0:
                start = time.perf_counter()
                env.reset(seed=attempt)
                reset_s += time.perf_counter() - start
                num_resets += 1
            action = env.action_space.sample()
            start, start_cpu = time.perf_counter(), time.process_time()
            env.step(action)
            attempt_s += time.perf_counter() - start
            attempt_cpu_s += time.process_time() - start_cpu
        env.close()
        print(
            f"{task:<20} {args.attempts / attempt_s:>10.1f} {args.attempts / attempt_cpu_s:>14.1f} "
            f"{1e3 * attempt_s / args.attempts:>11.1f} "
            f"{1e3 * reset_s / num_resets:>9.1f}"
        )


if __name__ == "__main__":
    main()
