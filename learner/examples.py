"""Training examples for one-shot allocations: the learner's view of a demonstrated decision.

An `AllocationExample` is a market snapshot: the fixed part of every (agent, task) profit
(reward - cost), the task features whose weighted sum the learner adds as a bias, and the
expert's allocation. It implements the learner <-> domain interface of DESIGN §3.1.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numba import njit

from market import UNASSIGNED, interacting_auction, optimal_assignment, sequential_auction
from market.auction import interacting_auction_into
from market.sums import numpy_sum


class _Demonstrated:
    """What an example's demonstrated allocation scores, made once (a fit asks at every
    iteration): its features Fμ_i (read-only) and its fixed profits. The example supplies
    `base`, `demonstrated` and `_features_of`."""

    def _base_of(self, allocation: np.ndarray) -> float:
        agents = np.flatnonzero(allocation != UNASSIGNED)
        return float(self.base[agents, allocation[agents]].sum())

    def demonstrated_features(self) -> np.ndarray:
        """Fμ_i, read-only (made once: a fit asks for it at every iteration)."""
        return self._demonstrated_features

    @cached_property
    def _demonstrated_features(self) -> np.ndarray:
        features = self._features_of(self.demonstrated)
        features.setflags(write=False)
        return features

    @cached_property
    def _demonstrated_base(self) -> float:
        return self._base_of(self.demonstrated)


@dataclass(frozen=True)
class AllocationExample(_Demonstrated):
    base: np.ndarray  # (n_agents, n_tasks) reward - cost; -inf where an agent cannot take a task
    features: np.ndarray  # (n_tasks, d)
    demonstrated: np.ndarray  # (n_agents,) task index per agent
    inference: str = "auction"  # or "optimal": which market solves the loss-augmented problem
    name: str = ""
    # What a decision is: "agent" (each agent's task must match) or "task" (which tasks are served,
    # whoever serves them; the natural unit when features, and so the bias, are per task).
    decision: str = "agent"

    def _solve(self, profits: np.ndarray) -> np.ndarray:
        if self.inference == "optimal":
            return optimal_assignment(profits, fill=True).task_of_agent
        return sequential_auction(profits).task_of_agent

    def _features_of(self, allocation: np.ndarray) -> np.ndarray:
        chosen = allocation[allocation != UNASSIGNED]
        return self.features[chosen].sum(axis=0)

    def hamming(self, allocation: np.ndarray) -> float:
        """Demonstrated decisions that `allocation` gets wrong."""
        if self.decision == "task":
            return float(len(set(self.demonstrated[self.demonstrated != UNASSIGNED].tolist())
                             - set(allocation[allocation != UNASSIGNED].tolist())))
        return float(np.count_nonzero(allocation != self.demonstrated))

    def loss_augmented(self, w: np.ndarray, loss_scale: float = 1.0) -> tuple[np.ndarray, float, float]:
        """Features and loss of the allocation the market makes on reward - cost + w·f + loss.

        Returns (Fμ*, l(μ*), base(μ*) - base(μ_i)); the last is the fixed part of the score gap,
        which the objective needs and the subgradient does not.
        """
        allocation = self.allocate_with_bias(self.features @ w, loss_scale)
        return (self._features_of(allocation), loss_scale * self.hamming(allocation),
                self._base_of(allocation) - self._demonstrated_base)

    def allocate_with_bias(self, bias: np.ndarray, loss_scale: float = 0.0) -> np.ndarray:
        """The market's allocation on reward - cost + bias (per task) + loss_scale x loss: what a
        learner of any bias, linear or not (`learner.boosting`), asks of an example."""
        return self._solve(self._with_loss(self.base + np.asarray(bias, dtype=float)[None, :], loss_scale))

    def _with_loss(self, profits: np.ndarray, loss_scale: float) -> np.ndarray:
        """profits + loss_scale on every (agent, task) pair that gets a demonstrated decision wrong."""
        if not loss_scale:
            return profits
        return profits + loss_scale * self._wrong

    @cached_property
    def _wrong(self) -> np.ndarray:
        """1 on every (agent, task) pair that gets a demonstrated decision wrong, else 0 (read-only)."""
        wrong = np.ones(self.base.shape)
        demo_agents = np.flatnonzero(self.demonstrated != UNASSIGNED)
        if self.decision == "task":
            wrong[:, self.demonstrated[demo_agents]] = 0.0  # any agent on a demonstrated task is right
        else:
            wrong[demo_agents, self.demonstrated[demo_agents]] = 0.0
        wrong.setflags(write=False)
        return wrong

    def predict(self, w: np.ndarray) -> np.ndarray:
        return self._solve(self.base + (self.features @ w)[None, :])

    def agreement(self, allocation: np.ndarray) -> float:
        """Fraction of the demonstrated decisions that `allocation` reproduces."""
        return 1.0 - self.hamming(np.asarray(allocation)) / self.decisions

    @property
    def decisions(self) -> int:
        return len(self.demonstrated)


@dataclass(frozen=True)
class InteractingExample(AllocationExample):
    """An example whose market also prices pairs of awarded tasks (`market.interacting_auction`):
    the learner's last weight scales `interaction` (n_tasks, n_tasks, symmetric, zero diagonal),
    the others the task features. An allocation's joint features are its tasks' summed features
    and the summed interaction over its pairs of tasks, so its score stays linear in the weights."""

    interaction: np.ndarray | None = None

    def _features_of(self, allocation: np.ndarray) -> np.ndarray:
        chosen = allocation[allocation != UNASSIGNED]
        pairs = 0.5 * float(self.interaction[chosen][:, chosen].sum())  # the block np.ix_ gives, made faster
        return np.concatenate([self.features[chosen].sum(axis=0), [pairs]])

    def loss_augmented(self, w: np.ndarray, loss_scale: float = 1.0) -> tuple[np.ndarray, float, float]:
        _, features, wrong, base = self._solved(w, loss_scale)
        return features, loss_scale * wrong, base - self._demonstrated_base

    def predict(self, w: np.ndarray) -> np.ndarray:
        return self._solved(w, 0.0)[0]

    def _solved(self, w: np.ndarray, loss_scale: float) -> tuple[np.ndarray, np.ndarray, float, float]:
        """The allocation of reward - cost + w·f + loss_scale x loss under the interaction, its
        joint features, its loss and its fixed profits, in one compiled call (a fit asks for
        them at every iteration): the numbers the numpy expressions of `_features_of`,
        `hamming` and `_base_of` give, to the bit."""
        w = np.asarray(w, dtype=float)
        if self.base.shape[0] > _COMPILED_AGENTS:
            return self._solved_by_numpy(w, loss_scale)
        bias = self.features @ w[:-1]  # numpy's product, as every other example's
        allocation = np.empty(self.base.shape[0], dtype=np.int64)
        features = np.empty(self.features.shape[1] + 1)
        status, wrong, base = _interacting_solve(self.base, bias, self._wrong, float(loss_scale), self.interaction,
                                                 float(w[-1]), self.features, self.demonstrated,
                                                 self.decision == "task", allocation, features)
        if status == _NOT_FINITE_PROFIT:
            raise ValueError("profits must be finite or -inf (never awarded); found NaN or +inf")
        if status == _NOT_FINITE_INTERACTION:
            raise ValueError("interaction must be a finite matrix")
        return allocation, features, wrong, base

    def _solved_by_numpy(self, w: np.ndarray, loss_scale: float) -> tuple[np.ndarray, np.ndarray, float, float]:
        """`_solved` in numpy's own expressions (for more agents than the compiled sums follow)."""
        profits = self._with_loss(self.base + (self.features @ w[:-1])[None, :], loss_scale)
        allocation = interacting_auction(profits, w[-1] * self.interaction).task_of_agent
        return allocation, self._features_of(allocation), self.hamming(allocation), self._base_of(allocation)


