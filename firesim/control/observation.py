"""What a responder observes, bounded and scaled for a network, and which actions it may take.

One responder's observation is a flat float64 array of `observation_size(slots)`:

    [x / width, y / height,  then for each building slot b the columns OBSERVATION_COLUMNS]

`slots` is the town's number of buildings, or more (`max_buildings`): the slots past the town's
buildings are padding, all zero. The columns are the task features (FEATURE_NAMES, zero for a
building with no value left, which is no task; each clipped to FEATURE_HIGH, which only the
rarest outliers reach), then the building's health (0..1), whether it burns (0/1) and the
responder's travel time to its working ring in units of TRAVEL_UNIT seconds, clipped to
TRAVEL_CAP units (a building no path reaches reads TRAVEL_CAP and is masked). Every entry lies
in `observation_bounds`, finite on every town.

TRAVEL_UNIT is a power of two, so the market reading observations (`MarketPolicy`) gets the
market's own travel times back to the bit, and decides exactly as the market inside
`firesim run` (but for a building farther than TRAVEL_CAP units, priced at the cap).

The action mask of a responder (`int8`, slots + 1) is 1 for a building with value left that it
can reach and for hold (the last action, always allowed); 0 for a building burnt out, out of
reach, or a padding slot. A masked action is still accepted by the envs (a padding slot holds).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from firesim.control.market import MarketController, price_batch
from firesim.core import environment
from firesim.core.environment import Arrays, BatchState, Layout
from firesim.core.features import FEATURE_NAMES
from firesim.core.navigation import travel_row
from firesim.world.grid import cell_of
from market import UNASSIGNED

OBSERVATION_COLUMNS = (*FEATURE_NAMES, "health", "burning", "travel")
HEALTH, BURNING, TRAVEL = (len(FEATURE_NAMES) + k for k in range(3))  # by position: a feature is named health too
TRAVEL_UNIT = 64.0  # seconds of travel per unit of the travel column (a power of two: exact both ways)
TRAVEL_CAP = 16.0  # units: 1024 s, some 4 km on foot; no town here has a building so far
# Clip of each feature, far above what towns show (size: a building 32 times the town's mean footprint).
FEATURE_HIGH = {"fire": 1.0, "size": 32.0, "health": 1.0, "closest_task": 1.0, "closest_agent": 1.0,
                "blurred_size": 16.0, "blurred_health": 16.0, "constant": 1.0, "threatened_value": 16.0}
_COLUMN_HIGH = np.array([FEATURE_HIGH[n] for n in FEATURE_NAMES] + [1.0, 1.0, TRAVEL_CAP])


def observation_size(slots: int) -> int:
    return 2 + slots * len(OBSERVATION_COLUMNS)


def building_table(observation: np.ndarray, slots: int) -> np.ndarray:
    """The (slots, columns) view of one responder's observation (or (..., slots, columns) of a
    stack of them)."""
    return observation[..., 2:].reshape(*observation.shape[:-1], slots, len(OBSERVATION_COLUMNS))


def observation_bounds(slots: int) -> tuple[np.ndarray, np.ndarray]:
    """Low and high of every entry of one responder's observation: finite, as documented above."""
    low = np.zeros(observation_size(slots))
    high = np.concatenate([[1.0, 1.0], np.tile(_COLUMN_HIGH, slots)])
    return low, high


def state_size(agents: int, slots: int) -> int:
    return 2 * agents + slots * (HEALTH + 2 + agents)


def state_bounds(agents: int, slots: int) -> tuple[np.ndarray, np.ndarray]:
    """Low and high of `team_state`: the responders' positions, then per slot its features,
    health and burning, and every responder's travel time."""
    per_slot = np.concatenate([_COLUMN_HIGH[:BURNING + 1], np.full(agents, TRAVEL_CAP)])
    return np.zeros(state_size(agents, slots)), np.concatenate([np.ones(2 * agents), np.tile(per_slot, slots)])


