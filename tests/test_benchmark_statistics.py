"""The benchmark's statistics: Mann-Whitney U / P_sup against an independent computation, Holm on a known example,
and the normalised score reproducing the paper's Table 1 (1.67 / 1.11 / 1.31)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import norm, rankdata

from lerobot_scout.benchmark.statistics import (adjust_family, compare, holm_bonferroni, mean_and_standard_error,
                                                normalised_scores)

# Paper Table 1 (ISE tasks): Slide Brick, Push Bar, Pick Bar, Open Box, Turn Faucet.
PAPER_TABLE_1 = {
    "scout": [3.37, 4.14, 2.83, 1.83, 1.54],
    "raw_gmm": [6.39, 7.95, 4.96, 2.41, 2.22],
    "history_gmm": [3.92, 4.65, 3.36, 1.87, 1.61],
    "pearl": [5.03, 4.51, 4.89, 2.24, 1.54],
}
TASKS = ["SlideBrick", "PushBar", "PickBar", "OpenBox", "TurnFaucet"]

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
    means = {method: dict(zip(TASKS, row)) for method, row in PAPER_TABLE_1.items()}
    scores = normalised_scores(means, "scout")
    assert round(scores["raw_gmm"], 2) == 1.67
    assert round(scores["history_gmm"], 2) == 1.11
    assert round(scores["pearl"], 2) == 1.31
    assert scores["scout"] == pytest.approx(1.0)


def test_mean_and_standard_error() -> None:
    mean, error = mean_and_standard_error([1, 2, 3, 4])
    assert mean == 2.5
    assert error == pytest.approx(np.std([1, 2, 3, 4], ddof=1) / 2)
