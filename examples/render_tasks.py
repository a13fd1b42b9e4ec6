"""Render one picture per SCOUT task (the scene after one expert attempt, with the executed action's marker, the
attempt number and the success tint that `render()` draws) into docs/images/<task>.png.

Usage: MUJOCO_GL=egl python examples/render_tasks.py [--out-dir docs/images] [--seed 0] [--tasks PickBar-v1 ...]
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import imageio.v3 as iio

import lerobot_scout.envs as scout_envs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=Path(__file__).resolve().parents[1] / "docs" / "images")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tasks", nargs="*", default=list(scout_envs.TASKS))
    args = parser.parse_args()
    args.out_dir.mkdir(parents=True, exist_ok=True)
    for task in args.tasks:
        env = gym.make(f"{scout_envs.NAMESPACE}/{task}")
        env.reset(seed=args.seed)
        env.step(env.unwrapped.expert_action())  # show the outcome of a successful (or, door: first) attempt
        path = args.out_dir / f"{task.rsplit('-v', 1)[0].lower()}.png"  # the name stays across versions
        iio.imwrite(path, env.render())
        env.close()
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
