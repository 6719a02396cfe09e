"""The fire domain's training pipeline: demonstration files -> examples -> MMP -> a policy.

One home for it: `firesim train`, `firesim demo` and the bench all train through
`train_policy`, with the settings below unless told otherwise.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from firesim.demos import ScenePricer, bundled_path, load_demos
from firesim.features import FEATURE_NAMES
from learner.examples import AllocationExample
from learner.mmp import MaxMarginPlanner
from learner.policy import LinearPolicy

# Profits are in seconds and features about 0..1, so the bias must reach tens of seconds to
# change a choice; a constant step of 10 s gets there.
TRAINING = {"regularization": 0.001, "step_size": 10.0, "schedule": "constant", "loss_scale": 10.0}


@dataclass(frozen=True)
class TrainedPolicy:
    policy: LinearPolicy
    planner: MaxMarginPlanner  # fitted: weights_, objective_curve_, agreement_curve_, train_agreement_
    examples: list[AllocationExample]
    seconds: float  # of fitting alone


def demonstration_examples(paths: Sequence[str | Path], inference: str = "auction") -> list[AllocationExample]:
    """Every demonstration of the files as a training example, priced as the market prices a tick."""
    pricer = ScenePricer()
    return [pricer.example(d, inference=inference) for path in paths for d in load_demos(path).demonstrations]


def train_policy(paths: Sequence[str | Path] | None = None, iterations: int = 500, *,
                 regularization: float = TRAINING["regularization"], step_size: float = TRAINING["step_size"],
                 schedule: str = TRAINING["schedule"], loss_scale: float = TRAINING["loss_scale"],
                 averaging: bool = True, inference: str = "auction",
                 on_iteration: Callable[[int], None] | None = None) -> TrainedPolicy:
    """MMP on the demonstration files (default: the six bundled scenes)."""
    paths = list(paths) if paths else [bundled_path()]
    examples = demonstration_examples(paths, inference)
    settings = {"iterations": iterations, "regularization": regularization, "step_size": step_size,
                "schedule": schedule, "loss_scale": loss_scale, "averaging": averaging}
    planner = MaxMarginPlanner(**settings)
    start = time.perf_counter()
    planner.fit(examples, on_iteration=on_iteration)
    seconds = time.perf_counter() - start
    training = dict(settings, inference=inference, demonstrations=[str(p) for p in paths], examples=len(examples),
                    train_agreement=round(planner.train_agreement_, 4))
    return TrainedPolicy(LinearPolicy("firesim", FEATURE_NAMES, planner.weights_, training), planner, examples,
                         seconds)
