"""Statistics of paired trials: wins, means, a bootstrap interval, Wilcoxon and sign tests."""

from __future__ import annotations

import numpy as np
from scipy import stats


def paired_summary(policy: np.ndarray, baseline: np.ndarray, rng: np.random.Generator,
                   resamples: int = 10_000) -> dict:
    """Compare paired scores (higher is better); `rng` drives the bootstrap only."""
    policy, baseline = np.asarray(policy, float), np.asarray(baseline, float)
    difference = policy - baseline
    n = len(difference)
    wins, losses = int((difference > 0).sum()), int((difference < 0).sum())
    ties = n - wins - losses
    resampled = rng.integers(0, n, size=(resamples, n))
    means = difference[resampled].mean(axis=1)
    low, high = np.quantile(means, [0.025, 0.975])
    nonzero = difference[difference != 0]
    p_wilcoxon = float(stats.wilcoxon(nonzero, alternative="two-sided").pvalue) if nonzero.size else 1.0
    p_sign = float(stats.binomtest(wins, wins + losses, 0.5).pvalue) if wins + losses else 1.0
    return {
        "trials": n, "wins": wins, "losses": losses, "ties": ties,
        "mean_policy": float(policy.mean()), "mean_baseline": float(baseline.mean()),
        "median_policy": float(np.median(policy)), "median_baseline": float(np.median(baseline)),
        "mean_difference": float(difference.mean()), "difference_ci95": [float(low), float(high)],
        "p_value": p_wilcoxon, "sign_test_p_value": p_sign,
    }
