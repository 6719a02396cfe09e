"""Waiting apart: where responders wait while nothing burns, and a teacher of it.

A per-task bias ranks the same buildings first for every responder, so between fires the
market sends all of them to the same dense block. The policy's `waiting_apart` interaction
spaces them out: while nothing in the episode burns, each award re-prices every other building
by w·exp(−d / SPACING_SCALE) (d between centroids, zero beyond SPACING_CUTOFF): the
learner's `market.interacting_auction` on `spacing_kernel`, compiled for the market's tick as
`space_awards`. Since aftershocks strike buildings uniformly, waiting places pay
by how well they cover the next ignition: `coverage_allocation` is the teacher of idle states
in expert iteration (the rollout planner does not weigh them; docs/expert_iteration.md).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numba import njit
from scipy.optimize import linear_sum_assignment

from firesim.control.tasks import TaskMarket
from firesim.world.town import World

WAITING_APART = "waiting_apart"
INTERACTIONS = (WAITING_APART,)  # the interactions a firesim policy may carry
INTERACTION_MEANINGS = {WAITING_APART: "while nothing burns, each award re-prices every other building by "
                                       "w·exp(-distance / 20 m): negative spaces the waiting responders apart"}
SPACING_SCALE = 20.0  # metres
SPACING_CUTOFF = 3 * SPACING_SCALE
TRAVEL_WEIGHT = 0.1  # metres of mean coverage distance that one second of mean travel to the waiting places costs
_EXHAUSTIVE_UP_TO = 20_000  # sets of waiting places searched exhaustively; beyond, greedy then swaps


def spacing_kernel(world: World) -> np.ndarray:
    """(B, B) exp(-d / SPACING_SCALE) between building centroids, zero on the diagonal and beyond the cutoff."""
    centroids = np.array([b.centroid for b in world.buildings], dtype=float).reshape(-1, 2)
    distance = np.hypot(*(centroids[:, None, :] - centroids[None, :, :]).transpose(2, 0, 1))  # as space_awards
    kernel = np.where(distance <= SPACING_CUTOFF, np.exp(-distance / SPACING_SCALE), 0.0)
    np.fill_diagonal(kernel, 0.0)
    return kernel


@njit(cache=True, nogil=True)
def space_awards(profits, centroids, weight, won):  # pragma: no cover - compiled
    """The market's auction while nothing burns, with the waiting_apart interaction: after each
    award of task t, every open task j's profit changes by weight x exp(-d(t, j) / SPACING_SCALE)
    (d between `centroids` (tasks, 2), zero beyond SPACING_CUTOFF). As
    `market.interacting_auction` on `spacing_kernel`, compiled for the market's every tick:
    ties go to the lowest agent, then the lowest task. profits (agents, tasks) is consumed."""
    n_agents, n_tasks = profits.shape
    won[:] = -1
    for _ in range(min(n_agents, n_tasks)):
        best, agent, task = -np.inf, -1, -1
        for a in range(n_agents):
            for j in range(n_tasks):
                if profits[a, j] > best:
                    best, agent, task = profits[a, j], a, j
        if agent < 0:
            break
        won[agent] = task
        for j in range(n_tasks):
            profits[agent, j] = -np.inf
        for a in range(n_agents):
            profits[a, task] = -np.inf
        for j in range(n_tasks):
            d = math.hypot(centroids[task, 0] - centroids[j, 0], centroids[task, 1] - centroids[j, 1])
            if j != task and d <= SPACING_CUTOFF:
                change = weight * math.exp(-d / SPACING_SCALE)
                for a in range(n_agents):
                    profits[a, j] += change


def coverage_allocation(world: World, health: np.ndarray, market: TaskMarket) -> np.ndarray:
    """The waiting places (building indices, one per responder, in responder order) that best
    cover the next ignition: the value-weighted mean distance from every building with value
    left to its nearest responder, plus TRAVEL_WEIGHT x the mean travel time to get there."""
    tasks = market.tasks
    travel = np.where(np.isfinite(market.travel_time), market.travel_time, 1e9)  # (agents, tasks) seconds
    n_agents = travel.shape[0]
    if len(tasks) <= n_agents:
        rows, cols = linear_sum_assignment(travel)
        allocation = np.full(n_agents, -1, dtype=np.int64)
        allocation[rows] = tasks[cols]
        return allocation
    centroids = np.array([world.buildings[int(b)].centroid for b in tasks], dtype=float)
    distance = np.hypot(*(centroids[:, None, :] - centroids[None, :, :]).transpose(2, 0, 1))
    value = np.array([world.buildings[int(b)].area for b in tasks]) * np.asarray(health)[tasks]
    weight = value / value.sum()

    def cost(places: tuple[int, ...]) -> tuple[float, np.ndarray, np.ndarray]:
        columns = list(places)
        rows, cols = linear_sum_assignment(travel[:, columns])
        cover = float(weight @ distance[columns].min(axis=0))
        return cover + TRAVEL_WEIGHT * float(travel[rows, np.array(columns)[cols]].mean()), rows, cols

    if math.comb(len(tasks), n_agents) <= _EXHAUSTIVE_UP_TO:
        best = min(itertools.combinations(range(len(tasks)), n_agents), key=lambda places: cost(places)[0])
    else:
        best = _greedy_then_swaps(len(tasks), n_agents, lambda places: cost(places)[0])
    _, rows, cols = cost(best)
    allocation = np.full(n_agents, -1, dtype=np.int64)
    allocation[rows] = tasks[np.array(best)[cols]]
    return allocation


def _greedy_then_swaps(n: int, k: int, cost) -> tuple[int, ...]:
    """Add the place that lowers the cost most, k times; then swap a place for another while that helps."""
    places: list[int] = []
    for _ in range(k):
        places.append(min((p for p in range(n) if p not in places), key=lambda p: cost(tuple(places + [p]))))
    current, improved = cost(tuple(places)), True
    while improved:
        improved = False
        for i, p in itertools.product(range(k), range(n)):
            if p in places:
                continue
            trial = places[:i] + [p] + places[i + 1:]
            value = cost(tuple(trial))
            if value < current - 1e-12:
                places, current, improved = trial, value, True
    return tuple(sorted(places))


__all__ = ["INTERACTIONS", "INTERACTION_MEANINGS", "SPACING_SCALE", "WAITING_APART", "coverage_allocation",
           "space_awards", "spacing_kernel"]
