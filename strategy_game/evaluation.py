"""Comparing counter-strategies on the same games (common random numbers).

Every strategy meets the opponent in the same games: the same advantages, the same opponent
allocations, and the same matchup draws (the resolution generator restarts from one seed for
each strategy), so differences between rows are the strategies'.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from learner.policy_file import load_policy
from learner.statistics import paired_test
from plumbing.inputs import atomic_write_text, strict_json
from strategy_game.expert import BestResponse
from strategy_game.features import FEATURE_NAMES
from strategy_game.learning import LearnedPlayer
from strategy_game.opponents import OPPONENT_TIMEOUT, Opponent, checked_allocation, resolve_opponent
from strategy_game.rl.player import RL_PREFIX, RLPlayer
from strategy_game.rules import GameParams, draw_advantages, play
from strategy_game.strategies import DEFAULT, tune

NAMED_PLAYERS = ("expert", "best_tuned", "default")


class ExpertPlayer:
    """The best response to a known opponent, as a player."""

    name = "expert"

    def __init__(self, opponent: Opponent, params: GameParams = GameParams()) -> None:
        self.opponent, self.expert = opponent, BestResponse(params)

    def allocate(self, advantages, n_agents, rng=None):
        return self.expert.allocate(advantages, self.opponent, np.random.default_rng(0))


def play_games(opponent: Opponent, players: dict, games: int, seed: int,
               params: GameParams = GameParams()) -> tuple[np.ndarray, list, dict[str, np.ndarray]]:
    """Scores of each player over the same `games` games: (advantages, their allocations, scores)."""
    advantage_seed, opponent_seed, matchup_seed = np.random.SeedSequence(seed).spawn(3)
    advantages = draw_advantages(np.random.default_rng(advantage_seed), games, params)
    opponent_rng = np.random.default_rng(opponent_seed)
    theirs = [checked_allocation(opponent, a, params.n_agents, opponent_rng) for a in advantages]
    their_offense = np.array([t[0] for t in theirs])
    their_defense = np.array([t[1] for t in theirs])
    scores = {}
    for name, player in players.items():
        ours = [player.allocate(a, params.n_agents, None) for a in advantages]
        our_offense = np.array([o for o, _ in ours])
        our_defense = np.array([d for _, d in ours])
        scores[name] = play((our_offense, our_defense), (their_offense, their_defense), advantages,
                            np.random.default_rng(matchup_seed), params)
    return advantages, theirs, scores


def summarise(opponent: str, scores: dict[str, np.ndarray], seed: int) -> dict:
    rows = [{"strategy": name, "mean": float(s.mean()), "min": int(s.min()), "max": int(s.max())}
            for name, s in scores.items()]
    summary = {"opponent": opponent, "trials": len(next(iter(scores.values()))), "seed": seed, "rows": rows}
    if "learned" in scores and "best_tuned" in scores:
        summary["learned_vs_best_tuned"] = paired_test(scores["learned"], scores["best_tuned"])
    return summary


def write_results(out: Path, summary: dict, advantages: np.ndarray, theirs: list, scores: dict) -> None:
    out.mkdir(parents=True, exist_ok=True)
    lines = []
    for g, a in enumerate(advantages):
        lines.append(strict_json({"game": g, "advantages": [round(float(x), 6) for x in a],
                                 "opponent": {"offense": theirs[g][0].tolist(), "defense": theirs[g][1].tolist()},
                                 "scores": {name: int(s[g]) for name, s in scores.items()}}))
    atomic_write_text(out / "games.jsonl", "\n".join(lines) + "\n")
    atomic_write_text(out / "summary.json", strict_json(summary, indent=1))


def resolve_player(spec: str, opponent: Opponent, exclude: str | None = None):
    """A player by name (expert, best_tuned tuned without `exclude`, default), a policy file or
    rl:DIR/model.zip (`strategy-game rl train`)."""
    if spec.startswith(RL_PREFIX):
        return RLPlayer(spec.removeprefix(RL_PREFIX))
    if spec == "expert":
        return ExpertPlayer(opponent)
    if spec == "best_tuned":
        return tune(exclude=exclude)[0]
    if spec == "default":
        return DEFAULT
    return LearnedPlayer(load_policy(spec, domain="strategy_game", known_features=FEATURE_NAMES),
                         name=Path(spec).stem)


def player_name(spec: str) -> str:
    return spec if spec in NAMED_PLAYERS or spec.startswith(RL_PREFIX) else Path(spec).stem


def compare_strategies(opponent_name: str, policy_path: str, trials: int, seed: int, out: Path,
                       opponent_timeout: float = OPPONENT_TIMEOUT) -> dict:
    """The learned policy, best tuned, the expert and the default against one opponent on the
    same `trials` games; the results written to `out`, the summary returned."""
    opponent = resolve_opponent(opponent_name, opponent_timeout)
    players = {name: resolve_player(spec, opponent, exclude=opponent_name)
               for name, spec in (("learned", policy_path), ("best_tuned", "best_tuned"), ("expert", "expert"),
                                  ("default", "default"))}
    advantages, theirs, scores = play_games(opponent, players, trials, seed)
    summary = summarise(opponent_name, scores, seed)
    summary["best_tuned_strategy"] = players["best_tuned"].name
    write_results(out, summary, advantages, theirs, scores)
    return summary