def team_state(observations: np.ndarray, slots: int) -> np.ndarray:
    """(..., state_size) the global state of a team from its (..., agents, observation_size)
    observations: what every responder sees, each building once."""
    positions = observations[..., :2].reshape(*observations.shape[:-2], -1)
    table = building_table(observations, slots)  # (..., agents, slots, columns)
    shared = table[..., 0, :, :BURNING + 1]  # (..., slots, columns): the same for every responder
    travel = np.swapaxes(table[..., TRAVEL], -1, -2)  # (..., slots, agents)
    per_slot = np.concatenate([shared, travel], axis=-1).reshape(*observations.shape[:-2], -1)
    return np.concatenate([positions, per_slot], axis=-1)


def travel_seconds(table: np.ndarray, masks: np.ndarray) -> np.ndarray:
    """The travel times in seconds of (agents, tasks) travel columns, inf where the mask says out of reach."""
    seconds = table * TRAVEL_UNIT
    return np.where((masks == 0) & (table >= TRAVEL_CAP), np.inf, seconds)


class Observer:
    """Observations and action masks of a batch's episodes, priced by the default market
    (features carry no bias)."""

    def __init__(self) -> None:
        self._pricer = MarketController()

    def observe(self, layout: Layout, state: BatchState, episodes: np.ndarray, out: np.ndarray,
                masks: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """Write (len(episodes), agents, observation_size(slots)) observations into `out` and
        (len(episodes), agents, slots + 1) action masks into `masks` (episode episodes[i] into
        row i, or into row rows[i]); return `out`."""
        episodes = np.asarray(episodes, dtype=np.int64)
        rows = np.arange(episodes.size) if rows is None else np.asarray(rows, dtype=np.int64)
        pricing = self._pricer.price(layout, state, episodes)
        _observe(layout.arrays, layout.world_of, layout.episode_b_start, episodes, rows, state.health, state.burning,
                 state.asked, state.positions, layout.config.agent_speed, pricing.tasks, pricing.n_tasks,
                 pricing.features, pricing.travel, _COLUMN_HIGH, out, masks)
        return out

    def step_and_observe(self, layout: Layout, state: BatchState, targets: np.ndarray, out: np.ndarray,
                         masks: np.ndarray) -> BatchState | None:
        """`environment.step`, then `observe` of every episode (episode e into row e), the
        observations made inside the compiled tick, each part of the episodes on its own core;
        None (nothing stepped) where that cannot be: a large world's fields computed as asked,
        spaces stepped through pymunk."""
        if not layout.all_eager or layout.tick_context(state) is None:
            return None
        targets = np.asarray(targets, dtype=np.int64).reshape(state.targets.shape)
        pricing = self._pricer.pricing_for(layout)
        observing = (state.asked, pricing.static, pricing.cached_count, pricing.tasks, pricing.n_tasks,
                     pricing.travel, pricing.features, _COLUMN_HIGH, out, masks)
        after = environment.step_compiled(layout, state, _tick_and_observe, (observing,), targets,
                                          targets != UNASSIGNED)
        if not layout.poisson_compiled:  # the aftershocks were struck after the tick, in Python
            struck = [e for e in range(layout.n_episodes) if after.struck[e].size]
            if struck:
                self.observe(layout, after, struck, out, masks, rows=struck)
        return after


@njit(cache=True, nogil=True)
def _tick_and_observe(observing, context, changing):  # pragma: no cover - compiled
    """The tick of a job's episodes (`environment._tick_job`, its aftershocks struck), then their
    pricing by the default market and their observations (`_observe`, episode e into row e) of
    the state it made; returns the tick's count of aftershocks struck."""
    asked, static, cached_count, tasks, n_tasks, travel, features, column_high, out, masks = observing
    strikes = environment._tick_job(context, changing)
    arrays, world_of, episode_b_start, episodes, positions, speed, _, _ = environment.decision_inputs(context, changing)
    health, burning = changing[10], changing[11]  # the tick's outputs (`environment.tick_jobs`)
    price_batch(arrays, world_of, episode_b_start, episodes, health, burning, asked, positions, speed, static,
                cached_count, tasks, n_tasks, travel, features)
    _observe(arrays, world_of, episode_b_start, episodes, episodes, health, burning, asked, positions, speed, tasks,
             n_tasks, features, travel, column_high, out, masks)
    return strikes


@njit(cache=True, nogil=True)
def _observe(arrays: Arrays, world_of, episode_b_start, episodes, rows, health, burning, asked, positions, speed,
             tasks, n_tasks, features, travel_seconds, column_high, out, masks):  # pragma: no cover - compiled
    """Episode episodes[i]'s observations and masks into row rows[i], from the market's pricing
    of it (`price_batch`: its tasks, their features and travel seconds); the travel of a
    building with no value left, which is no task, is found here."""
    n_agents, n_features = positions.shape[1], features.shape[1]
    width = column_high.size
    inverse_speed = 1.0 / speed  # as the market prices: seconds = metres * (1 / speed)
    unit = 1.0 / TRAVEL_UNIT  # a power of two: units * TRAVEL_UNIT gives the seconds back exactly
    for i in range(episodes.size):
        e, row = episodes[i], rows[i]
        w = world_of[e]
        b0, b1 = episode_b_start[e], episode_b_start[e + 1]
        wb0, wb1 = arrays.b_start[w], arrays.b_start[w + 1]
        g0, n, count = arrays.g_start[w], b1 - b0, n_tasks[e]
        out[row] = 0.0
        masks[row] = 0
        spent = np.empty(n - count, dtype=np.int64)  # the buildings that are no task, in order
        first = 0
        for t in range(count):
            for b in range(first, tasks[b0 + t]):
                spent[b - t] = b
            first = tasks[b0 + t] + 1
        for b in range(first, n):
            spent[b - count] = b
        units, metres = np.empty(n), np.empty(n - count)
        cols = arrays.cols[w]
        n_rows = (arrays.g_start[w + 1] - g0) // cols
        inverse_cell = 1.0 / arrays.cell[w]
        seconds = travel_seconds[n_agents * b0:n_agents * b0 + n_agents * count].reshape((n_agents, count))
        for a in range(n_agents):
            row_of = out[row, a]
            x, y = positions[e, a, 0], positions[e, a, 1]
            row_of[0] = min(max(x * inverse_cell / cols, 0.0), 1.0)
            row_of[1] = min(max(y * inverse_cell / n_rows, 0.0), 1.0)
            for t in range(count):
                at = 2 + tasks[b0 + t] * width
                for k in range(n_features):
                    row_of[at + k] = min(features[b0 + t, k], column_high[k])
                units[tasks[b0 + t]] = seconds[a, t] * unit
            if spent.size:
                travel_row(arrays.fields, arrays.field_start[wb0:wb1], asked[b0:b1], spent,
                           cell_of(x, y, inverse_cell, cols, n_rows), arrays.nearest_passable[g0:],
                           cols, arrays.centroid[wb0:wb1], arrays.radius[wb0:wb1], arrays.cell[w],
                           metres)
                for k in range(spent.size):
                    units[spent[k]] = metres[k] * inverse_speed * unit  # travel_row gives metres of path
            for b in range(n):
                at = 2 + b * width + n_features
                row_of[at] = health[b0 + b]
                row_of[at + 1] = 1.0 if burning[b0 + b] else 0.0
                row_of[at + 2] = units[b] if units[b] < TRAVEL_CAP else TRAVEL_CAP
                masks[row, a, b] = 1 if health[b0 + b] > 0.0 and units[b] < np.inf else 0
            masks[row, a, masks.shape[2] - 1] = 1  # hold
