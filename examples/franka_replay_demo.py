"""Run a SCOUT checkpoint closed loop on recorded Franka attempts with the stock `lerobot-eval`, then print attempts
to success per centre of mass and the paper's belief probe.

    MUJOCO_GL=egl python examples/franka_replay_demo.py \
        --policy-path outputs/main_job/<time>/train/checkpoints/last/pretrained_model

Stages: `lerobot-eval --env.type=scout_franka` in nearest-replay mode on the recording (default: the shipped
`examples/recordings/pick_bar_franka`, a grid of grasps along one bar for five centres of mass), `--rollouts-per-com`
rollouts per centre of mass, at most `--max-attempts` attempts each; every attempt is logged by the env. Attempts are
counted from those per-attempt records (`info["is_success"]`), not from `sum_reward`. Then q at each attempt is
recomputed from the logged observations with the same checkpoint, and a linear probe (ridge, leave-one-out) reads
the normalised centre of mass (offset / half the bar's visible length) from q; R^2 per attempt index is printed.
A command farther than `--tolerance-m` from every recorded grasp of its instance stops the run with an error that
names the distance (the recording cannot say what that grasp would have done).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from datetime import datetime
from pathlib import Path

import numpy as np

from lerobot_scout.benchmark.agents import checkpoint_summary
from lerobot_scout.robots.scout_franka.env_scout_franka import read_attempt_log
from lerobot_scout.robots.scout_franka.replay import load_recording
from lerobot_scout.robots.scout_franka.report import (attempts_by_hidden_value, belief_trajectories,
                                                     normalised_hidden_value, probe_by_attempt)

SAMPLE = Path(__file__).resolve().parent / "recordings" / "pick_bar_franka"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policy-path", type=Path, required=True, help="a SCOUT checkpoint (pretrained_model folder)")
    parser.add_argument("--recording", type=Path, default=SAMPLE)
    parser.add_argument("--rollouts-per-com", type=int, default=2)
    parser.add_argument("--max-attempts", type=int, default=10)
    parser.add_argument("--tolerance-m", type=float, default=0.03)
    parser.add_argument("--seed", type=int, default=0, help="first eval seed (rollout i serves recorded episode "
                        "(seed + i) mod episodes)")
    parser.add_argument("--output-dir", type=Path, default=None, help="new folder (default outputs/franka_demo/<time>)")
    args = parser.parse_args()
    num_points = checkpoint_summary(args.policy_path)["num_points"]
    _, recorded = load_recording(args.recording)
    n_episodes = args.rollouts_per_com * len(recorded)
    out = args.output_dir or Path("outputs/franka_demo") / datetime.now().strftime("%Y%m%d-%H%M%S")
    log_dir = out / "attempts"
    command = [str(Path(sys.executable).parent / "lerobot-eval"), f"--policy.path={args.policy_path}",
               "--env.type=scout_franka", f"--env.robot.recording_dir={args.recording}",
               f"--env.robot.num_points={num_points}", "--env.robot.replay_mode=nearest",
               f"--env.robot.nearest_tolerance_m={args.tolerance_m}", f"--env.max_attempts={args.max_attempts}",
               f"--env.attempt_log_dir={log_dir}", f"--eval.n_episodes={n_episodes}",
               f"--eval.batch_size={len(recorded)}", f"--seed={args.seed}", "--policy.device=cpu",
               f"--output_dir={out / 'eval'}"]
    print("$ " + " ".join(command), flush=True)
    result = subprocess.run(command, env={**os.environ, "HF_HUB_OFFLINE": "1"}, capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit(f"lerobot-eval failed:\n{result.stderr[-4000:]}")

    records = read_attempt_log(log_dir)
    print(f"\nAttempts to success per centre of mass ({args.rollouts_per_com} rollouts each, at most "
          f"{args.max_attempts} attempts; a failure counts as {args.max_attempts}):")
    print(f"{'CoM offset (m)':>15} {'normalised':>11} {'mean attempts':>14} {'std err':>8} {'success %':>10}")
    scenes = {round(float(r.episode.hidden_param[0]), 6): r.episode.environment_state[0, 0] for r in recorded}
    for value, (attempts, successes) in attempts_by_hidden_value(records, args.max_attempts).items():
        stderr = attempts.std(ddof=1) / np.sqrt(len(attempts)) if len(attempts) > 1 else float("nan")
        print(f"{value:>15.3f} {normalised_hidden_value(scenes[value], value):>11.2f} {attempts.mean():>14.2f} "
              f"{stderr:>8.2f} {100 * successes.mean():>10.1f}")
    all_attempts = np.concatenate([a for a, _ in attempts_by_hidden_value(records, args.max_attempts).values()])
    print(f"{'all':>15} {'':>11} {all_attempts.mean():>14.2f}")

    seeds = [r.seed for r in records]
    trajectories = belief_trajectories(args.policy_path, log_dir, seeds, num_points)
    targets = {r.seed: normalised_hidden_value(scenes[round(float(r.hidden_param), 6)], r.hidden_param)
               for r in records}
    print("\nBelief probe: linear (ridge) probe from q to the normalised centre of mass, leave-one-out R^2")
    print(f"{'attempt':>8} {'episodes':>9} {'R^2':>7}")
    for attempt, episodes, r2 in probe_by_attempt(trajectories, targets):
        print(f"{attempt:>8} {episodes:>9} {r2:>7.2f}")


if __name__ == "__main__":
    main()
