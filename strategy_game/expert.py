"""The expert knows its opponent and plays the best response to it.

Against an opponent's allocation in a game, the expected score of each of our allocations is
exact: a passage's outcome depends only on the two counts that meet there, so one table of
expected survivors per passage (a small recursion) prices all 1287 allocations of 8 agents at
once. For an opponent that randomises, the expert averages over sampled allocations.
"""

from __future__ import annotations

import numpy as np

from strategy_game.opponents import Opponent, checked_allocation
from strategy_game.rules import GameParams, allocations, expected_survivors_table, offense_chance


class BestResponse:
    def __init__(self, params: GameParams = GameParams(), samples: int = 1) -> None:
        self.params, self.samples = params, samples
        self.options = allocations(params.n_agents, params.passages)  # (count, 2P)

    def expected_scores(self, advantages: np.ndarray, theirs: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
        """Expected score of every allocation in `options` against each of `theirs`, averaged."""
        p, n = self.params.passages, self.params.n_agents
        tables = [expected_survivors_table(c, n) for c in offense_chance(advantages, self.params)]
        ours_o, ours_d = self.options[:, :p], self.options[:, p:]
        total = np.zeros(len(self.options))
        for their_o, their_d in theirs:
            for k in range(p):
                total += tables[k][ours_o[:, k], their_d[k]] - tables[k][their_o[k], ours_d[:, k]]
        return total / len(theirs)

    def allocate(self, advantages: np.ndarray, opponent: Opponent,
                 rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        theirs = [checked_allocation(opponent, advantages, self.params.n_agents, rng) for _ in range(self.samples)]
        p = self.params.passages
        # Exact ties are common (against an all-offense opponent every attacker scores wherever it
        # goes); break them the same way every time, offense towards the stronger passages and
        # defense towards the weaker, so the demonstrations are consistent enough to learn from.
        tie_break = 1e-6 * (self.options[:, :p] @ advantages - self.options[:, p:] @ advantages)
        best = self.options[int(np.argmax(self.expected_scores(advantages, theirs) + tie_break))]
        return best[:p].copy(), best[p:].copy()
