"""Success rates of the expert and of uniform random actions per SCOUT task, with the seeds of tests/test_envs.py
(expert: seeds 0-99, one attempt; the door, whose state persists: within its 20-attempt limit. Random: one
attempt on seeds 1000-1099, actions from `action_space` seeded 0). These are the figures in docs/tasks.md and
behind the bounds of `test_random_actions_rarely_succeed`.

Usage: MUJOCO_GL=egl python benchmarks/task_success_rates.py [--episodes 100] [--num-points 400] [--tasks ...]
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym

import lerobot_scout.envs as scout_envs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--num-points", type=int, default=400, help="as in tests/test_envs.py")
    parser.add_argument("--tasks", nargs="*", default=list(scout_envs.TASKS))
    args = parser.parse_args()
    print(f"{'task':<20} {'expert':>14} {'random (1 attempt)':>20}")
    for task in args.tasks:
        env = gym.make(f"{scout_envs.NAMESPACE}/{task}", num_points=args.num_points)
        expert = 0
        for seed in range(args.episodes):
            env.reset(seed=seed)
            for _ in range(scout_envs.MAX_ATTEMPTS if env.unwrapped.keeps_state else 1):
                _, _, terminated, truncated, info = env.step(env.unwrapped.expert_action())
                if terminated or truncated:
                    break
            expert += info["is_success"]
        env.action_space.seed(0)
        random = 0
        for seed in range(args.episodes):
            env.reset(seed=1000 + seed)
            random += env.step(env.action_space.sample())[4]["is_success"]
        env.close()
        print(f"{task:<20} {expert:>6} / {args.episodes:<5} {random:>10} / {args.episodes}", flush=True)


if __name__ == "__main__":
    main()
