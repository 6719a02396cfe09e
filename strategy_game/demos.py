"""Game demonstrations: the advantages of a game and the allocation the demonstrator chose.

    version: 1
    domain: strategy_game
    opponent: blitz                  # who the demonstrations counter (for the record)
    examples:
      - {advantages: [0.2, 0.5, 0.9], offense: [0, 0, 5], defense: [2, 1, 0]}
      - {advantages: [...], offense: [...], defense: [...], order: [3, 3, 4, 2, 2, 2, 2, 2]}

`order` (optional) is the sequence in which the agents were placed, as task indices (0..P-1
offense in passage p, P..2P-1 defense); without it the consistent order is used: defenders
first from the lowest advantage up, then offense from the highest down.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from plumbing.inputs import Fields, as_list, atomic_write_text, expect_kind, fraction, read_yaml
from strategy_game.features import placement_order, task_features
from strategy_game.rules import GameParams

DOMAIN = "strategy_game"
VERSION = 1


@dataclass(frozen=True)
class GameDemonstration:
    advantages: np.ndarray
    offense: np.ndarray
    defense: np.ndarray
    order: list[int]


def load_game_demos(path: str | Path, params: GameParams = GameParams()) -> tuple[str, list[GameDemonstration]]:
    """Load and validate game demonstrations: every example places the team's `params.n_agents`
    agents over `params.passages` passages."""
    path = Path(path)
    document = read_yaml(path)
    expect_kind(document, path, "demonstrations file", DOMAIN)
    top = Fields(document, path, known=("version", "domain", "opponent", "examples"))
    top.expect_header(VERSION, DOMAIN, "demonstration file")
    opponent = str(top.get("opponent", str, "the opponent's name", ""))
    raw = top.get("examples", as_list, "a list of examples")
    if not raw:
        raise top.error("examples", "expected at least one example, got an empty list")
    demos = []
    for i, entry in enumerate(raw):
        item = Fields(entry, path, top.child("examples", i), known=("advantages", "offense", "defense", "order"))
        advantages = item.get("advantages", lambda v: np.array([fraction(x) for x in as_list(v)]),
                              "a list of advantages between 0 and 1")
        p = len(advantages)
        if p != params.passages:
            raise item.error("advantages", f"expected {params.passages} passages, got {p}")
        counts = lambda v: np.array([_count(x) for x in as_list(v)], dtype=np.int64)  # noqa: E731
        offense = item.get("offense", counts, f"{p} whole numbers >= 0, one per passage")
        defense = item.get("defense", counts, f"{p} whole numbers >= 0, one per passage")
        if len(offense) != p or len(defense) != p:
            raise item.error("offense", f"expected {p} counts for offense and for defense, one per passage")
        total = int(offense.sum() + defense.sum())
        if total != params.n_agents:
            raise item.error("offense", f"expected the team's {params.n_agents} agents placed in all, got {total} "
                                        f"(offense {offense.tolist()}, defense {defense.tolist()})")
        order = placement_order(offense, defense, advantages)
        if item.has("order"):
            given = item.get("order", lambda v: [_count(x) for x in as_list(v)], "a list of task indices")
            if sorted(given) != sorted(order):
                raise item.error("order", "expected a placement order of exactly the allocation's agents")
            order = given
        demos.append(GameDemonstration(advantages, offense, defense, order))
    return opponent, demos


def save_game_demos(path: str | Path, opponent: str, demos: list[GameDemonstration]) -> None:
    doc = {"version": VERSION, "domain": DOMAIN, "opponent": opponent, "examples": [
        {"advantages": [round(float(a), 6) for a in d.advantages], "offense": d.offense.tolist(),
         "defense": d.defense.tolist(), "order": list(map(int, d.order))} for d in demos]}
    atomic_write_text(path, yaml.safe_dump(doc, sort_keys=False, default_flow_style=None))


def feature_path(demo: GameDemonstration) -> np.ndarray:
    """(agents, tasks, d): the tasks as seen before each placement along the demonstrated order."""
    n_agents = len(demo.order)
    counts = np.zeros(2 * len(demo.advantages), dtype=np.int64)
    steps = []
    for task in demo.order:
        steps.append(task_features(demo.advantages, counts, n_agents))
        counts[task] += 1
    return np.array(steps)




def _count(value) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 10**6:
        raise ValueError("not a count")
    return value
