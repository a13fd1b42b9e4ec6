"""The paper's statistics (Appendix "Statistical Significance"), on per-episode attempts to success.

- mean +- standard error (sample std with ddof=1 over sqrt(n));
- the normalised score: for a method, the mean over tasks of (its mean attempts / SCOUT's mean attempts);
- SCOUT against another method on a task: two-sided Mann-Whitney U from scipy, asymptotic normal approximation
  with tie and continuity correction (`method="asymptotic", use_continuity=True`; scipy corrects for ties in the
  asymptotic method); U is scipy's statistic for SCOUT as the first sample (pairs where SCOUT needed *more*
  attempts, ties one half), and P_sup = 1 - U / (n1 n2), the probability that a random SCOUT episode needs fewer
  attempts than a random episode of the other method (ties one half), as in the paper's Table 6;
- Holm-Bonferroni adjusted p over the whole family of comparisons.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import mannwhitneyu


def mean_and_standard_error(values: Sequence[float]) -> tuple[float, float]:
    """(mean, standard error of the mean); the error is nan for fewer than two values."""
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        raise ValueError("mean_and_standard_error needs at least one value")
    error = float(values.std(ddof=1) / np.sqrt(values.size)) if values.size > 1 else float("nan")
    return float(values.mean()), error


@dataclass
class Comparison:
    """SCOUT (first sample) against one other method on one task."""

    task: str
    other: str
    u_statistic: float
    p_value: float
    p_superiority: float
    p_holm: float = float("nan")


def compare(task: str, other: str, scout_attempts: Sequence[float], other_attempts: Sequence[float]) -> Comparison:
    """Two-sided asymptotic Mann-Whitney U with tie and continuity correction, and P_sup (see the module doc)."""
    x = np.asarray(scout_attempts, dtype=float)
    y = np.asarray(other_attempts, dtype=float)
    if x.size == 0 or y.size == 0:
        raise ValueError(f"comparison {task}/{other} needs episodes on both sides, got {x.size} and {y.size}")
    result = mannwhitneyu(x, y, alternative="two-sided", method="asymptotic", use_continuity=True)
    u = float(result.statistic)
    return Comparison(task=task, other=other, u_statistic=u, p_value=float(result.pvalue),
                      p_superiority=1.0 - u / (x.size * y.size))


def holm_bonferroni(p_values: Sequence[float]) -> np.ndarray:
    """Holm's step-down adjusted p-values (same order as the input): sort ascending, multiply the i-th smallest by
    (m - i), take the running maximum, cap at 1."""
    p = np.asarray(p_values, dtype=float)
    m = p.size
    order = np.argsort(p, kind="stable")
    adjusted_sorted = np.minimum(1.0, np.maximum.accumulate((m - np.arange(m)) * p[order]))
    adjusted = np.empty(m)
    adjusted[order] = adjusted_sorted
    return adjusted


def adjust_family(comparisons: list[Comparison]) -> list[Comparison]:
    """Fill `p_holm` of every comparison, Holm-Bonferroni over the whole list (the family)."""
    adjusted = holm_bonferroni([c.p_value for c in comparisons])
    for comparison, p_holm in zip(comparisons, adjusted):
        comparison.p_holm = float(p_holm)
    return comparisons


def normalised_scores(mean_attempts: Mapping[str, Mapping[str, float]], reference: str = "scout") -> dict[str, float]:
    """Per method, the mean over tasks of its mean attempts divided by the reference's on the same task.

    `mean_attempts[method][task]`; only tasks where both the method and the reference have a value count, and a
    method sharing no task with the reference is left out."""
    if reference not in mean_attempts:
        raise KeyError(f"the normalised score needs the reference method {reference!r}; got {sorted(mean_attempts)}")
    reference_means = mean_attempts[reference]
    scores = {}
    for method, per_task in mean_attempts.items():
        ratios = [per_task[t] / reference_means[t] for t in per_task if t in reference_means]
        if ratios:
            scores[method] = float(np.mean(ratios))
    return scores
