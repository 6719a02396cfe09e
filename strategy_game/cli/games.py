"""`strategy-game run` (one game), `play` (you play, in the terminal) and `bench` (speed)."""

from __future__ import annotations

import argparse
import time

import numpy as np

from plumbing.inputs import strict_json
from strategy_game.cli.options import OPPONENT_HELP, PLAYER_HELP, add_opponent_timeout, limited, rrd_path, yaml_out


def add_parser(commands) -> None:
    run = commands.add_parser("run", help="play one game", description="Play one game against an opponent.")
    run.add_argument("--opponent", required=True, help=OPPONENT_HELP)
    run.add_argument("--policy", default="expert", help=PLAYER_HELP + " (default expert)")
    run.add_argument("--seed", type=limited("seed"), default=0)
    run.add_argument("--record", type=rrd_path, metavar="OUT.rrd", help="a rerun recording of the game")
    run.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    add_opponent_timeout(run)
    run.set_defaults(handler=command_run)

    play = commands.add_parser("play", help="play games yourself, recorded as demonstrations",
                               description="Play games, with --web in a local browser page, else in the terminal: "
                                           "see the advantages, place your agents, see the opponent's and the "
                                           "score; each kept game is saved to --out at once.")
    play.add_argument("--opponent", required=True, help=OPPONENT_HELP)
    play.add_argument("--out", type=yaml_out, required=True, metavar="DEMOS.yaml")
    play.add_argument("--seed", type=limited("seed"), default=0)
    play.add_argument("--web", action="store_true", help="play in a local browser page (its URL, with a secret "
                                                          "token, is printed)")
    play.add_argument("--games", type=limited("count"), default=16,
                      help="--web: games to keep as demonstrations, after the practice (default 16, as the paper)")
    play.add_argument("--practice", type=limited("practice"), default=0,
                      help="--web: games to play first to learn the opponent, not kept (the paper's expert played "
                           "about a dozen)")
    play.add_argument("--port", type=limited("port"), default=0, help="--web: the port (default: a free one)")
    play.set_defaults(handler=command_play)


def add_bench_parser(commands) -> None:
    bench = commands.add_parser("bench", help="measure speed", description="Headless games per second "
                                "(vectorised) and the expert's time per decision.")
    bench.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    bench.set_defaults(handler=command_bench)


def command_run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from plumbing.commands import refuse_overwriting_inputs
    from strategy_game.evaluation import NAMED_PLAYERS, RL_PREFIX, player_name, resolve_player
    from strategy_game.opponents import checked_allocation, resolve_opponent
    from strategy_game.rules import GameParams, draw_advantages, play_one

    policy_files = [] if args.policy in NAMED_PLAYERS else [Path(args.policy.removeprefix(RL_PREFIX))]
    module_file = [Path(args.opponent.partition(":")[0] + ".py")] if ":" in args.opponent else []
    refuse_overwriting_inputs({"--record": args.record}, {"--policy": policy_files, "--opponent": module_file})
    opponent = resolve_opponent(args.opponent, args.opponent_timeout)
    player = resolve_player(args.policy, opponent, exclude=args.opponent)
    params = GameParams()
    game_seed, opponent_seed, matchup_seed = np.random.SeedSequence(args.seed).spawn(3)
    advantages = draw_advantages(np.random.default_rng(game_seed), 1, params)[0]
    theirs = checked_allocation(opponent, advantages, params.n_agents, np.random.default_rng(opponent_seed))
    ours = tuple(np.asarray(x) for x in player.allocate(advantages, params.n_agents, None))
    outcome = play_one(ours, theirs, advantages, np.random.default_rng(matchup_seed), params)
    name = player_name(args.policy)
    if args.record:
        record_run(args.record, player, advantages, ours, theirs, outcome, (name, args.opponent), params)
    result = {"opponent": args.opponent, "policy": name, "seed": args.seed,
              "advantages": [round(float(a), 4) for a in advantages],
              "ours": {"offense": ours[0].tolist(), "defense": ours[1].tolist()},
              "theirs": {"offense": theirs[0].tolist(), "defense": theirs[1].tolist()}, "score": outcome.score}
    if args.json:
        print(strict_json(result))
    else:
        print(f"advantages {result['advantages']}\n{name}: offense {result['ours']['offense']}, defense "
              f"{result['ours']['defense']}\n{args.opponent}: offense {result['theirs']['offense']}, defense "
              f"{result['theirs']['defense']}\nscore {outcome.score:+d}"
              + (f"; recording {args.record}" if args.record else ""))
    return 0


def record_run(path, player, advantages, ours, theirs, outcome, names, params) -> None:
    """The game to a recording, with the market's placements step by step for a learned player."""
    from strategy_game.features import market_placements
    from strategy_game.learning import LearnedPlayer
    from strategy_game.recording import record_game

    steps = market_placements(player.bias, advantages, params.n_agents) if isinstance(player, LearnedPlayer) else None
    record_game(path, advantages, ours, theirs, outcome, names, steps)


def command_play(args: argparse.Namespace) -> int:
    from strategy_game.cli.play import play_session
    from strategy_game.demos import load_game_demos
    from strategy_game.opponents import resolve_opponent

    opponent = resolve_opponent(args.opponent)
    if args.web:
        return play_in_browser(args, opponent)
    demos = load_game_demos(args.out)[1] if args.out.exists() else []
    play_session(opponent, args.opponent, args.out, demos, np.random.default_rng(args.seed))
    return 0


def play_in_browser(args: argparse.Namespace, opponent) -> int:
    import sys

    from plumbing.web import LocalPage
    from strategy_game.web.play import PlaySession

    session = PlaySession(opponent, args.opponent, args.out, args.games, args.practice, args.seed)

    def play(body: dict) -> dict:
        reply = session.play(body)
        if session.done:
            page.stop()
        return reply

    page = LocalPage("strategy_game.web", "play.html", {"GET /api/game": session.view, "POST /api/play": play})
    page.serve(args.port)
    print(f"{len(session.kept)} game(s) kept in {args.out}", file=sys.stderr)
    return 0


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
        print(strict_json(result))
    else:
        print(f"{games_per_s:,.0f} games per second (headless, vectorised); expert {decision_ms:.2f} ms per decision")
    return 0
