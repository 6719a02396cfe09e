"""Sequential single-item auction (greedy market allocation).

Each round awards the highest remaining (agent, task) profit: the agent is then out of
the market and the task's capacity drops by one. Ties go to the lowest agent index,
then the lowest task index, so the result is deterministic.

Rather than searching the whole matrix each round, every agent keeps its best open
task; after an award only the agents whose best task just closed look again. That
makes the auction O(agents x tasks) in the common case, which is what lets it keep up
with the optimal solver on large matrices.
"""

from __future__ import annotations

import numpy as np

from market.assignment import UNASSIGNED, Assignment


def _validated(profits: np.ndarray) -> np.ndarray:
    profits = np.asarray(profits, dtype=np.float64)
    if profits.ndim != 2:
        raise ValueError(f"profits must be a 2-D matrix (agents x tasks), got shape {profits.shape}")
    if np.isnan(profits).any() or np.isposinf(profits).any():
        raise ValueError("profits must be finite or -inf (never awarded); found NaN or +inf")
    return profits


def sequential_auction(profits: np.ndarray, capacity: int | np.ndarray = 1) -> Assignment:
    """Allocate tasks to agents by sequential single-item auction.

    profits: (n_agents, n_tasks); -inf means the pair is never awarded.
    capacity: how many agents each task may take (an int for all tasks, or one per task).
    """
    profits = _validated(profits)
    n_agents, n_tasks = profits.shape
    task_of_agent = np.full(n_agents, UNASSIGNED, dtype=np.int64)
    if n_agents == 0 or n_tasks == 0:
        return Assignment(task_of_agent, 0.0)
    remaining = np.broadcast_to(np.asarray(capacity, dtype=np.int64), (n_tasks,)).copy()
    if (remaining < 0).any():
        raise ValueError("capacity must be non-negative")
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
