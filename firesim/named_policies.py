"""Policies by the names the command line and the APIs take: default, expert or a policy file.

Apart from `firesim.policy` so that the simulation, which needs only the default, does not
import the expert, which drives the simulation.
"""

from __future__ import annotations

from firesim.expert import Expert
from firesim.features import FEATURE_NAMES
from firesim.policy import DefaultPolicy
from learner.policy import LinearPolicy

POLICY_HELP = "default (nearest fire), expert (plans with the true fire model) or a policy file (YAML)"


def resolve_policy(spec: str) -> DefaultPolicy | Expert | LinearPolicy:
    """A fresh policy for one episode from its name: default, expert or a file.

    Policy files are validated on load (plumbing.inputs.InputError names the file and field).
    """
    if spec == "default":
        return DefaultPolicy()
    if spec == "expert":
        return Expert()
    return LinearPolicy.load(spec, domain="firesim", known_features=FEATURE_NAMES)