# Up to seven awarded tasks, numpy sums their features (and fixed profits) one after another
# from zero, whichever axis it loops over; the pairs (49 entries) in one pairwise block.
_COMPILED_AGENTS = 7
_SOLVED, _NOT_FINITE_PROFIT, _NOT_FINITE_INTERACTION = 0, 1, 2


@njit(cache=True, nogil=True)
def _interacting_solve(base, bias, wrong_pairs, loss_scale, interaction, scale, features, demonstrated, by_task,
                       allocation, joint):  # pragma: no cover - compiled
    """`InteractingExample._solved`: writes the allocation and its joint features; returns
    (status, loss, fixed profits)."""
    n_agents, n_tasks = base.shape
    profits = np.empty((n_agents, n_tasks))
    for a in range(n_agents):
        for t in range(n_tasks):
            p = base[a, t] + bias[t]
            if loss_scale != 0.0:
                p = p + loss_scale * wrong_pairs[a, t]
            if not p < np.inf:
                return _NOT_FINITE_PROFIT, 0.0, 0.0
            profits[a, t] = p
    scaled = np.empty((n_tasks, n_tasks))
    for i in range(n_tasks):
        for j in range(n_tasks):
            scaled[i, j] = scale * interaction[i, j]
            if not np.isfinite(scaled[i, j]):
                return _NOT_FINITE_INTERACTION, 0.0, 0.0
    interacting_auction_into(profits, scaled, allocation)
    chosen = allocation[allocation != UNASSIGNED]
    d = features.shape[1]
    joint[:] = 0.0  # numpy's sum over axis 0: from zero, row after row
    for c in chosen:
        for k in range(d):
            joint[k] += features[c, k]
    block = np.empty(chosen.size * chosen.size)
    for i in range(chosen.size):
        for j in range(chosen.size):
            block[i * chosen.size + j] = interaction[chosen[i], chosen[j]]
    joint[d] = 0.5 * numpy_sum(block, 0, block.size)
    fixed = np.empty(chosen.size)
    k = 0
    for a in range(n_agents):
        if allocation[a] != UNASSIGNED:
            fixed[k] = base[a, allocation[a]]
            k += 1
    return _SOLVED, _wrong_decisions(allocation, demonstrated, by_task, n_tasks), numpy_sum(fixed, 0, fixed.size)


