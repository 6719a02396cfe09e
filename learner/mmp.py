"""Maximum Margin Planning (Ratliff, Bagnell & Zinkevich 2006) by subgradient descent.

Minimises c(w) = λ/2‖w‖² + 1/N Σ_i ( max_μ [score_w(μ) + l_i(μ)] − score_w(μ_i) ),
where score_w(μ) = base(μ) + w·Fμ and the max is found by the market itself on
loss-augmented profits. The subgradient is λw + 1/N Σ_i (Fμ*_i − Fμ_i).

The trainer sees a domain only through its examples (DESIGN §3.1): each offers
`demonstrated_features()`, `loss_augmented(w, loss_scale)`, `predict(w)` and `agreement(allocation)`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from plumbing.limits import Limit

SCHEDULES = ("constant", "sqrt", "inverse")


def example_subgradient(example: Any, w: np.ndarray, loss_scale: float) -> tuple[np.ndarray, float]:
    """One example's share: (Fμ* − Fμ_i, its hinge term of the objective). Easy to test and to parallelise."""
    features_star, loss, base_gap = example.loss_augmented(w, loss_scale)
    difference = features_star - example.demonstrated_features()
    return difference, float(base_gap + w @ difference + loss)


# The settings' ranges, declared once: the constructor checks them, the domains' command lines parse by them.
TRAINING_LIMITS = {"iterations": Limit(1, 100_000), "regularization": Limit(0.0, 1e3, whole=False),
                   "step_size": Limit(0.0, 1e4, whole=False, low_open=True),
                   "loss_scale": Limit(0.0, 1e4, whole=False)}


class MaxMarginPlanner:
    """sklearn-style: settings in __init__, `fit(examples)` returns self, learned state ends in `_`.

    step_size is in units of the profits per unit of feature: the weights start at zero and must
    climb to the scale of the costs, so a constant step that is a fair fraction of that scale
    learns fastest; `averaging` then returns the mean of the second half's iterates.
    `track_agreement=False` leaves `agreement_curve_` empty: measuring the agreement at every
    iteration predicts every example once more, a quarter of a fit's time.
    """

    def __init__(self, iterations: int = 500, regularization: float = 0.01, step_size: float = 1.0,
                 schedule: str = "sqrt", averaging: bool = True, loss_scale: float = 1.0,
                 initial_weights: np.ndarray | None = None, track_agreement: bool = True) -> None:
        if schedule not in SCHEDULES:
            raise ValueError(f"schedule must be one of {SCHEDULES}, got {schedule!r}")
        for name, value in (("iterations", iterations), ("regularization", regularization),
                            ("step_size", step_size), ("loss_scale", loss_scale)):
            TRAINING_LIMITS[name].check(name, value)
        self.iterations, self.regularization, self.step_size = iterations, regularization, step_size
        self.schedule, self.averaging, self.loss_scale = schedule, averaging, loss_scale
        self.initial_weights, self.track_agreement = initial_weights, track_agreement

    def _rate(self, t: int) -> float:
        if self.schedule == "constant":
            return self.step_size
        if self.schedule == "sqrt":
            return self.step_size / np.sqrt(t)
        return 1.0 / (max(self.regularization, 1e-12) * t)  # "inverse": 1/(λt), Pegasos-style

    def objective(self, examples: Sequence[Any], w: np.ndarray) -> float:
        hinge = np.mean([example_subgradient(e, w, self.loss_scale)[1] for e in examples])
        return float(0.5 * self.regularization * w @ w + hinge)

    def fit(self, examples: Sequence[Any], on_iteration: Callable[[int], None] | None = None) -> MaxMarginPlanner:
        if not examples:
            raise ValueError("MMP needs at least one example")
        d = len(examples[0].demonstrated_features())
        w = np.zeros(d) if self.initial_weights is None else np.asarray(self.initial_weights, float).copy()
        average, averaged = w.copy(), 0
        objective, agreement = [], []
        for t in range(1, self.iterations + 1):
            gradient = self.regularization * w
            hinge = 0.0
            for example in examples:
                difference, term = example_subgradient(example, w, self.loss_scale)
                gradient = gradient + difference / len(examples)
                hinge += term / len(examples)
            objective.append(0.5 * self.regularization * float(w @ w) + hinge)
            w = w - self._rate(t) * gradient
            if t > self.iterations // 2:  # tail averaging: the second half's iterates, past the climb
                averaged += 1
                average += (w - average) / averaged
            if self.track_agreement:
                agreement.append(self.agreement(examples, average if self.averaging and averaged else w))
            if on_iteration is not None:
                on_iteration(t)
        self.weights_ = average if self.averaging else w
        self.objective_curve_ = np.array(objective)
        self.agreement_curve_ = np.array(agreement)
        self.final_objective_ = self.objective(examples, self.weights_)
        self.train_agreement_ = self.agreement(examples, self.weights_)
        return self

    @staticmethod
    def agreement(examples: Sequence[Any], w: np.ndarray) -> float:
        """Fraction of all demonstrated decisions the market reproduces with weights w."""
        total = sum(e.decisions for e in examples)
        agreed = sum(e.agreement(e.predict(w)) * e.decisions for e in examples)
        return agreed / total
