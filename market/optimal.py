"""Optimal assignment (Hungarian method), the baseline the auction is measured against."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from market.assignment import UNASSIGNED, Assignment
from market.auction import _validated

# Stands in for -inf, which linear_sum_assignment cannot take; no optimum ever uses it,
# since every agent has a zero-profit way out (staying unassigned).
_FORBIDDEN = -1e18


def optimal_assignment(profits: np.ndarray, fill: bool = False) -> Assignment:
    """The assignment (at most one task per agent and one agent per task) of maximal total profit.

    Pairs with profit -inf are never awarded. With fill=False an agent may stay unassigned
    (profit 0): the optimum over matchings of any size, an upper bound on every auction result.
    With fill=True, as many agents as possible are assigned first (as the auction does, even at
    a negative profit) and the total is maximal among those assignments.
    """
    profits = _validated(profits)
    n_agents, n_tasks = profits.shape
    task_of_agent = np.full(n_agents, UNASSIGNED, dtype=np.int64)
    if n_agents == 0 or n_tasks == 0:
        return Assignment(task_of_agent, 0.0)
    finite = np.isfinite(profits)
    if fill:
        if not finite.any():
            return Assignment(task_of_agent, 0.0)
        spread = float(profits[finite].max() - profits[finite].min())
        bonus = (spread + 1.0) * (min(n_agents, n_tasks) + 1)  # one more pair outweighs any profit gain
        rows, cols = linear_sum_assignment(np.where(finite, profits + bonus, _FORBIDDEN), maximize=True)
        keep = finite[rows, cols]
        task_of_agent[rows[keep]] = cols[keep]
        return Assignment.from_tasks(task_of_agent, profits)
    # One private "stay idle" column per agent, worth 0 to it and forbidden to the others.
    idle = np.full((n_agents, n_agents), _FORBIDDEN)
    np.fill_diagonal(idle, 0.0)
    priced = np.hstack([np.where(np.isfinite(profits), profits, _FORBIDDEN), idle])
    rows, cols = linear_sum_assignment(priced, maximize=True)
    real = cols < n_tasks
    task_of_agent[rows[real]] = cols[real]
    return Assignment.from_tasks(task_of_agent, profits)
