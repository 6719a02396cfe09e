"""The learner <-> domain interface (DESIGN §3.1) as a typed Protocol.

A domain of your own trains with `MaxMarginPlanner` as soon as its examples offer these four
methods and a `decisions` count; `AllocationExample` (one-shot auctions) and
`SequentialExample` (one item at a time) are ready-made ones.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class TrainingExample(Protocol):
    def demonstrated_features(self) -> np.ndarray:
        """Fμ_i: (d,) the features accumulated by the demonstrated allocation."""

    def loss_augmented(self, w: np.ndarray, loss_scale: float = 1.0) -> tuple[np.ndarray, float, float]:
        """(Fμ*, l(μ*), fixed score gap) of the allocation the market makes on reward - cost + w·f + loss."""

    def predict(self, w: np.ndarray) -> Any:
        """The allocation the market makes with bias w·f."""

    def agreement(self, allocation: Any) -> float:
        """The fraction of the demonstrated decisions `allocation` reproduces, in [0, 1]."""

    @property
    def decisions(self) -> int:
        """How many decisions the demonstration holds (for weighting agreement)."""
