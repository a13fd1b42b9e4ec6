"""Blind solutions of the two-mode tasks (Open Box, Turn Faucet): per instance, a dense search (a grid over the
action box plus uniform random actions plus the audit's blind action) for one action that succeeds in both
modes. Physics only (`judge_attempt`, no point clouds). Issue 8 asks for at most 1 % of instances with one.

Usage: MUJOCO_GL=egl python benchmarks/blind_solutions.py [--instances 50] [--grid 10] [--random 1000] [--seed 0]
           [--env-types scout_open_box scout_turn_faucet]
(the default searches 10^3 + 1000 + 1 = 2001 actions per instance; ~20 min per task on one core)
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import numpy as np

import lerobot_scout.envs as scout_envs
from lerobot_scout.envs.finger_push import blind_search_actions, both_mode_actions

TWO_MODE_ENV_TYPES = ("scout_open_box", "scout_turn_faucet")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--instances", type=int, default=50)
    parser.add_argument("--grid", type=int, default=10, help="grid points per action axis")
    parser.add_argument("--random", type=int, default=1000, help="uniform random actions per instance")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random actions; instances are seeds 0..")
    parser.add_argument("--env-types", nargs="*", default=list(TWO_MODE_ENV_TYPES), choices=TWO_MODE_ENV_TYPES)
    args = parser.parse_args()
    tasks = [task for task, (_, env_type) in scout_envs.TASKS.items() if env_type in args.env_types]
    for task in tasks:
        env = gym.make(f"{scout_envs.NAMESPACE}/{task}", num_points=16).unwrapped
        rng = np.random.default_rng(args.seed)
        start = time.perf_counter()
        with_blind, actions_per_instance = [], 0
        for instance in range(args.instances):
            env.reset(seed=instance)
            actions = blind_search_actions(env, rng, args.grid, args.random)
            actions_per_instance = len(actions)
            if len(both_mode_actions(env, instance, actions)):
                with_blind.append(instance)
        env.close()
        print(f"{task}: {len(with_blind)} of {args.instances} instances "
              f"({100.0 * len(with_blind) / args.instances:.1f} %) have an action that succeeds in both modes "
              f"({actions_per_instance} actions searched per instance; instances with one: {with_blind}; "
              f"{time.perf_counter() - start:.0f} s)", flush=True)


if __name__ == "__main__":
    main()
