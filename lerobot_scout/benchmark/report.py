"""The report, regenerated from the cell files only: `results.json`, `report.csv`, `report.md` and PNG plots.

- Table 1 layout (paper): mean attempts to success +- standard error per task (columns) and method (rows), the
  normalised score in the last column, best in bold among the methods that are not references (expert and
  oracle are references: the privileged check and the physical limit);
- success within `MAX_ATTEMPTS` attempts;
- SCOUT against every other method on every task: Mann-Whitney U, raw and Holm-adjusted p, P_sup
  (`statistics.py`);
- the door in Table 2 layout: success rate within the limit and mean attempts of the successful episodes, SCOUT
  with 1 and with 5 adaptation steps;
- an OOD folder (`--ood`): mean attempts per hidden-range segment R1..R5, trained and held-out averages;
- the compute: the finished cells' evaluation time plus the trainings this folder ran for them (from the
  `lerobot-train` logs), per method and in total;
- `bars.png` (mean +- s.e. per task and method) and `cdf.png` (attempts-to-success CDF per task).

`readme_table(results)` renders the markdown table that the README shows, from `results.json`.
"""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path
from typing import Any

import numpy as np

from lerobot_scout.benchmark import statistics
from lerobot_scout.benchmark.harness import (DOOR_ENV_TYPE, METHODS, OOD_SEGMENT_COUNT, OOD_TRAINING_SEGMENTS,
                                             read_cell, training_log_seconds)
from lerobot_scout.envs import MAX_ATTEMPTS, TASKS

REFERENCE_METHODS = ("expert", "oracle")
METHOD_LABELS = {"scout": "SCOUT", "raw_gmm": "Raw GMM", "history_gmm": "History-cond. GMM", "pearl": "PEARL",
                 "expert": "Expert (privileged)", "random": "Random", "oracle": "Oracle (physical limit)"}


def task_label(task: str) -> str:
    """`PickBar-v1` -> `Pick Bar`."""
    return re.sub(r"(?<=[a-z])(?=[A-Z])", " ", task.rsplit("-v", 1)[0])


def is_door(task: str) -> bool:
    return TASKS[task][1] == DOOR_ENV_TYPE


def _summary(attempts: list[int], successes: list[bool]) -> dict[str, Any]:
    mean, error = statistics.mean_and_standard_error(attempts)
    successful = [a for a, s in zip(attempts, successes) if s]
    return {"n": len(attempts), "mean_attempts": mean, "standard_error": error,
            "median_attempts": float(np.median(attempts)), "success_rate": float(np.mean(successes)),
            "mean_attempts_successful": float(np.mean(successful)) if successful else float("nan")}


def _segment_summaries(cell: dict[str, Any]) -> dict[str, dict[str, Any]]:
    summaries = {}
    for segment in sorted(set(cell["segments"])):
        picked = [j for j, s in enumerate(cell["segments"]) if s == segment]
        summaries[f"R{segment}"] = _summary([cell["attempts"][j] for j in picked],
                                            [cell["successes"][j] for j in picked])
    return summaries


