"""The fire domain's training pipeline: demonstration files -> examples -> MMP -> a policy.

One home for it: `firesim train`, `firesim demo` and the bench all train through
`train_policy`, with the settings below unless told otherwise.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from firesim.core.features import FEATURE_NAMES
from firesim.learning.defaults import TRAINING
from firesim.learning.demos import ScenePricer, bundled_path, load_demos
from learner.boosting import BoostedPolicy, FunctionalMaxMargin
from learner.examples import AllocationExample
from learner.mmp import MaxMarginPlanner
from learner.policy import LinearPolicy

# The boosted model (LEARCH) starts where the linear MMP ends and adds stumps over random
# subsets of three features, 2 s each, until every demonstration wins by a 20 s margin (twice
# the linear one): the trees widen the decisions the linear bias makes narrowly. The margin was
# chosen on paired trials of seeds 7 and 11, never those of the acceptance check: a wider one
# adds more trees and generalises worse (30 s: 9 trees, 91 and 86 of 100 won; 40 s: 14, 81;
# 60 s: 24, 76 and 79), a narrower one leaves nothing to correct. From a zero bias, or with
# every feature open to every tree, the trees split on closest_agent alone (the one feature
# that separates the six scenes' few points) and lose to the default (37-49 of 100 won).
BOOSTING = {"iterations": 300, "step_size": 2.0, "depth": 1, "min_leaf": 1, "loss_scale": 20.0,
            "features_per_tree": 3, "seed": 0}


@dataclass(frozen=True)
class TrainedPolicy:
    policy: LinearPolicy | BoostedPolicy
    planner: MaxMarginPlanner  # fitted: weights_, objective_curve_, agreement_curve_, train_agreement_
    examples: list[AllocationExample]
    seconds: float  # of fitting alone
    booster: FunctionalMaxMargin | None = None  # the boosted model's trees_, agreement_curve_

    @property
    def train_agreement(self) -> float:
        return (self.booster or self.planner).train_agreement_

    def report(self) -> dict:
        """What `firesim train --json` says of it."""
        by_agent = MaxMarginPlanner.agreement([replace(e, decision="agent") for e in self.examples],
                                              self.planner.weights_)
        result = {"model": "boosted" if self.booster else "linear", "final_objective": self.planner.final_objective_,
                  "train_agreement": self.train_agreement, "train_agreement_by_agent": by_agent,
                  "weights": {n: float(w) for n, w in zip(FEATURE_NAMES, self.planner.weights_, strict=True)},
                  "examples": len(self.examples), "decisions": sum(e.decisions for e in self.examples),
                  "seconds": self.seconds}
        if self.booster is not None:
            result.update(trees=len(self.booster.trees_), splits_per_feature=self.policy.importance())
        return result


def demonstration_examples(paths: Sequence[str | Path], inference: str = "auction") -> list[AllocationExample]:
    """Every demonstration of the files as a training example, priced as the market prices a tick."""
    pricer = ScenePricer()
    return [pricer.example(d, inference=inference) for path in paths for d in load_demos(path).demonstrations]


def train_policy(paths: Sequence[str | Path] | None = None, iterations: int = 500, *,
                 regularization: float = TRAINING["regularization"], step_size: float = TRAINING["step_size"],
                 schedule: str = TRAINING["schedule"], loss_scale: float = TRAINING["loss_scale"],
                 averaging: bool = True, inference: str = "auction",
                 on_iteration: Callable[[int], None] | None = None,
                 initial_weights: np.ndarray | None = None, model: str = "linear") -> TrainedPolicy:
    """MMP on the demonstration files (default: the six bundled scenes), from `initial_weights`
    (on FEATURE_NAMES; default zero); model "boosted" then adds LEARCH's trees (BOOSTING)."""
    paths = list(paths) if paths else [bundled_path()]
    examples = demonstration_examples(paths, inference)
    settings = {"iterations": iterations, "regularization": regularization, "step_size": step_size,
                "schedule": schedule, "loss_scale": loss_scale, "averaging": averaging}
    planner = MaxMarginPlanner(**settings, initial_weights=initial_weights)
    start = time.perf_counter()
    planner.fit(examples, on_iteration=on_iteration)
    seconds = time.perf_counter() - start
    training = dict(settings, inference=inference, demonstrations=[str(p) for p in paths], examples=len(examples),
                    train_agreement=round(planner.train_agreement_, 4))
    if model == "linear":
        return TrainedPolicy(LinearPolicy("firesim", FEATURE_NAMES, planner.weights_, training), planner, examples,
                             seconds)
    weights = planner.weights_
    start = time.perf_counter()
    booster = FunctionalMaxMargin(**BOOSTING).fit(examples, initial=lambda features: features @ weights)
    training = dict(training, model="boosted", boosting=BOOSTING, train_agreement=round(booster.train_agreement_, 4))
    policy = BoostedPolicy("firesim", FEATURE_NAMES, booster.trees_, weights.copy(), training)
    return TrainedPolicy(policy, planner, examples, seconds + time.perf_counter() - start, booster)
