"""Training examples for sequential auctions: one item (agent) at a time along a demonstrated path.

A demonstration is a sequence of steps; at step t the market, in the demonstrated state so
far, should give the item to the demonstrated task k_t. The structured margin is per step:
the demonstrated task must beat every other task by `loss_scale` (the Hamming loss over the
steps). The loss-augmented choice at each step is argmax_k (w·f_tk + loss_scale·[k != k_t]),
so Fμ* = Σ_t f_t,k*_t and the subgradient is Σ_t (f_t,k*_t − f_t,k_t). The example offers the
same methods as `AllocationExample`, so `MaxMarginPlanner` trains on either.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SequentialExample:
    features: np.ndarray  # (steps, n_tasks, d): the tasks as seen before each auction
    demonstrated: np.ndarray  # (steps,) the task chosen at each step
    name: str = ""

    def demonstrated_features(self) -> np.ndarray:
        return self.features[np.arange(len(self.demonstrated)), self.demonstrated].sum(axis=0)

    def loss_augmented(self, w: np.ndarray, loss_scale: float = 1.0) -> tuple[np.ndarray, float, float]:
        scores = self.features @ w
        scores += loss_scale
        scores[np.arange(len(self.demonstrated)), self.demonstrated] -= loss_scale
        chosen = np.argmax(scores, axis=1)
        wrong = float(np.count_nonzero(chosen != self.demonstrated))
        return self.features[np.arange(len(chosen)), chosen].sum(axis=0), loss_scale * wrong, 0.0

    def predict(self, w: np.ndarray) -> np.ndarray:
        return np.argmax(self.features @ w, axis=1)

    def agreement(self, choices: np.ndarray) -> float:
        return float(np.mean(np.asarray(choices) == self.demonstrated))

    @property
    def decisions(self) -> int:
        return len(self.demonstrated)
