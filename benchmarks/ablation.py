"""SCOUT ablations through the benchmark harness: each issue-13 change undone alone, mean attempts counted exactly.

    MUJOCO_GL=egl python benchmarks/ablation.py --task PickBar --variants defaults,aux_dynamics_loss,q0 \
        --out benchmarks/results/ablation
    python benchmarks/ablation.py --table benchmarks/results/ablation      # the markdown table, from the files

A variant is the defaults with one change: its dataset options (`scout-generate` flags), its `lerobot-train`
policy flags, or its evaluation overrides (`select_action` settings of the same checkpoint). Each variant trains
with the harness's stock `lerobot-train` command (`training_command`) on the harness's dataset sizes, and is
evaluated by the harness's `evaluate` (LeRobot's vector env, exact counting) on the harness's held-out seeds,
disjoint from every training seed. Resumable: a finished variant is `OUT/<task>/<variant>.json` (per-episode
seeds, attempts, successes, the command and checkpoint hash) and is skipped on a rerun; datasets and trainings
live under `outputs/ablation/<dataset variant>/` in the harness's layout and are reused by the variants that
share them. `--seeds validation` evaluates on the harness's validation seeds instead (disjoint from the evaluation
and training seeds): a test-time setting chosen there is not fitted to the reported figures.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import sys
import time
from pathlib import Path

from lerobot_scout.benchmark.harness import (Sizes, canonical_task, dataset_path, evaluate, evaluation_seeds,
                                             file_sha256, generate_command, run_logged, training_command,
                                             training_env_seeds, validation_seeds, versions, write_json_atomic)
from lerobot_scout.benchmark.statistics import compare, mean_and_standard_error
from lerobot_scout.envs import MAX_ATTEMPTS
from lerobot_scout.headless import prepare_headless_run

# name -> (what it undoes, dataset flags, lerobot-train policy flags, evaluation overrides)
VARIANTS: dict[str, tuple[str, dict[str, str], dict[str, str], dict]] = {
    "defaults": ("nothing: every change of issue 13", {}, {}, {}),
    "q0": ("adaptation: the same checkpoint with q kept at q0", {}, {}, {"adapt_belief": False}),
    "aux_dynamics_loss": ("the paper's objective: the auxiliary dynamics term back at weight 1", {},
                          {"dynamics_loss_weight": "1.0"}, {}),
    "mean_inner_loss": ("the inner loss summed over latent dims: the old mean (inner_lr / d_z)", {},
                        {"inner_lr": "0.03125"}, {}),
    "history_4": ("full histories: trained on 4 attempts of history (inference window 4 too)", {},
                  {"history_length": "4"}, {}),
    "old_data": ("the data fixes: fixed-length episodes, no near misses, expert fraction 0.3",
                 {"--expert-fraction": "0.3", "--near-miss-fraction": "0", "--keep-frames-after-success": ""},
                 {}, {}),
    "argmax": ("sampling at test time: the heaviest component instead", {}, {}, {"action_selection": "argmax"}),
    # Not undoing a change but trying one that may close the gap further (issue 13, "what else").
    "learned_inner_lr": ("(tried) a learned step size per belief dim (Meta-SGD) instead of one alpha", {},
                         {"learn_inner_lr": "true"}, {}),
    "train_steps_3000": ("(tried) 3000 lerobot-train steps instead of 1000", {}, {}, {}),
    "dagger": ("(tried) a DAgger round: + 300 expert-labelled episodes of the defaults checkpoint's own attempts",
               {"--policy": "{defaults_checkpoint}", "--policy-episodes": "300"}, {}, {}),
}
# The q0 ablation of the DAgger checkpoint (the same dataset, so its training is reused): where that checkpoint is
# the shipped one (benchmarks/paper_targets.py pairs it by hash).
VARIANTS["dagger_q0"] = ("adaptation, for the DAgger checkpoint: the same checkpoint with q kept at q0",
                         VARIANTS["dagger"][1], {}, {"adapt_belief": False})
# Variants that change the training length (lerobot-train --steps), not a policy flag.
TRAINING_STEPS = {"train_steps_3000": 3000}
WORK = Path("outputs/ablation")


def variant_work_dir(dataset_flags: dict[str, str]) -> Path:
    """A harness-style folder per dataset variant: its dataset is `<dir>/datasets/<task>` (`dataset_path`). A
    checkpoint in the flags (DAgger) is named by its hash, so another checkpoint never reuses the dataset."""
    if not dataset_flags:
        return WORK / "defaults"

    def part(flag: str, value: str) -> str:
        if flag == "--policy":
            return "policy" + file_sha256(Path(value) / "model.safetensors")[:8]
        return f"{flag.strip('-')}{value}".replace(".", "p")

    return WORK / "_".join(part(k, v) for k, v in sorted(dataset_flags.items()))


def resolve_dataset_flags(dataset_flags: dict[str, str], defaults_checkpoint: Path | None) -> dict[str, str]:
    """The variant's flags with `{defaults_checkpoint}` filled in (DAgger acts with the defaults checkpoint)."""
    if any("{defaults_checkpoint}" in value for value in dataset_flags.values()) and defaults_checkpoint is None:
        raise SystemExit("ablation.py: this variant rolls out the defaults checkpoint: give --defaults-checkpoint")
    return {k: v.replace("{defaults_checkpoint}", str(defaults_checkpoint)) for k, v in dataset_flags.items()}


