"""Why the market chose what it chose: each profit taken apart into reward, travel cost and
bias, and the bias into each feature's share (weight × feature value, in seconds).

Profit for responder a and building k = reward(k) − travel_time(a, k) + bias(k), with
bias(k) = Σ_i w_i f_ki for a linear policy; the default policy's bias is zero, so its
explanations say so: travel cost alone decided. A policy's `waiting_apart` interaction
(`firesim.control.spacing`) also re-prices buildings while nothing burns, by what was awarded before
them; these parts leave it out, so they explain the idle choices of such a policy only in part.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from firesim.control.protocols import Controller, Policy, weights_of
from firesim.control.tasks import TaskMarket
from learner.protocol import feature_matrix


@dataclass(frozen=True)
class ProfitParts:
    building: int
    reward: float  # seconds of travel the task is worth
    travel: float  # seconds
    bias: float  # seconds
    shares: tuple[tuple[str, float], ...]  # (feature, seconds of bias), largest first

    @property
    def profit(self) -> float:
        return self.reward - self.travel + self.bias


def contributions(policy: Policy | Controller, market: TaskMarket) -> np.ndarray | None:
    """(n_tasks, d) each feature's share of each task's bias, or None for a policy without
    weights (the default: no bias at all)."""
    linear = weights_of(policy)
    if linear is None:
        return None
    names, weights = linear
    return feature_matrix(market.features, names) * weights[None, :]


def profit_parts(market: TaskMarket, bias: np.ndarray, shares: np.ndarray | None, names: tuple[str, ...],
                 agent: int, column: int, top: int = 3) -> ProfitParts:
    travel = float(market.travel_time[agent, column])
    reward = float(market.base[agent, column] + travel) if np.isfinite(travel) else 0.0
    found: tuple[tuple[str, float], ...] = ()
    if shares is not None:
        row = shares[column]
        order = np.argsort(-np.abs(row), kind="stable")[:top]
        found = tuple((names[i], float(row[i])) for i in order if abs(row[i]) >= 0.5)
    return ProfitParts(int(market.tasks[column]), reward, travel, float(bias[column]), found)


def explain(market: TaskMarket, bias: np.ndarray, shares: np.ndarray | None, names: tuple[str, ...],
            agent: int, building: int, taken: set[int]) -> tuple[ProfitParts, ProfitParts | None]:
    """The chosen task's parts, and those of the best task the agent passed over: the highest
    profit among the tasks still open to it (not `taken` by another responder this tick), of
    the same kind (a fire for a fire) where there is one, since that is the choice that was made."""
    columns = {int(b): j for j, b in enumerate(market.tasks)}
    column = columns[building]
    chosen = profit_parts(market, bias, shares, names, agent, column)
    closed = np.isin(market.tasks, np.array(sorted(taken | {building}), dtype=np.int64))
    profits = np.where(closed, -np.inf, market.base[agent] + bias)
    burning = market.features.column("fire") > 0
    alike = np.where(burning == burning[column], profits, -np.inf)
    pick = alike if np.isfinite(alike).any() else profits
    if not np.isfinite(pick).any():
        return chosen, None
    return chosen, profit_parts(market, bias, shares, names, agent, int(np.argmax(pick)))


def describe(parts: ProfitParts, ids: list[str], weighted: bool, first: bool = True) -> str:
    """'b7: 1011 s = reward 1000 - travel 31 + bias +42 (health +21, ...)', all in seconds."""
    if not weighted:
        bias = " + bias 0 (default policy: travel cost only)" if first else ""
    else:
        detail = ", ".join(f"{name} {value:+.0f}" for name, value in parts.shares)
        bias = f" + bias {parts.bias:+.0f}" + (f" ({detail})" if detail else "")
    return f"{ids[parts.building]}: {parts.profit:.0f} s = reward {parts.reward:.0f} - travel {parts.travel:.0f}{bias}"


def why_line(agent: int, chosen: ProfitParts, passed: ProfitParts | None, ids: list[str], weighted: bool) -> str:
    """One re-assignment in words: the chosen task's profit decomposition and the runner-up's."""
    text = f"a{agent} -> {describe(chosen, ids, weighted)}"
    if passed is None:
        return text + "; no other task open to it"
    reason = f"; passed over {describe(passed, ids, weighted, first=False)}"
    if chosen.travel - passed.travel >= 0.5:  # "0 s nearer" says nothing
        reason += f" ({chosen.travel - passed.travel:.0f} s nearer)"
    return text + reason


def bias_labels(ids: list[str], tasks: np.ndarray, bias: np.ndarray, shares: np.ndarray | None,
                names: tuple[str, ...], top: int = 3) -> list[str]:
    """The text shown on each building: its bias now and the features that make it."""
    labels = [f"{i}: no task" for i in ids]
    if shares is None:
        for building in tasks:
            labels[building] = f"{ids[building]}: bias 0 (default policy)"
        return labels
    order = np.argsort(-np.abs(shares), axis=1, kind="stable")[:, :top]
    for j, building in enumerate(tasks.tolist()):
        parts = ", ".join(f"{names[i]} {shares[j, i]:+.0f}" for i in order[j])
        labels[building] = f"{ids[building]}: bias {bias[j]:+.0f} s ({parts})"
    return labels