def collect(out: Path, tasks: list[str], methods: list[str]) -> dict[str, Any]:
    """Everything the report shows, computed from DIR/cells (missing cells are listed as missing)."""
    out = Path(out)
    protocol = json.loads((out / "benchmark.json").read_text())
    cells: dict[str, dict[str, Any]] = {}
    raw: dict[str, dict[str, list[int]]] = {}
    for task in tasks:
        for method in methods:
            cell = read_cell(out, task, method)
            entry: dict[str, Any]
            if cell is None:
                entry = {"status": "missing"}
            elif cell["status"] != "done":
                entry = {"status": cell["status"], "error": cell.get("error", "")}
            else:
                entry = {"status": "done", **_summary(cell["attempts"], cell["successes"]),
                         "wall_seconds": cell["wall_seconds"], "eval_seconds": cell["eval_seconds"],
                         "checkpoint_sha256": cell.get("checkpoint_sha256")}
                if str(cell.get("checkpoint", "")).startswith("train/"):  # trained by this folder's harness
                    entry["train_seconds"] = training_log_seconds(out / "train" / task / f"{method}.log")
                if "agent_seconds_per_attempt" in cell:
                    entry["agent_seconds_per_attempt"] = cell["agent_seconds_per_attempt"]
                for name, variant in cell.get("variants", {}).items():
                    entry[name] = _summary(variant["attempts"], variant["successes"])
                if "adaptation_steps" in cell:
                    entry["adaptation_steps"] = cell["adaptation_steps"]
                if "segments" in cell:  # the OOD split: one summary per segment R1..R5
                    entry["segments"] = _segment_summaries(cell)
                raw.setdefault(task, {})[method] = cell["attempts"]
            cells.setdefault(task, {})[method] = entry
    table_tasks = [t for t in tasks if not is_door(t)]
    means = {m: {t: cells[t][m]["mean_attempts"] for t in table_tasks if cells[t][m]["status"] == "done"}
             for m in methods}
    scores = (statistics.normalised_scores({m: v for m, v in means.items() if v}, "scout")
              if means.get("scout") else {})
    comparisons = []
    for task in tasks:
        if "scout" not in raw.get(task, {}):
            continue
        for method in methods:
            if method != "scout" and method in raw[task]:
                comparisons.append(statistics.compare(task, method, raw[task]["scout"], raw[task][method]))
    statistics.adjust_family(comparisons)
    return {"protocol": protocol, "tasks": tasks, "methods": methods, "max_attempts": MAX_ATTEMPTS, "cells": cells,
            "normalised_score": scores, "comparisons": [c.__dict__ for c in comparisons]}


def _fmt(value: float, digits: int = 2) -> str:
    return "-" if value is None or not np.isfinite(value) else f"{value:.{digits}f}"


def _best_per_task(results: dict[str, Any], tasks: list[str]) -> dict[str, float]:
    best = {}
    for task in tasks:
        values = [e["mean_attempts"] for m, e in results["cells"][task].items()
                  if e["status"] == "done" and m not in REFERENCE_METHODS]
        if values:
            best[task] = min(values)
    return best


def table1_markdown(results: dict[str, Any]) -> str:
    """Paper Table 1 layout (ISE tasks): mean +- s.e. attempts, normalised score, best in bold."""
    tasks = [t for t in results["tasks"] if not is_door(t)]
    if not tasks:
        return ""
    best = _best_per_task(results, tasks)
    scores = results["normalised_score"]
    best_score = min((v for m, v in scores.items() if m not in REFERENCE_METHODS), default=None)
    lines = ["| Method | " + " | ".join(task_label(t) for t in tasks) + " | All (normalised) |",
             "|---" * (len(tasks) + 2) + "|"]
    for method in results["methods"]:
        row = [METHOD_LABELS.get(method, method)]
        for task in tasks:
            entry = results["cells"][task][method]
            if entry["status"] != "done":
                row.append(entry["status"])
                continue
            mean = _fmt(entry["mean_attempts"])
            if task in best and entry["mean_attempts"] == best[task] and method not in REFERENCE_METHODS:
                mean = f"**{mean}**"
            row.append(f"{mean} +- {_fmt(entry['standard_error'])}")
        score = scores.get(method)
        text = _fmt(score) if score is not None else "-"
        if score is not None and score == best_score and method not in REFERENCE_METHODS:
            text = f"**{text}**"
        row.append(text)
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def success_markdown(results: dict[str, Any]) -> str:
    tasks = results["tasks"]
    lines = [f"| Method | " + " | ".join(task_label(t) for t in tasks) + " |", "|---" * (len(tasks) + 1) + "|"]
    for method in results["methods"]:
        row = [METHOD_LABELS.get(method, method)]
        for task in tasks:
            entry = results["cells"][task][method]
            row.append(_fmt(100 * entry["success_rate"], 1) if entry["status"] == "done" else entry["status"])
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def comparisons_markdown(results: dict[str, Any]) -> str:
    if not results["comparisons"]:
        return ""
    lines = ["| Task | SCOUT vs | U | p (raw) | p (Holm) | P_sup |", "|---|---|---|---|---|---|"]
    for c in results["comparisons"]:
        lines.append(f"| {task_label(c['task'])} | {METHOD_LABELS.get(c['other'], c['other'])} | "
                     f"{c['u_statistic']:.1f} | {c['p_value']:.3g} | {c['p_holm']:.3g} | {c['p_superiority']:.2f} |")
    return "\n".join(lines)