def ensure_dataset(task: str, sizes: Sizes, dataset_flags: dict[str, str]) -> Path:
    out = variant_work_dir(dataset_flags)
    root = dataset_path(out, task)
    if (root / "meta" / "info.json").exists():  # scout-generate moves only a complete dataset into place
        return out
    extra = [part for flag, value in dataset_flags.items() for part in (flag, value) if part]
    root.parent.mkdir(parents=True, exist_ok=True)
    run_logged(generate_command(task, root, sizes, extra), root.with_name(root.name + ".log"),
               what=f"dataset {root}")
    return out


def ensure_checkpoint(task: str, sizes: Sizes, out: Path, policy_flags: dict[str, str]) -> tuple[Path, list]:
    name = "defaults" if not policy_flags else "_".join(f"{k}{v}".replace(".", "p") for k, v in sorted(policy_flags.items()))
    if sizes.train_steps != Sizes().train_steps:
        name += f"_steps{sizes.train_steps}"
    train_dir = out / "train" / task / name
    checkpoint = train_dir / "checkpoints" / "last" / "pretrained_model"
    command = training_command(out, task, "scout", sizes, train_dir, policy_overrides=policy_flags)
    if not (checkpoint / "model.safetensors").exists():
        shutil.rmtree(train_dir, ignore_errors=True)  # an unfinished training starts again (a new folder)
        train_dir.parent.mkdir(parents=True, exist_ok=True)
        run_logged(command, train_dir.with_name(train_dir.name + ".log"), what=f"training {train_dir}")
    return checkpoint, command


