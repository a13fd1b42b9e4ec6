"""The benchmark's statistics: Mann-Whitney U / P_sup against an independent computation, Holm on a known example,
the normalised score reproducing the paper's Table 1 (1.67 / 1.11 / 1.31), and the target check of
benchmarks/paper_targets.py."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.stats import norm, rankdata

from lerobot_scout.benchmark.paper import TABLE_1
from lerobot_scout.benchmark.statistics import (adjust_family, compare, holm_bonferroni, mean_and_standard_error,
                                                normalised_scores)


# Small bounded integers with many ties, like attempts to success.
SCOUT = [1, 2, 2, 3, 1, 4, 2, 2, 20, 1, 3, 2]
OTHER = [2, 3, 5, 3, 20, 4, 6, 2, 20, 3, 7, 1, 2, 9]


def reference_mann_whitney(x: list[int], y: list[int]) -> tuple[float, float, float]:
    """U of x, two-sided asymptotic p with tie and continuity correction, and P_sup by counting pairs: written out
    from the textbook formulas, independently of scipy's mannwhitneyu."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    n1, n2 = len(x), len(y)
    ranks = rankdata(np.concatenate([x, y]))
    u = ranks[:n1].sum() - n1 * (n1 + 1) / 2
    n = n1 + n2
    _, counts = np.unique(np.concatenate([x, y]), return_counts=True)
    sigma = np.sqrt(n1 * n2 / 12 * ((n + 1) - (counts**3 - counts).sum() / (n * (n - 1))))
    z = (abs(u - n1 * n2 / 2) - 0.5) / sigma
    fewer = sum((a < b) + 0.5 * (a == b) for a in x for b in y)
    return float(u), float(2 * norm.sf(z)), fewer / (n1 * n2)


def test_mann_whitney_and_p_sup_match_the_formulas() -> None:
    u, p, p_sup = reference_mann_whitney(SCOUT, OTHER)
    comparison = compare("PickBar", "raw_gmm", SCOUT, OTHER)
    assert comparison.u_statistic == pytest.approx(u)
    assert comparison.p_value == pytest.approx(p, rel=1e-9)
    assert comparison.p_superiority == pytest.approx(p_sup)
    assert comparison.p_superiority > 0.5  # SCOUT's sample needs fewer attempts


def test_paper_real_world_p_sup_convention() -> None:
    # Paper Table 6: U = 311.5 over 30 x 30 pairs is P_sup 0.65, i.e. U counts pairs where SCOUT needed more.
    scout = [1] * 10 + [2] * 10 + [3] * 10
    other = [1] * 5 + [2] * 5 + [3] * 10 + [4] * 10
    comparison = compare("t", "o", scout, other)
    assert comparison.p_superiority == pytest.approx(1 - comparison.u_statistic / 900)


def test_holm_on_a_known_example() -> None:
    # Sorted: 0.005 x 4 = 0.02, 0.01 x 3 = 0.03, 0.03 x 2 = 0.06, 0.04 x 1 = 0.04 -> running max 0.06.
    adjusted = holm_bonferroni([0.01, 0.04, 0.03, 0.005])
    assert adjusted.tolist() == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert holm_bonferroni([0.6, 0.9]).tolist() == pytest.approx([1.0, 1.0])  # capped at 1, then monotone
    family = adjust_family([compare("a", "x", SCOUT, OTHER), compare("b", "x", SCOUT, SCOUT)])
    assert [c.p_holm for c in family] == pytest.approx(holm_bonferroni([c.p_value for c in family]).tolist())


def test_normalised_score_reproduces_the_paper() -> None:
    scores = normalised_scores(TABLE_1, "scout")  # the paper's Table 1 rows
    assert round(scores["raw_gmm"], 2) == 1.67
    assert round(scores["history_gmm"], 2) == 1.11
    assert round(scores["pearl"], 2) == 1.31
    assert scores["scout"] == pytest.approx(1.0)


def test_mean_and_standard_error() -> None:
    mean, error = mean_and_standard_error([1, 2, 3, 4])
    assert mean == 2.5
    assert error == pytest.approx(np.std([1, 2, 3, 4], ddof=1) / 2)


def test_paper_targets_say_which_target_holds(tmp_path) -> None:
    """benchmarks/paper_targets.py: better than a baseline needs Holm p < 0.01 unless SCOUT is at the oracle."""
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location(
        "paper_targets", Path(__file__).parents[1] / "benchmarks" / "paper_targets.py")
    targets = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(targets)

    def done(mean: float) -> dict:
        return {"status": "done", "mean_attempts": mean, "standard_error": 0.1, "success_rate": 1.0}

    task = "PickBar-v1"
    results = {"tasks": [task], "cells": {task: {
        "scout": {**done(3.0), "checkpoint_sha256": "shipped"}, "history_gmm": done(3.5), "raw_gmm": done(3.02),
        "oracle": done(2.97), "pearl": {"status": "missing"}}},
        "comparisons": [{"task": task, "other": "history_gmm", "p_holm": 0.001},
                        {"task": task, "other": "raw_gmm", "p_holm": 0.5}]}
    (tmp_path / task).mkdir()
    # The q0 pair is the one evaluated with the cell's own checkpoint (by hash); another checkpoint's is ignored.
    for variant, attempts, sha, overrides in (("defaults", [2, 4], "shipped", {}),
                                              ("q0", [2, 2], "shipped", {"adapt_belief": False}),
                                              ("dagger", [1, 1], "other", {}),
                                              ("dagger_q0", [9, 9], "other", {"adapt_belief": False})):
        (tmp_path / task / f"{variant}.json").write_text(json.dumps(
            {"variant": variant, "attempts": attempts, "checkpoint_sha256": sha, "eval_overrides": overrides}))
    rows = {row[0].split(" (")[0]: row[-1] for row in targets.target_rows(results, tmp_path)}
    assert rows["mean attempts <= paper's Table 1"] == "no"  # 3.0 > 2.83
    assert rows["better than History-cond. GMM"] == "yes"  # fewer attempts, p 0.001
    assert rows["better than Raw GMM"] == "yes"  # p 0.5, but 0.03 from the oracle
    assert rows["better than PEARL"] == "not measured"
    assert rows["within 1.5x of the oracle"] == "yes"
    assert rows["not worse than its q0 ablation"] == "no"  # 3.0 adapted vs 2.0 frozen
