"""What the `strategy-game` commands share: the program's name, option types, help texts."""

from __future__ import annotations

from collections.abc import Callable

from plumbing.commands import output_file
from strategy_game.rules import LIMITS

PROG = "strategy-game"
OPPONENT_HELP = "blitz, sneaky or MODULE:NAME (a callable returning an opponent, importable from here)"
PLAYER_HELP = ("expert (best response), best_tuned, default (everyone attacks, evenly), a policy file or "
               "rl:DIR/model.zip (a PPO baseline, `strategy-game rl train`)")
rrd_path = output_file((".rrd",))
yaml_out = output_file((".yaml", ".yml"))


def limited(name: str) -> Callable[[str], int | float]:
    """The argparse type of a numeric option, from the game's one table of limits."""
    return LIMITS[name].option()


def add_opponent_timeout(parser) -> None:
    from strategy_game.opponents import OPPONENT_TIMEOUT

    parser.add_argument("--opponent-timeout", type=limited("opponent_timeout"), default=OPPONENT_TIMEOUT,
                        metavar="S", help=f"seconds a MODULE:NAME opponent has for each answer (default "
                                          f"{OPPONENT_TIMEOUT:g})")