def run_variant(task: str, variant: str, sizes: Sizes, out: Path, defaults_checkpoint: Path | None = None,
                seeds_kind: str = "evaluation") -> dict:
    result_file = out / task / f"{variant}.json"
    if result_file.exists():
        return json.loads(result_file.read_text())
    undoes, dataset_flags, policy_flags, overrides = VARIANTS[variant]
    dataset_flags = resolve_dataset_flags(dataset_flags, defaults_checkpoint)
    if variant in TRAINING_STEPS:  # the evaluation seeds do not depend on the training length
        sizes = dataclasses.replace(sizes, train_steps=TRAINING_STEPS[variant])
    start = time.perf_counter()
    if defaults_checkpoint is not None and not dataset_flags and not policy_flags and variant not in TRAINING_STEPS:
        # A checkpoint trained at the defaults elsewhere (the main job's: same dataset sizes and seed, same
        # training settings); the command that trained it is its own train_config.json.
        checkpoint = defaults_checkpoint
        command = [f"see {checkpoint / 'train_config.json'}"]
    else:
        checkpoint, command = ensure_checkpoint(task, sizes, ensure_dataset(task, sizes, dataset_flags), policy_flags)
    seeds = validation_seeds(sizes) if seeds_kind == "validation" else evaluation_seeds(sizes)
    extra_episodes = int(dataset_flags.get("--policy-episodes", 0))  # on-policy episodes after the scripted ones
    overlap = set(seeds) & training_env_seeds(sizes.seed, sizes.dataset_episodes + extra_episodes)
    if overlap:
        raise SystemExit(f"ablation.py: evaluation seeds {sorted(overlap)} are training episodes' env seeds")
    result = evaluate(task, "scout", sizes, seeds, checkpoint, overrides or None, progress=True)
    result.update({"task": task, "variant": variant, "seeds_kind": seeds_kind, "undoes": undoes,
                   "dataset_flags": dataset_flags,
                   "policy_flags": policy_flags, "eval_overrides": overrides, "train_command": command,
                   "checkpoint": str(checkpoint), "checkpoint_sha256": file_sha256(checkpoint / "model.safetensors"),
                   "sizes": dataclasses.asdict(sizes), "versions": versions(),
                   "wall_seconds": time.perf_counter() - start})
    write_json_atomic(result_file, result)
    return result


def table(out: Path) -> str:
    """Markdown: per task, every finished variant's mean +- s.e. and its Mann-Whitney test against `defaults`."""
    lines = ["| task | variant | undoes | mean attempts | std err | success within 20 (%) | vs defaults: p |",
             "|---|---|---|---|---|---|---|"]
    for task_dir in sorted(p for p in out.iterdir() if p.is_dir()):
        results = {p.stem: json.loads(p.read_text()) for p in sorted(task_dir.glob("*.json"))}
        base = results.get("defaults")
        for variant in [v for v in VARIANTS if v in results]:
            result = results[variant]
            mean, error = mean_and_standard_error(result["attempts"])
            success = 100 * sum(result["successes"]) / len(result["successes"])
            p = "" if base is None or variant == "defaults" else \
                f"{compare(task_dir.name, variant, base['attempts'], result['attempts']).p_value:.2g}"
            lines.append(f"| {task_dir.name} | `{variant}` | {result['undoes']} | {mean:.2f} | {error:.2f} | "
                         f"{success:.1f} | {p} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="PickBar")
    parser.add_argument("--variants", default=",".join(VARIANTS), help=f"comma-separated of {', '.join(VARIANTS)}")
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results/ablation"))
    parser.add_argument("--eval-episodes", type=int, default=200)
    parser.add_argument("--table", type=Path, metavar="OUT", help="print the table of OUT's finished variants")
    parser.add_argument("--seeds", choices=("evaluation", "validation"), default="evaluation",
                        help="the harness's held-out evaluation seeds, or its validation seeds (disjoint from them: "
                             "for choosing a setting without fitting it to the reported figures; use another --out)")
    parser.add_argument("--defaults-checkpoint", type=Path, default=None,
                        help="a pretrained_model trained at the defaults (e.g. the main job's): the variants that "
                             "change no data or training flag evaluate it instead of training again")
    args = parser.parse_args()
    if args.table is not None:
        print(table(args.table))
        return
    variants = args.variants.split(",")
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown:
        parser.error(f"unknown variant(s) {unknown}; valid: {', '.join(VARIANTS)}")
    prepare_headless_run()
    task = canonical_task(args.task)
    sizes = Sizes(eval_episodes=args.eval_episodes)
    for variant in variants:
        print(f"== {task} / {variant}: {VARIANTS[variant][0]}", flush=True)
        result = run_variant(task, variant, sizes, args.out, args.defaults_checkpoint, args.seeds)
        mean, error = mean_and_standard_error(result["attempts"])
        print(f"   {mean:.2f} +- {error:.2f} attempts over {len(result['attempts'])} episodes "
              f"(failures count {MAX_ATTEMPTS})", flush=True)
    print(table(args.out))


if __name__ == "__main__":
    sys.exit(main())
