"""The result of an allocation: which task each agent got."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

UNASSIGNED = -1


@dataclass(frozen=True)
class Assignment:
    """`task_of_agent[i]` is the task column agent i won, or -1 when it won none."""

    task_of_agent: np.ndarray
    total_profit: float

    @property
    def n_assigned(self) -> int:
        return int(np.count_nonzero(self.task_of_agent != UNASSIGNED))

    def pairs(self) -> list[tuple[int, int]]:
        """(agent, task) for every awarded pair, in agent order."""
        agents = np.flatnonzero(self.task_of_agent != UNASSIGNED)
        return [(int(a), int(self.task_of_agent[a])) for a in agents]

    @staticmethod
    def from_tasks(task_of_agent: np.ndarray, profits: np.ndarray) -> Assignment:
        task_of_agent = np.asarray(task_of_agent, dtype=np.int64)
        assigned = np.flatnonzero(task_of_agent != UNASSIGNED)
        total = float(profits[assigned, task_of_agent[assigned]].sum()) if assigned.size else 0.0
        return Assignment(task_of_agent, total)
