"""Plots as PNG files with matplotlib, no display needed."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np


def prepare() -> None:
    """Import matplotlib (about half a second) ahead of the first plot, headless."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401


def save_figure(figure, path: Path, dpi: int = 110) -> None:
    """Write a matplotlib figure to a PNG whole or not at all (a temporary file, then a rename), and close it."""
    import matplotlib.pyplot as plt

    tmp = path.with_suffix(".tmp.png")
    figure.savefig(tmp, dpi=dpi)
    plt.close(figure)
    os.replace(tmp, path)


def write_histogram(path: Path, policy: np.ndarray, baseline: np.ndarray, policy_name: str, baseline_name: str,
                    xlabel: str, title: str) -> None:
    """The two distributions of scores, as the paper's Figure 5 (matplotlib, no display)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=120)
    low = min(policy.min(), baseline.min())
    high = max(policy.max(), baseline.max())
    bins = np.linspace(low, high, 21) if high > low else 10
    ax.hist(baseline, bins=bins, alpha=0.6, label=f"{baseline_name} (mean {baseline.mean():.3f})", color="#9e9e9e")
    ax.hist(policy, bins=bins, alpha=0.6, label=f"{policy_name} (mean {policy.mean():.3f})", color="#ef6c00")
    ax.axvline(baseline.mean(), color="#616161", linestyle="--")
    ax.axvline(policy.mean(), color="#e65100", linestyle="--")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("trials")
    ax.set_title(title, fontsize=10)
    ax.legend()
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