def comparison_grid_markdown(results: dict[str, Any]) -> str:
    """The README's compact form of the tests: one row per task, one column per method SCOUT is compared with,
    each cell the Holm-adjusted p of the two-sided Mann-Whitney U and P_sup."""
    comparisons = results.get("comparisons") or []
    if not comparisons:
        return ""
    found = {(c["task"], c["other"]): c for c in comparisons}
    others = [m for m in results["methods"] if any(c["other"] == m for c in comparisons)]
    lines = ["| Task | " + " | ".join(f"vs {METHOD_LABELS.get(m, m)}" for m in others) + " |",
             "|---" * (len(others) + 1) + "|"]
    for task in results["tasks"]:
        row = [task_label(task)]
        for method in others:
            c = found.get((task, method))
            row.append(f"p {c['p_holm']:.2g}, P_sup {c['p_superiority']:.2f}" if c else "-")
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def door_markdown(results: dict[str, Any]) -> str:
    """Paper Table 2 layout: success rate within the limit and mean attempts of successful episodes."""
    doors = [t for t in results["tasks"] if is_door(t)]
    if not doors:
        return ""
    task = doors[0]
    columns = []
    for method in results["methods"]:
        entry = results["cells"][task][method]
        if entry["status"] != "done":  # "missing" or "failed", shown as such
            columns.append((METHOD_LABELS.get(method, method), entry["status"]))
            continue
        if method == "scout":
            for name, variant in sorted((k, v) for k, v in entry.items() if k.startswith("adaptation_steps_")):
                columns.append((f"SCOUT ({name.rsplit('_', 1)[1]} step)", variant))
            columns.append((f"SCOUT ({entry.get('adaptation_steps', '?')} steps)", entry))
        else:
            columns.append((METHOD_LABELS.get(method, method), entry))
    lines = ["| | " + " | ".join(name for name, _ in columns) + " |", "|---" * (len(columns) + 1) + "|",
             "| Success rate | " + " | ".join(e if isinstance(e, str) else _fmt(e["success_rate"])
                                              for _, e in columns) + " |",
             "| Avg steps (successful) | " + " | ".join(e if isinstance(e, str) else _fmt(e["mean_attempts_successful"], 1)
                                                     for _, e in columns) + " |"]
    return "\n".join(lines)


