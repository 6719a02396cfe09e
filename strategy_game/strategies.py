"""Hand-written strategies: a small documented family, and its tuning against a mixture.

A member is (defenders, where they defend, where the others attack):
- defenders: 0..n_agents agents on defense;
- defend: "lowest" (all in the passage of lowest advantage), "highest", or "spread" (evenly);
- attack: "highest" (all offense in the strongest passage), "top2" (split over the two
  strongest) or "spread" (evenly over all passages).

`tune` picks the member with the best exact expected score over sampled games against a
mixture of reference opponents; the opponent under test is left out of the mixture, so the
tuned strategy is never tuned against the very opponent it is then measured on.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from strategy_game.expert import BestResponse
from strategy_game.opponents import Blitz, Sneaky
from strategy_game.rules import GameParams, draw_advantages

DEFEND = ("lowest", "highest", "spread")
ATTACK = ("highest", "top2", "spread")


def _spread(count: int, passages: np.ndarray, size: int) -> np.ndarray:
    out = np.zeros(size, dtype=np.int64)
    share, extra = divmod(count, len(passages))
    out[passages] = share
    out[passages[:extra]] += 1
    return out


@dataclass(frozen=True)
class HandStrategy:
    defenders: int
    defend: str = "lowest"
    attack: str = "highest"

    @property
    def name(self) -> str:
        return f"{self.defenders} defend {self.defend}, rest attack {self.attack}"

    def allocate(self, advantages: np.ndarray, n_agents: int, rng=None) -> tuple[np.ndarray, np.ndarray]:
        p = len(advantages)
        order = np.argsort(advantages, kind="stable")  # lowest first
        defenders = min(self.defenders, n_agents)
        where = {"lowest": order[:1], "highest": order[-1:], "spread": order}[self.defend]
        defense = _spread(defenders, where, p)
        attackers = n_agents - defenders
        where = {"highest": order[-1:], "top2": order[::-1][:2], "spread": order[::-1]}[self.attack]
        offense = _spread(attackers, where, p)
        return offense, defense


def family(n_agents: int = 8) -> list[HandStrategy]:
    return [HandStrategy(d, defend, attack) for d, defend, attack in
            itertools.product(range(n_agents + 1), DEFEND, ATTACK)]


class Balanced:
    """Reference opponent: offense spread evenly over every passage."""

    name = "balanced"

    def allocate(self, advantages, n_agents, rng=None):
        return HandStrategy(0, attack="spread").allocate(advantages, n_agents)


class Turtle:
    """Reference opponent: half defend (spread), half attack the strongest passage."""

    name = "turtle"

    def allocate(self, advantages, n_agents, rng=None):
        return HandStrategy(n_agents // 2, defend="spread", attack="highest").allocate(advantages, n_agents)


REFERENCE = {"blitz": Blitz(), "sneaky": Sneaky(), "balanced": Balanced(), "turtle": Turtle()}
DEFAULT = HandStrategy(0, attack="spread")  # the naive player: everyone attacks, evenly


def tune(exclude: str | None = None, games: int = 400, seed: int = 0,
         params: GameParams = GameParams()) -> tuple[HandStrategy, float]:
    """The family member with the best mean expected score against the mixture (without `exclude`)."""
    rng = np.random.default_rng(seed)
    advantages = draw_advantages(rng, games, params)
    mixture = [o for name, o in REFERENCE.items() if name != exclude]
    pricer = BestResponse(params)
    index = {tuple(row): i for i, row in enumerate(pricer.options)}
    members = family(params.n_agents)
    totals = np.zeros(len(members))
    for a in advantages:
        theirs = [o.allocate(a, params.n_agents, rng) for o in mixture]
        values = pricer.expected_scores(a, theirs)
        totals += [values[index[tuple(np.concatenate(m.allocate(a, params.n_agents)))]] for m in members]
    best = int(np.argmax(totals))
    return members[best], float(totals[best] / games)
