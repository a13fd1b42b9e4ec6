"""The main job: generate a dataset, meta-train SCOUT with `lerobot-train`, evaluate with `lerobot-eval`.

    python examples/main_job.py                  # the embedded default (Pick Bar, about 20 minutes on 2 cores)
    python examples/main_job.py --help

Stages, each a stock CLI in a subprocess: `scout-generate` writes a LeRobotDataset of Pick Bar episodes that
mix informative random failures with expert attempts; `lerobot-train --policy.type=scout` meta-trains the CPU
preset; `lerobot-eval` evaluates the checkpoint twice on the same seeds, with adaptation and with
`--policy.adapt_belief=false` (q kept at q0). The envs reward 0 for a successful attempt and -1 for a failed
one, so `sum_reward` in `eval_info.json` gives the attempts to success; an episode that fails all 20 attempts
counts as 20 (censored at the limit). The table shows mean +- standard error and a two-sided Mann-Whitney U test.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from datetime import datetime
from pathlib import Path

import numpy as np
from scipy.stats import mannwhitneyu

from lerobot_scout.envs import MAX_ATTEMPTS, TASKS


def run(stage: str, command: list[str], log: Path, timings: dict[str, float]) -> None:
    print(f"\n== {stage}: {' '.join(command)}\n   (log: {log})", flush=True)
    start = time.perf_counter()
    with log.open("w") as handle:
        result = subprocess.run(command, stdout=handle, stderr=subprocess.STDOUT,
                                env={**os.environ, "HF_HUB_OFFLINE": "1", "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
                                     "WANDB_MODE": "disabled"})
    timings[stage] = time.perf_counter() - start
    if result.returncode != 0:
        tail = "\n".join(log.read_text().splitlines()[-40:])
        sys.exit(f"{stage} failed (exit {result.returncode}); last lines of {log}:\n{tail}")
    print(f"   done in {timings[stage]:.0f} s", flush=True)


def attempts_to_success(eval_dir: Path) -> tuple[np.ndarray, np.ndarray]:
    info = json.loads((eval_dir / "eval_info.json").read_text())
    metrics = info["per_task"][0]["metrics"]
    successes = np.array(metrics["successes"], dtype=bool)
    attempts = np.where(successes, 1 - np.array(metrics["sum_rewards"]), MAX_ATTEMPTS)
    return attempts.astype(float), successes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="PickBar-v0", choices=sorted(TASKS))
    parser.add_argument("--workdir", type=Path, default=None, help="new folder (default outputs/main_job/<time>)")
    parser.add_argument("--episodes", type=int, default=600, help="training episodes to generate")
    parser.add_argument("--attempts", type=int, default=10, help="attempts (frames) per training episode")
    parser.add_argument("--expert-fraction", type=float, default=0.3)
    parser.add_argument("--num-points", type=int, default=256)
    parser.add_argument("--history-length", type=int, default=4, help="attempts of history per training sample")
    parser.add_argument("--steps", type=int, default=1000, help="meta-training steps")
    parser.add_argument("--batch-size", type=int, default=16)
    parser.add_argument("--eval-episodes", type=int, default=200)
    parser.add_argument("--eval-batch-size", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()

    workdir = args.workdir or Path("outputs/main_job") / datetime.now().strftime("%Y%m%d-%H%M%S")
    workdir.mkdir(parents=True, exist_ok=False)
    env_type = TASKS[args.task][1]
    dataset = workdir / "dataset"
    train_dir = workdir / "train"
    timings: dict[str, float] = {}
    print(f"main job in {workdir}: {args.task}, {args.episodes} episodes x {args.attempts} attempts, "
          f"{args.steps} meta-training steps, {args.eval_episodes} eval episodes per variant")

    run("generate", ["scout-generate", "--task", args.task, "--root", str(dataset), "--episodes", str(args.episodes),
                     "--attempts", str(args.attempts), "--expert-fraction", str(args.expert_fraction),
                     "--seed", str(args.seed), "--num-points", str(args.num_points), "--workers", str(args.workers)],
        workdir / "generate.log", timings)
    run("train", ["lerobot-train", "--policy.type=scout", "--policy.preset=cpu", f"--policy.num_points={args.num_points}",
                  f"--policy.history_length={args.history_length}", "--policy.device=cpu", "--policy.push_to_hub=false", f"--dataset.repo_id=local/{env_type}",
                  f"--dataset.root={dataset}", f"--steps={args.steps}", f"--save_freq={args.steps}", "--log_freq=100",
                  f"--batch_size={args.batch_size}", f"--num_workers={args.workers}", f"--seed={args.seed}",
                  f"--output_dir={train_dir}"],
        workdir / "train.log", timings)
    checkpoint = train_dir / "checkpoints" / "last" / "pretrained_model"
    results = {}
    for name, overrides in (("SCOUT (adapted q)", []), ("same checkpoint, q = q0", ["--policy.adapt_belief=false"])):
        out = workdir / ("eval_adapted" if not overrides else "eval_q0")
        run(f"eval {name}", ["lerobot-eval", f"--policy.path={checkpoint}", f"--env.type={env_type}",
                             f"--env.num_points={args.num_points}", f"--eval.n_episodes={args.eval_episodes}",
                             f"--eval.batch_size={args.eval_batch_size}", "--policy.device=cpu",
                             f"--seed={args.seed + 1000}", f"--output_dir={out}", *overrides],
            out.with_suffix(".log"), timings)
        results[name] = attempts_to_success(out)

    print(f"\nAttempts to success on {args.task} ({args.eval_episodes} episodes each, failures counted as {MAX_ATTEMPTS}):")
    print(f"{'policy':<26} {'mean attempts':>14} {'std err':>8} {'success %':>10}")
    for name, (attempts, successes) in results.items():
        stderr = attempts.std(ddof=1) / np.sqrt(len(attempts))
        print(f"{name:<26} {attempts.mean():>14.2f} {stderr:>8.2f} {100 * successes.mean():>10.1f}")
    (adapted, _), (frozen, _) = results.values()
    test = mannwhitneyu(adapted, frozen, alternative="two-sided")
    print(f"Mann-Whitney U (two-sided): U = {test.statistic:.0f}, p = {test.pvalue:.3g}")
    print("\nStage timings: " + ", ".join(f"{k} {v:.0f} s" for k, v in timings.items())
          + f"; total {sum(timings.values()) / 60:.1f} min")


if __name__ == "__main__":
    main()
