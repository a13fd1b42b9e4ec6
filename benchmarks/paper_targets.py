"""Where SCOUT stands against the adaptation targets (the paper's figures, the baselines, the oracle, its own q0),
printed from a benchmark folder's `results.json` and an ablation folder's variant files.

    python benchmarks/paper_targets.py --results benchmarks/results/full --ablation benchmarks/results/ablation

One row per target and task: what was measured, what it is compared with, and whether the target holds
("not measured" where a cell or variant is missing). The targets:
- SCOUT's mean attempts at most the paper's Table 1 (ISE tasks); the door's success within 20 at least the paper's
  0.97 (Table 2, 5 adaptation steps);
- SCOUT better than each baseline with Holm-adjusted p < 0.01, or, where the task's floor makes a gap impossible,
  within 0.05 attempts of the oracle;
- SCOUT within 1.5x of the oracle's mean;
- SCOUT nowhere worse than its own q0 ablation (the benchmark cell's checkpoint, found in the ablation folder by
  its hash, evaluated with and without adaptation: `defaults` against `q0`, or `dagger` against `dagger_q0`).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from lerobot_scout.benchmark.paper import TABLE_1, TABLE_2_SUCCESS_RATE
from lerobot_scout.benchmark.report import METHOD_LABELS, is_door, task_label
from lerobot_scout.benchmark.statistics import mean_and_standard_error

BASELINES = ("raw_gmm", "history_gmm", "pearl")
P_THRESHOLD = 0.01
ORACLE_TOLERANCE = 0.05
ORACLE_FACTOR = 1.5


def _done(cells: dict[str, Any], task: str, method: str) -> dict[str, Any] | None:
    entry = cells.get(task, {}).get(method)
    return entry if entry is not None and entry["status"] == "done" else None


def _mean(entry: dict[str, Any]) -> str:
    return f"{entry['mean_attempts']:.2f} +- {entry['standard_error']:.2f}"


def _holds(value: bool | None) -> str:
    return "not measured" if value is None else ("yes" if value else "no")


def q0_pair(task_dir: Path, checkpoint_sha256: str | None) -> tuple[dict, dict] | None:
    """The ablation variants (adapted, belief kept at q0) evaluated with the benchmark cell's own checkpoint, found
    by its hash (the shipped checkpoint may be a variant's, e.g. the DAgger round's); None when either is missing."""
    variants = [json.loads(p.read_text()) for p in sorted(task_dir.glob("*.json"))]
    same = [v for v in variants if checkpoint_sha256 and v.get("checkpoint_sha256") == checkpoint_sha256]
    adapted = [v for v in same if not v.get("eval_overrides")]
    frozen = [v for v in same if v.get("eval_overrides") == {"adapt_belief": False}]
    return (adapted[0], frozen[0]) if adapted and frozen else None


def target_rows(results: dict[str, Any], ablation: Path | None) -> list[tuple[str, str, str, str, str]]:
    """(target, task, measured, compared with, holds) rows."""
    cells, rows = results["cells"], []
    comparisons = {(c["task"], c["other"]): c for c in results["comparisons"]}
    for task in results["tasks"]:
        scout, oracle = _done(cells, task, "scout"), _done(cells, task, "oracle")
        label = task_label(task)
        paper_task = next((t for t in TABLE_1["scout"] if task.startswith(t)), None)
        if paper_task is not None:
            paper = TABLE_1["scout"][paper_task]
            rows.append(("mean attempts <= paper's Table 1", label, _mean(scout) if scout else "missing",
                         f"{paper:.2f}", _holds(scout["mean_attempts"] <= paper if scout else None)))
        if is_door(task):
            paper = TABLE_2_SUCCESS_RATE["scout_5_steps"]
            for name, entry in (("5 steps", scout), ("1 step", (scout or {}).get("adaptation_steps_1"))):
                rows.append((f"door success within 20 >= {paper:.2f} ({name})", label,
                             f"{entry['success_rate']:.3f}" if entry else "missing", f"{paper:.2f}",
                             _holds(entry["success_rate"] >= paper if entry else None)))
        for baseline in BASELINES:
            other = _done(cells, task, baseline)
            comparison = comparisons.get((task, baseline))
            holds, measured = None, "missing"
            if scout and other and comparison:
                better = scout["mean_attempts"] < other["mean_attempts"] and comparison["p_holm"] < P_THRESHOLD
                at_floor = oracle is not None and scout["mean_attempts"] - oracle["mean_attempts"] <= ORACLE_TOLERANCE
                holds = better or at_floor
                measured = (f"{scout['mean_attempts']:.2f} vs {other['mean_attempts']:.2f}, Holm p "
                            f"{comparison['p_holm']:.2g}" + (" (SCOUT at the oracle)" if at_floor else ""))
            rows.append((f"better than {METHOD_LABELS[baseline]} (Holm p < {P_THRESHOLD}; or within "
                         f"{ORACLE_TOLERANCE} of the oracle)", label, measured, METHOD_LABELS[baseline],
                         _holds(holds)))
        if not is_door(task):
            measured = (f"{scout['mean_attempts'] / oracle['mean_attempts']:.2f}x ({scout['mean_attempts']:.2f} vs "
                        f"{oracle['mean_attempts']:.2f})") if scout and oracle else "missing"
            rows.append((f"within {ORACLE_FACTOR}x of the oracle", label, measured, "oracle",
                         _holds(scout["mean_attempts"] <= ORACLE_FACTOR * oracle["mean_attempts"]
                                if scout and oracle else None)))
        pair = q0_pair(ablation / task, scout.get("checkpoint_sha256")) if ablation is not None and scout else None
        if pair is not None:
            adapted, frozen = (mean_and_standard_error(v["attempts"])[0] for v in pair)
            rows.append(("not worse than its q0 ablation", label,
                         f"{adapted:.2f} vs {frozen:.2f} ({len(pair[1]['attempts'])} episodes, `{pair[0]['variant']}`"
                         f" vs `{pair[1]['variant']}`)", "q0", _holds(adapted <= frozen)))
        else:
            rows.append(("not worse than its q0 ablation", label, "missing", "q0", _holds(None)))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--results", type=Path, default=Path("benchmarks/results/full"),
                        help="a scout-benchmark folder (its results.json)")
    parser.add_argument("--ablation", type=Path, default=Path("benchmarks/results/ablation"),
                        help="a benchmarks/ablation.py folder (its <task>/defaults.json and q0.json)")
    args = parser.parse_args()
    results_file = args.results / "results.json"
    if not results_file.exists():
        raise SystemExit(f"paper_targets.py: {results_file} does not exist (run scout-benchmark --report-only "
                         f"--out {args.results} first)")
    rows = target_rows(json.loads(results_file.read_text()), args.ablation if args.ablation.exists() else None)
    print("| target | task | measured | compared with | holds |\n|---|---|---|---|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")
    counts = {value: sum(row[-1] == value for row in rows) for value in ("yes", "no", "not measured")}
    print(f"\n{counts['yes']} hold, {counts['no']} do not, {counts['not measured']} not measured.")


if __name__ == "__main__":
    main()
