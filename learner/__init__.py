"""Learning the market's bias from demonstrated allocations (Maximum Margin Planning).

Domain-agnostic: it sees a domain only through training examples (DESIGN §3.1). The public API:

- `TrainingExample`: the protocol an example implements; `AllocationExample` (one-shot
  auctions), `InteractingExample` (one-shot, with a weighted pairwise term between the awarded
  tasks) and `SequentialExample` (one item at a time) implement it;
- `MaxMarginPlanner`: `fit(examples)` learns `weights_` so that each demonstration beats every
  other allocation by a loss-scaled margin;
- `LinearPolicy`: feature names and weights, `bias(features)`, saved to and loaded from YAML;
- `paired_summary`, `paired_test`: statistics of paired trials.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from plumbing.compiled_cache import keep_true_once

keep_true_once()  # numba's cached kernels dropped if their sources changed, before any is loaded

# Where each public name lives: imported on first use, so that a light module of the package
# (its limits, its policy files) does not pull in scipy and the compiled market.
_HOMES = {"AllocationExample": "learner.examples", "InteractingExample": "learner.examples",
          "MaxMarginPlanner": "learner.mmp", "LinearPolicy": "learner.policy", "TrainingExample": "learner.protocol",
          "SequentialExample": "learner.sequential", "paired_summary": "learner.statistics",
          "paired_test": "learner.statistics"}

__all__ = ["AllocationExample", "InteractingExample", "LinearPolicy", "MaxMarginPlanner", "SequentialExample",
           "TrainingExample",
           "paired_summary", "paired_test"]

if TYPE_CHECKING:
    from learner.examples import AllocationExample, InteractingExample
    from learner.mmp import MaxMarginPlanner
    from learner.policy import LinearPolicy
    from learner.protocol import TrainingExample
    from learner.sequential import SequentialExample
    from learner.statistics import paired_summary, paired_test


def __getattr__(name: str):
    if name not in _HOMES:
        raise AttributeError(f"module 'learner' has no attribute {name!r}")
    value = getattr(importlib.import_module(_HOMES[name]), name)
    globals()[name] = value
    return value
