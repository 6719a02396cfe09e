"""Policies by the names the command line and the APIs take: `default`, `expert`, a policy file,
`planner:POLICY.yaml` or `rl:DIR/model.zip`.

Apart from `firesim.control.protocols` so that the simulation, which needs only the default, does
not import the expert, which drives the simulation. A name that is none of these is answered with
the nearest one ("did you mean"), and a file of another kind is named as such.

The policies themselves are imported when a name is resolved, so that a command line builds
its parser (and answers --help or a bad option) without loading the simulation.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from plumbing.inputs import InputError, short_path

if TYPE_CHECKING:
    from firesim.control.expert import Expert
    from firesim.control.planner import RolloutPlanner
    from firesim.control.protocols import DefaultPolicy
    from firesim.control.rl_controller import RLController
    from learner.boosting import BoostedPolicy
    from learner.policy import LinearPolicy

POLICY_HELP = ("default (nearest fire), expert (plans with the true fire model), iterated (the bundled policy of "
               "three rounds of expert iteration), a policy file (YAML, linear or boosted), planner:POLICY.yaml "
               "(rollouts on that policy's market) or rl:DIR/model.zip (a reinforcement-learning baseline, "
               "`firesim rl train`)")
PLANNER = "planner:"
RL_PREFIX = "rl:"
NAMED = ("default", "expert")
# Policies shipped with the package, by name. `iterated` is round 3 of
# `firesim iterate --rounds 3 --seed 1` (docs/guide/learning.md, "The iterated policy").
BUNDLED = {"iterated": "iterated.yaml"}
BUNDLED_FOLDER = Path(__file__).resolve().parents[1] / "data" / "policies"


def bundled_policy_path(name: str) -> Path | None:
    """The file of a bundled policy name, None for any other name."""
    return BUNDLED_FOLDER / BUNDLED[name] if name in BUNDLED else None


def resolve_policy(spec: str) -> DefaultPolicy | Expert | LinearPolicy | BoostedPolicy | RolloutPlanner | RLController:
    """A fresh policy (or controller) for one episode from its name.

    Files are validated on load (plumbing.inputs.InputError names the file and field).
    """
    from firesim.control.expert import Expert
    from firesim.control.planner import RolloutPlanner
    from firesim.control.protocols import DefaultPolicy
    from firesim.control.rl_controller import RLController

    if spec == "default":
        return DefaultPolicy()
    if spec == "expert":
        return Expert()
    if spec.startswith(PLANNER):
        return RolloutPlanner(load_firesim_policy(spec.removeprefix(PLANNER)), name=spec)
    if spec.startswith(RL_PREFIX):
        return RLController(spec.removeprefix(RL_PREFIX), name=spec)
    return load_firesim_policy(spec)


def load_firesim_policy(path: str | Path) -> LinearPolicy | BoostedPolicy:
    """A policy file of this domain, or a bundled policy by name (validated: its features and
    interactions must be firesim's)."""
    from firesim.control.spacing import INTERACTIONS
    from firesim.core.features import FEATURE_NAMES
    from learner.policy_file import load_policy

    path = bundled_policy_path(str(path)) or path
    if not Path(path).exists():
        raise InputError(_unknown_name(str(path)))
    return load_policy(path, domain="firesim", known_features=FEATURE_NAMES, known_interactions=INTERACTIONS)


def _unknown_name(spec: str) -> str:
    names = (*NAMED, *BUNDLED)
    if spec in NAMED:  # asked for where a file of weights is needed
        return (f"{spec!r} is a rule without a file of weights (expected a policy file or a bundled policy: "
                f"{', '.join(BUNDLED)})")
    near = difflib.get_close_matches(spec.lower(), names, n=1, cutoff=0.6)
    hint = f"; did you mean {near[0]!r}?" if near else ""
    return (f"{short_path(spec)}: no such file or policy name{hint} (expected {', '.join(names)}, a policy file, "
            f"{PLANNER}POLICY.yaml or {RL_PREFIX}DIR/model.zip)")


def policy_file(spec: str) -> str | None:
    """The file a policy name reads, if any."""
    if spec in NAMED:
        return None
    path = spec.removeprefix(PLANNER).removeprefix(RL_PREFIX)
    bundled = bundled_policy_path(path)
    return path if bundled is None else str(bundled)


def with_file(spec: str, place: Callable[[Path], str]) -> str:
    """The name with its file's path replaced by `place(path)`; names without a file of their
    own (default, expert, a bundled policy) are found the same way anywhere and stay as they are."""
    path = policy_file(spec)
    if path is None or bundled_policy_path(spec.removeprefix(PLANNER)) is not None:
        return spec
    prefix = next((p for p in (PLANNER, RL_PREFIX) if spec.startswith(p)), "")
    return prefix + place(Path(path))


def absolute(spec: str) -> str:
    """The name with its file made absolute (workers may run elsewhere)."""
    return with_file(spec, lambda path: str(path.resolve()))
