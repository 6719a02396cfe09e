"""Sequential single-item auction (greedy market allocation).

Each round awards the highest remaining (agent, task) profit: the agent is then out of
the market and the task's capacity drops by one. Ties go to the lowest agent index, then
the lowest task index, so the result is deterministic.

Two equivalent implementations, chosen by size: small matrices (a tick of the fire
domain) walk the pairs in sorted order, which costs a handful of numpy calls; large ones
keep every agent's best open task and, after an award, re-price only the agents whose best
task just closed, which makes the auction O(agents x tasks) in the common case.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from market.assignment import UNASSIGNED, Assignment

_SORTED_UP_TO = 2048  # matrix entries; above this the row-wise method is faster


def _validated(profits: np.ndarray) -> np.ndarray:
    profits = np.asarray(profits, dtype=np.float64)
    if profits.ndim != 2:
        raise ValueError(f"profits must be a 2-D matrix (agents x tasks), got shape {profits.shape}")
    if not (profits < np.inf).all():
        raise ValueError("profits must be finite or -inf (never awarded); found NaN or +inf")
    return profits


def sequential_auction(profits: np.ndarray, capacity: int | np.ndarray = 1) -> Assignment:
    """Allocate tasks to agents by sequential single-item auction.

    profits: (n_agents, n_tasks); -inf means the pair is never awarded.
    capacity: how many agents each task may take (an int for all tasks, or one per task).
    """
    profits = _validated(profits)
    n_agents, n_tasks = profits.shape
    if n_agents == 0 or n_tasks == 0:
        return Assignment(np.full(n_agents, UNASSIGNED, dtype=np.int64), 0.0)
    if isinstance(capacity, (int, np.integer)):
        if capacity < 0:
            raise ValueError("capacity must be non-negative")
        remaining = np.full(n_tasks, capacity, dtype=np.int64)
    else:
        remaining = np.broadcast_to(np.asarray(capacity, dtype=np.int64), (n_tasks,)).copy()
        if (remaining < 0).any():
            raise ValueError("capacity must be non-negative")
    task_of_agent = np.empty(n_agents, dtype=np.int64)
    total = auction_into(np.ascontiguousarray(profits), remaining, task_of_agent)
    return Assignment(task_of_agent, float(total))


def interacting_auction(profits: np.ndarray, interaction: np.ndarray) -> Assignment:
    """The sequential auction (one agent a task) where each award re-prices the open tasks:
    after task t is awarded, every open task j's profit changes by interaction[t, j] for every
    agent. A zero interaction is `sequential_auction`; a negative one spreads the awards out.
    The total is the awarded profits with the pairwise terms of the awarded tasks (each pair once).

    profits: (n_agents, n_tasks), finite or -inf; interaction: (n_tasks, n_tasks), finite.
    """
    profits = _validated(profits).copy()
    interaction = np.asarray(interaction, dtype=np.float64)
    n_agents, n_tasks = profits.shape
    if interaction.shape != (n_tasks, n_tasks) or not np.isfinite(interaction).all():
        raise ValueError(f"interaction must be a finite ({n_tasks}, {n_tasks}) matrix, got shape {interaction.shape}")
    task_of_agent = np.empty(n_agents, dtype=np.int64)
    total = interacting_auction_into(profits, interaction, task_of_agent)
    return Assignment(task_of_agent, total)


@njit(cache=True, nogil=True)
def interacting_auction_into(profits, interaction, task_of_agent):  # pragma: no cover - compiled
    """`interacting_auction` compiled, on a matrix it consumes (a copy of the caller's): writes
    each agent's task column (or -1) into task_of_agent and returns the total."""
    n_agents, n_tasks = profits.shape
    task_of_agent[:] = UNASSIGNED
    total = 0.0
    for _ in range(min(n_agents, n_tasks)):
        agent, task, best = 0, 0, profits[0, 0]  # the first highest, row-major, as np.argmax finds it
        for a in range(n_agents):
            for t in range(n_tasks):
                if profits[a, t] > best:
                    agent, task, best = a, t, profits[a, t]
        if best == -np.inf:
            break
        task_of_agent[agent] = task
        total += best
        profits[agent, :] = -np.inf
        profits[:, task] = -np.inf
        for a in range(n_agents):  # -inf stays -inf
            for t in range(n_tasks):
                profits[a, t] += interaction[task, t]
    return total


@njit(cache=True, nogil=True)
def auction_into(profits, remaining, task_of_agent):  # pragma: no cover - compiled
    """The auction on a finite-or--inf (agents x tasks) matrix, compiled, for callers that run many
    (one per episode of a batch). Writes each agent's task column (or -1) into task_of_agent,
    consumes `remaining` (capacity per task) and returns the total profit awarded."""
    task_of_agent[:] = UNASSIGNED
    if profits.size == 0:
        return 0.0
    if profits.size <= _SORTED_UP_TO:
        return _auction_sorted(profits, remaining, task_of_agent)
    return _auction_rowwise(profits, remaining, task_of_agent)


@njit(cache=True, nogil=True)
def _auction_sorted(profits, remaining, task_of_agent):  # pragma: no cover - compiled
    n_agents, n_tasks = profits.shape
    flat = profits.ravel()
    order = np.argsort(-flat, kind="mergesort")  # stable: equal profits keep row-major order
    total, left = 0.0, n_agents
    for pair in order:
        if flat[pair] == -np.inf:
            break
        agent, task = pair // n_tasks, pair % n_tasks
        if task_of_agent[agent] != UNASSIGNED or remaining[task] == 0:
            continue
        task_of_agent[agent] = task
        remaining[task] -= 1
        total += flat[pair]
        left -= 1
        if left == 0:
            break
    return total


@njit(cache=True, nogil=True)
def _auction_rowwise(profits, remaining, task_of_agent):  # pragma: no cover - compiled
    """Keeps every agent's best open task; after an award re-prices only the agents whose best
    task just closed, which makes the auction O(agents x tasks) in the common case."""
    n_agents, n_tasks = profits.shape
    best_task = np.empty(n_agents, dtype=np.int64)
    best_profit = np.empty(n_agents)
    for agent in range(n_agents):
        best_task[agent], best_profit[agent] = _best_open(profits[agent], remaining)
    total = 0.0
    for _ in range(n_agents):
        agent = int(np.argmax(best_profit))
        profit = best_profit[agent]
        if profit == -np.inf:
            break
        task = best_task[agent]
        task_of_agent[agent] = task
        total += profit
        best_profit[agent] = -np.inf
        remaining[task] -= 1
        if remaining[task] == 0:
            for other in range(n_agents):
                if best_task[other] == task and task_of_agent[other] == UNASSIGNED:
                    best_task[other], best_profit[other] = _best_open(profits[other], remaining)
    return total


@njit(cache=True, nogil=True, inline="always")
def _best_open(row, remaining):  # pragma: no cover - compiled
    """The first task of highest profit among those with capacity left (-inf if none)."""
    best, value = 0, -np.inf
    found = False
    for task in range(row.size):
        if remaining[task] > 0 and (not found or row[task] > value):
            best, value, found = task, row[task], True
    return best, value
