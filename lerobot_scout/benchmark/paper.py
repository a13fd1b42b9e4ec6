"""The paper's published figures that this benchmark is compared with (`../paper/scout.tex`).

Kept in one place for the normalised-score check (`tests/test_benchmark_statistics.py`) and the target check
(`benchmarks/paper_targets.py`); never used to fill a table of this project's results.
"""

from __future__ import annotations

# Table 1 (ISE tasks, mean attempts to success over 400 rollouts), by task prefix.
TABLE_1_TASKS = ("SlideBrick", "PushBar", "PickBar", "OpenBox", "TurnFaucet")
TABLE_1: dict[str, dict[str, float]] = {
    "scout": dict(zip(TABLE_1_TASKS, (3.37, 4.14, 2.83, 1.83, 1.54))),
    "raw_gmm": dict(zip(TABLE_1_TASKS, (6.39, 7.95, 4.96, 2.41, 2.22))),
    "history_gmm": dict(zip(TABLE_1_TASKS, (3.92, 4.65, 3.36, 1.87, 1.61))),
    "pearl": dict(zip(TABLE_1_TASKS, (5.03, 4.51, 4.89, 2.24, 1.54))),
}

# Table 2 (ambiguous door): success rate within 20 steps.
TABLE_2_SUCCESS_RATE = {"raw_gmm": 0.61, "history_gmm": 0.68, "scout_1_step": 0.83, "scout_5_steps": 0.97}
