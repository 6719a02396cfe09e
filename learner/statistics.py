"""Statistics of paired trials: wins, means, a bootstrap interval, Wilcoxon and sign tests."""

from __future__ import annotations

import numpy as np


def paired_test(policy: np.ndarray, baseline: np.ndarray) -> dict:
    """Wins, losses, ties, the mean difference and the two-sided Wilcoxon signed-rank p-value
    of paired scores (higher is better); ties are left out of the test, as is usual."""
    difference = np.asarray(policy, float) - np.asarray(baseline, float)
    wins, losses = int((difference > 0).sum()), int((difference < 0).sum())
    nonzero = difference[difference != 0]
    from scipy import stats  # here: half a second to import, which a comparison does while its trials run

    p_wilcoxon = float(stats.wilcoxon(nonzero, alternative="two-sided").pvalue) if nonzero.size else 1.0
    return {"mean_difference": float(difference.mean()), "wins": wins, "losses": losses,
            "ties": len(difference) - wins - losses, "p_value": p_wilcoxon}


def prepare() -> None:
    """Import scipy's statistical tests ahead of the first summary (`TrialRunner.run_jobs`' meanwhile)."""
    from scipy import stats  # noqa: F401


def mean_interval(values: np.ndarray, seed: int, resamples: int = 10_000) -> list[float]:
    """Bootstrap 95% interval of the mean of `values` (the seed drives the resampling only)."""
    values = np.asarray(values, float)
    rng = np.random.default_rng(seed)
    means = values[rng.integers(0, len(values), size=(resamples, len(values)))].mean(axis=1)
    return [float(v) for v in np.quantile(means, [0.025, 0.975])]


def paired_summary(policy: np.ndarray, baseline: np.ndarray, rng: np.random.Generator,
                   resamples: int = 10_000) -> dict:
    """Compare paired scores (higher is better); `rng` drives the bootstrap only."""
    policy, baseline = np.asarray(policy, float), np.asarray(baseline, float)
    difference = policy - baseline
    n = len(difference)
    test = paired_test(policy, baseline)
    resampled = rng.integers(0, n, size=(resamples, n))
    means = difference[resampled].mean(axis=1)
    low, high = np.quantile(means, [0.025, 0.975])
    decided = test["wins"] + test["losses"]
    from scipy import stats

    p_sign = float(stats.binomtest(test["wins"], decided, 0.5).pvalue) if decided else 1.0
    return {
        "trials": n, "wins": test["wins"], "losses": test["losses"], "ties": test["ties"],
        "mean_policy": float(policy.mean()), "mean_baseline": float(baseline.mean()),
        "median_policy": float(np.median(policy)), "median_baseline": float(np.median(baseline)),
        "mean_difference": test["mean_difference"], "difference_ci95": [float(low), float(high)],
        "p_value": test["p_value"], "sign_test_p_value": p_sign,
    }
