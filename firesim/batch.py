"""Many episodes in lockstep: the environment core stepped by each episode's controller.

Episodes that share a controller (every learned-policy episode of a comparison, say) are
decided together in one compiled pass; an expert decides for its own episode.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from firesim import environment
from firesim.environment import BatchState, Layout


def run_batch(layout: Layout, seeds: Sequence[int | np.random.SeedSequence], controllers: Sequence, ticks: int,
              on_tick=None) -> list[float]:
    """Play every episode of the layout for `ticks` ticks, episode e with seeds[e] and
    controllers[e]; returns each episode's value remaining. on_tick(state) after each tick."""
    state = environment.reset(layout, seeds)
    groups: dict[int, tuple[object, list[int]]] = {}
    for e, controller in enumerate(controllers):
        groups.setdefault(id(controller), (controller, []))[1].append(e)
    plan = [(controller, np.array(episodes, dtype=np.int64)) for controller, episodes in groups.values()]
    for _ in range(ticks):
        state = step_all(layout, state, plan)
        if on_tick is not None:
            on_tick(state)
    return [environment.value_remaining(layout, state, e) for e in range(layout.n_episodes)]


def step_all(layout: Layout, state: BatchState, plan: Sequence[tuple[object, np.ndarray]]) -> BatchState:
    """One tick: every controller decides for its episodes, then the core steps them all."""
    targets = np.empty(state.targets.shape, dtype=np.int64)
    for controller, episodes in plan:
        targets[episodes] = controller.decide(layout, state, episodes)
    return environment.step(layout, state, targets)
