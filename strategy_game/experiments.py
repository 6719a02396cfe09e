"""The game's demonstration, as the paper's Table I: for each opponent, 16 expert games, the
default training (`learning.train`: LEARCH's trees), 200 games of every strategy; and one
telling game recorded."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from learner.policy_file import load_policy
from strategy_game.demos import GameDemonstration
from strategy_game.evaluation import ExpertPlayer, compare_strategies
from strategy_game.expert import BestResponse
from strategy_game.features import FEATURE_NAMES, market_placements, placement_order
from strategy_game.learning import LearnedPlayer, train
from strategy_game.opponents import resolve_opponent
from strategy_game.recording import record_game
from strategy_game.rules import DEMONSTRATION_GAMES, GameParams, draw_advantages, play_one

# The paper's Table I: (mean, min, max) score per game of each strategy against each opponent.
PAPER = {"sneaky": {"best_tuned": (-0.075, -5, 3), "learned": (1.11, -2, 7)},
         "blitz": {"best_tuned": (-0.28, -4, 3), "learned": (0.29, -1, 2)}}


def table_text(summary: dict) -> str:
    """A comparison's summary as Table I's rows, beside the paper's."""
    paper = PAPER.get(summary["opponent"], {})
    lines = [f"against {summary['opponent']}, {summary['trials']} games (best tuned: {summary['best_tuned_strategy']})",
             f"  {'strategy':<12} {'mean':>7} {'min':>4} {'max':>4}   {'paper mean':>10} {'min':>4} {'max':>4}"]
    for row in summary["rows"]:
        ref = paper.get(row["strategy"])
        theirs = f"{ref[0]:>10.3g} {ref[1]:>4} {ref[2]:>4}" if ref else f"{'':>10} {'':>4} {'':>4}"
        lines.append(f"  {row['strategy']:<12} {row['mean']:>7.2f} {row['min']:>4} {row['max']:>4}   {theirs}")
    test = summary.get("learned_vs_best_tuned")
    if test:
        lines.append(f"  learned - best tuned: {test['mean_difference']:+.2f} per game (wins {test['wins']}, "
                     f"losses {test['losses']}), Wilcoxon p = {test['p_value']:.2g}")
    return "\n".join(lines)


def expert_demonstrations(opponent_name: str, count: int, rng: np.random.Generator,
                          params: GameParams = GameParams(), games: str = "covering") -> list[GameDemonstration]:
    """The expert's best response in `count` games, drawn to cover every level of advantage
    (`covering`, `rules.covering_advantages`) or independently (`random`)."""
    expert = ExpertPlayer(resolve_opponent(opponent_name), params)
    demos = []
    for advantages in DEMONSTRATION_GAMES[games](rng, count, params):
        offense, defense = expert.allocate(advantages, params.n_agents)
        demos.append(GameDemonstration(advantages, offense, defense, placement_order(offense, defense, advantages)))
    return demos


def table_one(folder: Path, seed: int, params: GameParams = GameParams()) -> list[tuple[dict, float]]:
    """For sneaky and blitz: train on 16 expert games, compare over 200; (summary, agreement) each."""
    results = []
    for k, name in enumerate(("sneaky", "blitz")):
        demos = expert_demonstrations(name, 16, np.random.default_rng([seed, k, 0]), params)
        policy, planner = train(demos)
        policy_path = folder / f"learned_vs_{name}.yaml"
        policy.save(policy_path)
        results.append((compare_strategies(name, str(policy_path), 200, seed + k, folder / name),
                        planner.train_agreement_))
    return results


def record_telling_game(policy_path: Path, recording: Path, seed: int, params: GameParams = GameParams()) -> None:
    """Of 20 games against blitz, record the one where the learned strategy expects to score most."""
    opponent = resolve_opponent("blitz")
    player = LearnedPlayer(load_policy(policy_path, domain="strategy_game", known_features=FEATURE_NAMES),
                           name=policy_path.stem)
    rng = np.random.default_rng(seed)
    pricer = BestResponse(params)
    index = {tuple(row): i for i, row in enumerate(pricer.options)}

    def expected(a: np.ndarray) -> float:  # the learned strategy's exact expected score in a game
        return pricer.expected_scores(a, [opponent.allocate(a, params.n_agents, rng)])[
            index[tuple(np.concatenate(player.allocate(a, params.n_agents)))]]

    advantages = max(draw_advantages(rng, 20, params), key=expected)  # a telling game: where defense pays
    ours, theirs = player.allocate(advantages, params.n_agents), opponent.allocate(advantages, params.n_agents, rng)
    record_game(recording, advantages, ours, theirs, play_one(ours, theirs, advantages, rng, params),
                ("learned", "blitz"), market_placements(player.bias, advantages, params.n_agents))
