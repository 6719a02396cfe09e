"""The `strategy-game` command line. Built so far: the rules, the opponents, the best-response
expert and `bench`; the learned counter-strategies (train, compare, play, run, demo) are to come."""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="strategy-game",
        description="The adversarial strategy game of Duvallet & Stentz (2010): two teams put agents on offense or "
                    "defense in passages of differing advantage. So far: the rules, the blitz and sneaky opponents, "
                    "the best-response expert and a benchmark; learning comes next.")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    commands.required = True
    bench = commands.add_parser("bench", help="measure speed", description="Headless games per second "
                                "(vectorised) and the expert's time per decision.")
    bench.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    bench.set_defaults(handler=command_bench)
    return parser


def command_bench(args: argparse.Namespace) -> int:
    from strategy_game.expert import BestResponse
    from strategy_game.opponents import Blitz
    from strategy_game.rules import allocations, draw_advantages, play

    rng = np.random.default_rng(0)
    games = 200_000
    advantages = draw_advantages(rng, games)
    options = allocations(8, 3)
    ours, theirs = (options[rng.integers(len(options), size=games)] for _ in range(2))
    start = time.perf_counter()
    play((ours[:, :3], ours[:, 3:]), (theirs[:, :3], theirs[:, 3:]), advantages, rng)
    games_per_s = games / (time.perf_counter() - start)
    expert, opponent = BestResponse(), Blitz()
    start = time.perf_counter()
    for a in advantages[:500]:
        expert.allocate(a, opponent, rng)
    decision_ms = 1e3 * (time.perf_counter() - start) / 500
    result = {"games_per_s": games_per_s, "expert_decision_ms": decision_ms}
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{games_per_s:,.0f} games per second (headless, vectorised); expert {decision_ms:.2f} ms per decision")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.handler(args)


if __name__ == "__main__":
    sys.exit(main())
