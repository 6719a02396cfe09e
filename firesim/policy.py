"""Policies steer the market with a bias per task computed from its features.

Any object with `name` and `bias(features: TaskFeatures) -> ndarray (n_tasks,)` is a
policy. The default adds nothing, so every agent goes to the nearest fire (the paper's
baseline); a learned policy (learner.LinearPolicy) gives bias = features @ w.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from firesim.features import TaskFeatures


class Policy(Protocol):
    name: str

    def bias(self, features: TaskFeatures) -> np.ndarray: ...


POLICY_HELP = "default (nearest fire), expert (plans with the true fire model) or a policy file (YAML)"


def resolve_policy(spec: str):
    """A fresh policy for one episode from its command-line name: default, expert or a file.

    Policy files are validated on load (learner.inputs.InputError names the file and field).
    """
    if spec == "default":
        return DefaultPolicy()
    if spec == "expert":
        from firesim.expert import Expert

        return Expert()
    from firesim.features import FEATURE_NAMES
    from learner.policy import LinearPolicy

    return LinearPolicy.load(spec, domain="firesim", known_features=FEATURE_NAMES)


class DefaultPolicy:
    """Equal reward for every burning building and no bias: the nearest fire wins."""

    name = "default"

    def bias(self, features: TaskFeatures) -> np.ndarray:
        return np.zeros(len(features.tasks))
