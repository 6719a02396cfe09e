import numpy as np
import pytest

from learner.evaluation import read_rows, trial_seeds
from learner.statistics import paired_summary


def test_paired_summary_counts_and_tests():
    rng = np.random.default_rng(0)
    baseline = rng.uniform(0.3, 0.6, size=60)
    policy = baseline + rng.normal(0.08, 0.05, size=60)
    policy[:3] = baseline[:3]  # three ties
    summary = paired_summary(policy, baseline, np.random.default_rng(1))
    assert summary["wins"] + summary["losses"] + summary["ties"] == 60 and summary["ties"] == 3
    low, high = summary["difference_ci95"]
    assert low < summary["mean_difference"] < high and low > 0
    assert summary["p_value"] < 1e-6 and summary["sign_test_p_value"] < 1e-6
    assert summary["mean_policy"] == pytest.approx(policy.mean())


def test_no_difference_gives_no_evidence():
    same = np.linspace(0, 1, 20)
    summary = paired_summary(same, same, np.random.default_rng(0))
    assert summary["ties"] == 20 and summary["p_value"] == 1.0 and summary["difference_ci95"] == [0.0, 0.0]


def test_trial_seeds_are_stable_and_distinct():
    assert trial_seeds(7, 5) == trial_seeds(7, 5)
    assert trial_seeds(7, 5)[:3] == trial_seeds(7, 3)  # more trials extend, never reshuffle
    assert len(set(trial_seeds(7, 100))) == 100


def test_torn_rows_are_dropped(tmp_path):
    path = tmp_path / "trials.jsonl"
    path.write_text('{"trial": 0, "seed": 1, "policy": 0.5, "baseline": 0.4}\n{"trial": 1, "se')
    assert [r["trial"] for r in read_rows(path)] == [0]
