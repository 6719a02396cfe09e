"""Opponents: anything with allocate(advantages, n_agents, rng) -> (offense, defense) (DESIGN §3.2).

Built in: `blitz` puts every agent on offense in the passage of highest advantage; `sneaky`
spreads every agent on offense over the passages of lower advantage. A user brings their own
as MODULE:NAME, a callable (importable from the current directory) returning an opponent.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path
from typing import Protocol

import numpy as np

from learner.inputs import InputError


class Opponent(Protocol):
    def allocate(self, advantages: np.ndarray, n_agents: int,
                 rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]: ...


class Blitz:
    name = "blitz"

    def allocate(self, advantages, n_agents, rng):
        offense = np.zeros(len(advantages), dtype=np.int64)
        offense[int(np.argmax(advantages))] = n_agents
        return offense, np.zeros_like(offense)


class Sneaky:
    name = "sneaky"

    def allocate(self, advantages, n_agents, rng):
        order = np.argsort(advantages, kind="stable")[:-1]  # every passage but the strongest
        offense = np.zeros(len(advantages), dtype=np.int64)
        share, extra = divmod(n_agents, len(order))
        offense[order] = share
        offense[order[:extra]] += 1  # the weakest passages take the remainder
        return offense, np.zeros_like(offense)


BUILT_IN = {"blitz": Blitz, "sneaky": Sneaky}


def resolve_opponent(spec: str) -> Opponent:
    """A built-in name or MODULE:NAME; errors name the option and what was expected."""
    if spec in BUILT_IN:
        return BUILT_IN[spec]()
    if ":" not in spec:
        raise InputError(f"--opponent: expected blitz, sneaky or MODULE:NAME, got {spec!r}")
    module_name, _, attribute = spec.partition(":")
    if str(Path.cwd()) not in sys.path:
        sys.path.insert(0, str(Path.cwd()))
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # noqa: BLE001 - any import failure is the user's module's
        raise InputError(f"--opponent: cannot import module {module_name!r} ({type(exc).__name__}: {exc})") from None
    factory = getattr(module, attribute, None)
    if not callable(factory):
        raise InputError(f"--opponent: {module_name} has no callable {attribute!r}")
    opponent = factory()
    if not callable(getattr(opponent, "allocate", None)):
        raise InputError(f"--opponent: {spec}() must return an object with allocate(advantages, n_agents, rng)")
    return opponent


def checked_allocation(opponent: Opponent, advantages: np.ndarray, n_agents: int,
                       rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """The opponent's allocation, refused cleanly when it breaks the rules."""
    offense, defense = (np.asarray(x) for x in opponent.allocate(advantages, n_agents, rng))
    if offense.shape != advantages.shape or defense.shape != advantages.shape:
        raise InputError(f"--opponent: allocate must return two arrays of {len(advantages)} counts")
    if (offense < 0).any() or (defense < 0).any() or offense.sum() + defense.sum() != n_agents:
        raise InputError(f"--opponent: allocate must place exactly {n_agents} agents, none negative")
    return offense.astype(np.int64), defense.astype(np.int64)
