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
    if profits.size <= _SORTED_UP_TO:
        return _auction_sorted(profits, remaining)
    return _auction_rowwise(profits, remaining)


def _auction_sorted(profits: np.ndarray, remaining: np.ndarray) -> Assignment:
    n_agents, n_tasks = profits.shape
    flat = profits.ravel()
    order = np.argsort(-flat, kind="stable")  # stable: equal profits keep row-major order
    order = order[flat[order] > -np.inf]
    task_of_agent = [UNASSIGNED] * n_agents
    capacity = remaining.tolist()
    total, left = 0.0, n_agents
    for pair in order.tolist():
        agent, task = divmod(pair, n_tasks)
        if task_of_agent[agent] != UNASSIGNED or capacity[task] == 0:
            continue
        task_of_agent[agent] = task
        capacity[task] -= 1
        total += flat[pair]
        left -= 1
        if left == 0:
            break
    return Assignment(np.array(task_of_agent, dtype=np.int64), float(total))


def _auction_rowwise(profits: np.ndarray, remaining: np.ndarray) -> Assignment:
    n_agents = profits.shape[0]
    task_of_agent = np.full(n_agents, UNASSIGNED, dtype=np.int64)
    open_profits = profits.copy()
    open_profits[:, remaining == 0] = -np.inf
    best_task = np.argmax(open_profits, axis=1)
    best_profit = open_profits[np.arange(n_agents), best_task]
    total = 0.0
    for _ in range(n_agents):
        agent = int(np.argmax(best_profit))
        profit = best_profit[agent]
        if profit == -np.inf:
            break
        task = int(best_task[agent])
        task_of_agent[agent] = task
        total += float(profit)
        best_profit[agent] = -np.inf
        remaining[task] -= 1
        if remaining[task] == 0:
            open_profits[:, task] = -np.inf
            stale = np.flatnonzero((best_task == task) & (task_of_agent == UNASSIGNED))
            if stale.size:
                rows = open_profits[stale]
                best_task[stale] = np.argmax(rows, axis=1)
                best_profit[stale] = rows[np.arange(stale.size), best_task[stale]]
    return Assignment(task_of_agent, total)