def ood_markdown(results: dict[str, Any]) -> str:
    """The paper's held-out dynamics table: mean attempts per segment R1..R5, the average over the training
    segments and over the held-out ones (means of the segment means, as the paper's Avg columns)."""
    training = [f"R{s}" for s in OOD_TRAINING_SEGMENTS]
    rows = []
    for task in results["tasks"]:
        for method in results["methods"]:
            entry = results["cells"][task][method]
            if entry.get("status") != "done" or "segments" not in entry:
                continue
            segments = entry["segments"]
            names = sorted(segments, key=lambda name: int(name[1:]))

            def average(group: list[str]) -> str:
                return _fmt(float(np.mean([segments[n]["mean_attempts"] for n in group]))) if group else "-"

            rows.append([task_label(task), METHOD_LABELS.get(method, method),
                         *(f"{_fmt(segments[n]['mean_attempts'])} +- {_fmt(segments[n]['standard_error'])}"
                           for n in names),
                         average([n for n in names if n in training]),
                         average([n for n in names if n not in training])])
    if not rows:
        return ""
    names = [f"R{s}" for s in range(1, OOD_SEGMENT_COUNT + 1)]
    trained = "/".join(training)
    held = "/".join(n for n in names if n not in training)
    lines = ["| Task | Method | " + " | ".join(f"{n} ({'trained' if n in training else 'held out'})" for n in names)
             + f" | Avg {trained} | Avg {held} |", "|---" * (len(names) + 4) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def compute_markdown(results: dict[str, Any]) -> str:
    """The finished cells' compute, per method and in all: each cell's evaluation (`eval_seconds`) plus, where
    this folder trained its checkpoint, the training's wall time read from its `lerobot-train` log (a training
    reused by a rerun counts once). Checkpoints given with `--checkpoint` were trained elsewhere; the datasets'
    generation is in no cell."""
    per_method: dict[str, list[float]] = {}
    trained: dict[str, int] = {}
    for task in results["tasks"]:
        for method in results["methods"]:
            entry = results["cells"][task][method]
            if entry["status"] == "done":
                train = entry.get("train_seconds") or 0.0
                per_method.setdefault(method, []).append(entry["eval_seconds"] + train)
                trained[method] = trained.get(method, 0) + bool(train)
    total = sum(sum(v) for v in per_method.values())
    if not total:
        return ""
    parts = [f"{METHOD_LABELS.get(m, m)} {sum(v) / 3600:.2f} h ({len(v)} cells, {trained[m]} trained here)"
             for m, v in per_method.items()]
    return (f"Compute: {total / 3600:.1f} h in all, the finished cells' evaluations plus the trainings of their "
            f"checkpoints where this folder trained them (from the `lerobot-train` logs; dataset generation and "
            f"checkpoints given with `--checkpoint` not counted): " + ", ".join(parts) + ".")


def readme_table(results: dict[str, Any]) -> str:
    """The README's results block: Table 1 layout, success within the limit, the tests, the door table, (an OOD
    folder) the held-out dynamics table, and the cells' wall time."""
    grid = comparison_grid_markdown(results)
    parts = [table1_markdown(results),
             f"Success within {results['max_attempts']} attempts (%):\n\n" + success_markdown(results),
             grid and ("SCOUT against each method, two-sided Mann-Whitney U on the attempts (Holm-adjusted p over "
                       "the whole family; P_sup, the chance that a SCOUT episode needs fewer attempts):\n\n" + grid),
             door_markdown(results), ood_markdown(results), compute_markdown(results)]
    return "\n\n".join(p for p in parts if p)


def write_csv(results: dict[str, Any], path: Path) -> None:
    fields = ["task", "method", "status", "n", "mean_attempts", "standard_error", "median_attempts", "success_rate",
              "mean_attempts_successful", "wall_seconds"]
    with Path(path).open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        for task in results["tasks"]:
            for method in results["methods"]:
                writer.writerow({"task": task, "method": method, **results["cells"][task][method]})


def plot(out: Path, results: dict[str, Any]) -> list[Path]:
    """`bars.png` and `cdf.png` (matplotlib, Agg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks, methods = results["tasks"], results["methods"]
    paths = []
    figure, axis = plt.subplots(figsize=(1.6 + 1.4 * len(tasks), 3.6))
    width = 0.8 / max(1, len(methods))
    for j, method in enumerate(methods):
        entries = [results["cells"][t][method] for t in tasks]
        means = [e["mean_attempts"] if e["status"] == "done" else np.nan for e in entries]
        errors = [e["standard_error"] if e["status"] == "done" else np.nan for e in entries]
        axis.bar(np.arange(len(tasks)) + (j - (len(methods) - 1) / 2) * width, means, width, yerr=errors,
                 capsize=2, label=METHOD_LABELS.get(method, method))
    axis.set_xticks(np.arange(len(tasks)), [task_label(t) for t in tasks])
    axis.set_ylabel("attempts to success (mean +- s.e.)")
    axis.legend(fontsize=7, ncol=2)
    figure.tight_layout()
    paths.append(Path(out) / "bars.png")
    figure.savefig(paths[-1], dpi=120)
    plt.close(figure)

    figure, axes = plt.subplots(1, len(tasks), figsize=(3.2 * len(tasks), 3.0), squeeze=False)
    for axis, task in zip(axes[0], tasks):
        for method in methods:
            cell = read_cell(Path(out), task, method)
            if cell is None or cell.get("status") != "done":
                continue
            attempts = np.asarray(cell["attempts"])
            successes = np.asarray(cell["successes"])
            k = np.arange(1, results["max_attempts"] + 1)
            axis.step(k, [(successes & (attempts <= i)).mean() for i in k], where="post",
                      label=METHOD_LABELS.get(method, method))
        axis.set_title(task_label(task))
        axis.set_xlabel("attempts")
        axis.set_ylim(0, 1.02)
    axes[0][0].set_ylabel("fraction succeeded")
    axes[0][-1].legend(fontsize=7)
    figure.tight_layout()
    paths.append(Path(out) / "cdf.png")
    figure.savefig(paths[-1], dpi=120)
    plt.close(figure)
    return paths


def folder_selection(out: Path, tasks: list[str], methods: list[str]) -> tuple[list[str], list[str]]:
    """`tasks` and `methods` joined with every task and method that has a cell file in DIR, in `TASKS` and
    `METHODS` order: the report a run writes at its end covers the whole folder, not only that run's cells (cells
    are often run a few at a time)."""
    cells = Path(out) / "cells"
    on_disk = [(path.parent.name, path.stem) for path in cells.glob("*/*.json")] if cells.exists() else []
    task_set = set(tasks) | {t for t, m in on_disk if t in TASKS}
    method_set = set(methods) | {m for t, m in on_disk if m in METHODS}
    return [t for t in TASKS if t in task_set], [m for m in METHODS if m in method_set]


def write_report(out: Path, tasks: list[str], methods: list[str]) -> dict[str, Any]:
    """Regenerate results.json, report.csv, report.md and the plots of DIR from its cells."""
    out = Path(out)
    results = collect(out, tasks, methods)
    (out / "results.json").write_text(json.dumps(results, indent=1, allow_nan=True))
    write_csv(results, out / "report.csv")
    plots = plot(out, results)
    failed = [(t, m, results["cells"][t][m]) for t in tasks for m in methods
              if results["cells"][t][m]["status"] not in ("done",)]
    sections = [f"# Benchmark report\n\nGenerated from `{out}/cells` by `scout-benchmark`; protocol: "
                f"`{json.dumps(results['protocol'])}`. Attempts to success are counted exactly from per-attempt "
                f"`info[\"is_success\"]`; an episode that never succeeds counts as {MAX_ATTEMPTS}.",
                "## Attempts to success (Table 1 layout)\n\n" + table1_markdown(results),
                f"## Success within {MAX_ATTEMPTS} attempts (%)\n\n" + success_markdown(results)]
    if results["comparisons"]:
        sections.append("## SCOUT against each method (two-sided Mann-Whitney U, Holm over the family)\n\n"
                        + comparisons_markdown(results))
    if door_markdown(results):
        sections.append("## Ambiguous door (Table 2 layout)\n\n" + door_markdown(results))
    if ood_markdown(results):
        sections.append("## Held-out dynamics ranges (OOD split; mean attempts +- s.e. per segment)\n\n"
                        + ood_markdown(results))
    costs = [(t, m, e) for t in tasks for m, e in results["cells"][t].items() if e.get("agent_seconds_per_attempt")]
    if costs:
        sections.append("## Reference agent cost\n\n" + "\n".join(
            f"- {task_label(t)} / {m}: {e['agent_seconds_per_attempt']:.3f} s per attempt" for t, m, e in costs))
    compute = compute_markdown(results)
    if compute:
        sections.append("## Compute\n\n" + compute)
    if failed:
        sections.append("## Failed or missing cells\n\n" + "\n\n".join(
            f"- **{t} / {m}**: {e['status']}" + (f"\n\n```\n{e['error']}\n```" if e.get("error") else "")
            for t, m, e in failed))
    sections.append("## Plots\n\n" + "\n".join(f"![{p.stem}]({p.name})" for p in plots))
    (out / "report.md").write_text("\n\n".join(sections) + "\n")
    return results