@njit(cache=True, nogil=True)
def _wrong_decisions(allocation, demonstrated, by_task, n_tasks):  # pragma: no cover - compiled
    """`AllocationExample.hamming`: agents whose task differs, or (by task) demonstrated tasks unserved."""
    if not by_task:
        return float(np.count_nonzero(allocation != demonstrated))
    size = max(n_tasks, demonstrated.max() + 1 if demonstrated.size else 0)
    served, missed = np.zeros(size, dtype=np.bool_), np.zeros(size, dtype=np.bool_)
    for t in allocation:
        if t != UNASSIGNED:
            served[t] = True
    for t in demonstrated:
        if t != UNASSIGNED and not served[t]:
            missed[t] = True
    return float(np.count_nonzero(missed))


@dataclass(frozen=True)
class CandidateExample(_Demonstrated):
    """A decision taught by a planner's estimates, not only its choice (cost-sensitive, as in
    AggreVaTe): a few candidate allocations of one market snapshot, each with its estimated
    regret (how much worse than the best candidate, >= 0, in the learner's loss units).

    The margin is taken over the candidates only: the best must beat each other candidate by
    its regret, so near-ties (which the planner cannot tell apart) ask for little and a
    clearly worse candidate asks for much. Same interface as `AllocationExample`.
    """

    base: np.ndarray  # (n_agents, n_tasks) reward - cost
    features: np.ndarray  # (n_tasks, d)
    candidates: np.ndarray  # (n_candidates, n_agents) task index per agent (UNASSIGNED allowed)
    regret: np.ndarray  # (n_candidates,) >= 0, 0 at the best
    name: str = ""

    @property
    def demonstrated(self) -> np.ndarray:
        return self.candidates[int(np.argmin(self.regret))]

    @property
    def decisions(self) -> int:
        return 1

    def _features_of(self, allocation: np.ndarray) -> np.ndarray:
        return self.features[allocation[allocation != UNASSIGNED]].sum(axis=0)

    def _scores(self, w: np.ndarray) -> np.ndarray:
        return np.array([self._base_of(c) + self._features_of(c) @ w for c in self.candidates])

    def loss_augmented(self, w: np.ndarray, loss_scale: float = 1.0) -> tuple[np.ndarray, float, float]:
        k = int(np.argmax(self._scores(w) + loss_scale * self.regret))
        chosen = self.candidates[k]
        return (self._features_of(chosen), loss_scale * float(self.regret[k]),
                self._base_of(chosen) - self._demonstrated_base)

    def predict(self, w: np.ndarray) -> np.ndarray:
        return self.candidates[int(np.argmax(self._scores(w)))]

    def agreement(self, allocation: np.ndarray) -> float:
        """1 when the allocation serves the best candidate's buildings."""
        best = set(self.demonstrated[self.demonstrated != UNASSIGNED].tolist())
        return float(best == set(np.asarray(allocation)[np.asarray(allocation) != UNASSIGNED].tolist()))
