"""Task features for the game's market (DESIGN §5).

Tasks are (passage, role) pairs: index p is offense in passage p, index P + p defense in it.
Agents are auctioned one at a time; before each auction every task is described by what the
allocation would look like if this agent went there, so that statistics of the allocation so
far (mean and variance of agents per task, tasks used, offense and defense shares) differ
between tasks and can steer the choice.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FEATURE_NAMES = (
    "advantage", "rank_lowest", "rank_middle", "rank_highest", "offense", "defense",
    "offense_x_lowest", "offense_x_highest", "defense_x_lowest", "defense_x_highest",
    "offense_x_advantage", "defense_x_advantage", "agents_here", "task_empty", "mean_per_task",
    "variance_per_task", "tasks_used", "offense_share", "defense_share", "defense_x_agents_here",
    "defense_x_advantage_x_agents_here", "offense_x_agents_here", "constant",
)


def task_features(advantages: np.ndarray, counts: np.ndarray, n_agents: int) -> np.ndarray:
    """(2P, d) features of each task for the next agent, given `counts` (2P,) placed so far."""
    p = len(advantages)
    rank = np.argsort(np.argsort(advantages, kind="stable"), kind="stable")  # 0 = lowest
    lowest, highest = rank == 0, rank == p - 1
    middle = ~lowest & ~highest
    offense = np.r_[np.ones(p), np.zeros(p)]
    defense = 1.0 - offense
    tile = np.r_
    after = counts[None, :] + np.eye(2 * p)  # the allocation if the agent took task k (row k)
    placed = after.sum(axis=1)
    values = np.column_stack([
        tile[advantages, advantages],
        tile[lowest, lowest], tile[middle, middle], tile[highest, highest],
        offense, defense,
        offense * tile[lowest, lowest], offense * tile[highest, highest],
        defense * tile[lowest, lowest], defense * tile[highest, highest],
        offense * tile[advantages, advantages], defense * tile[advantages, advantages],
        (counts + 1) / n_agents, (counts == 0).astype(float),
        after.mean(axis=1) / n_agents, _variance(after, n_agents),
        (after > 0).mean(axis=1), after[:, :p].sum(axis=1) / placed, after[:, p:].sum(axis=1) / placed,
        defense * (counts + 1) / n_agents, defense * tile[advantages, advantages] * (counts + 1) / n_agents,
        offense * (counts + 1) / n_agents,
        np.ones(2 * p),
    ])
    return values.astype(float)


def _variance(counts: np.ndarray, n_agents: int) -> np.ndarray:
    """Each row's variance of whole counts over n_agents, (n·Σc² − (Σc)²) / (n²·n_agents), from
    exact integer sums in one rounding: the same allocation in any order gives the same bits
    (numpy's two-pass variance can differ by a rounding, enough to cross a tree's split)."""
    n = counts.shape[1]
    whole = counts.astype(np.int64)
    return (n * (whole * whole).sum(axis=1) - whole.sum(axis=1) ** 2) / float(n * n * n_agents)


def placement_order(offense: np.ndarray, defense: np.ndarray, advantages: np.ndarray) -> list[int]:
    """The demonstrated allocation as a sequence of task indices, in a consistent order:
    defenders first, from the lowest advantage up, then offense from the highest down."""
    p = len(advantages)
    up = np.argsort(advantages, kind="stable")
    order: list[int] = []
    for passage in up:
        order += [p + int(passage)] * int(defense[passage])
    for passage in up[::-1]:
        order += [int(passage)] * int(offense[passage])
    return order


def market_allocation(bias, advantages: np.ndarray, n_agents: int) -> tuple[np.ndarray, np.ndarray]:
    """The market steered by a bias (weights: features @ weights; or a function of the (2P, d)
    features): agents auctioned one at a time."""
    counts = np.zeros(2 * len(advantages), dtype=np.int64)
    for step in market_placements(bias, advantages, n_agents):
        counts[step.task] += 1
    p = len(advantages)
    return counts[:p], counts[p:]


@dataclass(frozen=True)
class Placement:
    task: int  # 0..P-1 offense in passage k, P..2P-1 defense in passage k - P
    score: float
    runner_up: int
    runner_up_score: float


def market_placements(bias, advantages: np.ndarray, n_agents: int) -> list[Placement]:
    """Each auction of the sequential market: the task it awarded, its score, and the runner-up's.
    `bias` is weights on FEATURE_NAMES or a function of the tasks' (2P, d) features."""
    score = bias if callable(bias) else (lambda features: features @ bias)
    counts = np.zeros(2 * len(advantages), dtype=np.int64)
    steps = []
    for _ in range(n_agents):
        scores = score(task_features(advantages, counts, n_agents))
        order = np.argsort(-scores, kind="stable")  # the first of equal scores wins, as argmax
        steps.append(Placement(int(order[0]), float(scores[order[0]]), int(order[1]), float(scores[order[1]])))
        counts[order[0]] += 1
    return steps


def task_name(task: int, passages: int) -> str:
    return f"offense in passage {task}" if task < passages else f"defense in passage {task - passages}"
