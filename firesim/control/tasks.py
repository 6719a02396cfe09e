"""Pricing the tasks of one market round: features and the fixed part of every profit.

Shared by the simulation (every tick) and by demonstration scenes (for learning), so a
scene is priced exactly as the market would price it in an episode.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from firesim.core.features import TaskFeatures, TaskFeaturizer
from firesim.core.navigation import NavigationFields
from firesim.world.grid import Grid


@dataclass(frozen=True)
class TaskMarket:
    tasks: np.ndarray  # (n_tasks,) building indices
    features: TaskFeatures
    base: np.ndarray  # (n_agents, n_tasks) reward - travel time, seconds; -inf where unreachable
    travel_time: np.ndarray  # (n_agents, n_tasks) seconds


def price_tasks(grid: Grid, navigation: NavigationFields, featurizer: TaskFeaturizer, tasks: np.ndarray,
                burning: np.ndarray, health: np.ndarray, positions: np.ndarray, agent_speed: float,
                fire_reward: float, exact: np.ndarray | None = None) -> TaskMarket:
    """Every building in `tasks` priced for agents at `positions`.

    The default reward: `fire_reward` for each burning building, nothing for the others.
    exact: (n_tasks,) which tasks must be priced by their navigation fields in a large world.
    """
    cells = grid.flat_index(positions)
    travel_time = navigation.travel_distance(tasks, cells, exact) * (1.0 / agent_speed)
    features = featurizer(tasks, burning, health, travel_time)
    reward = fire_reward * burning[tasks]
    return TaskMarket(tasks, features, reward[None, :] - travel_time, travel_time)
