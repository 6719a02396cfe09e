"""`strategy-game demos expert`, `train`, `compare` and `demo`: learning a counter-strategy."""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from plumbing.commands import OneLineParser, output_folder, refuse_overwriting_inputs
from plumbing.inputs import InputError, locked_folder, strict_json
from strategy_game.cli.options import OPPONENT_HELP, add_opponent_timeout, limited, yaml_out
from strategy_game.rules import DEMONSTRATION_GAMES


def add_parser(commands) -> None:
    demos = commands.add_parser("demos", help="record demonstrations")
    kinds = demos.add_subparsers(dest="demos_command", metavar="KIND", parser_class=OneLineParser)
    kinds.required = True
    expert = kinds.add_parser("expert", help="the expert's best responses",
                              description="Record the expert's best response in COUNT games, with placement order.")
    expert.add_argument("--opponent", required=True, help=OPPONENT_HELP)
    expert.add_argument("--count", type=limited("count"), default=16)
    expert.add_argument("--games", choices=tuple(DEMONSTRATION_GAMES), default="covering",
                        help="covering: one game from each of COUNT levels of advantage, from all weak to all "
                             "strong passages (default); random: independent games")
    expert.add_argument("--seed", type=limited("seed"), default=0)
    expert.add_argument("--out", type=yaml_out, required=True, metavar="DEMOS.yaml")
    expert.set_defaults(handler=command_demos_expert)

    train = commands.add_parser("train", help="learn a counter-strategy (sequential MMP)",
                                description="Learn the market's bias from game demonstrations.")
    train.add_argument("--demos", required=True, metavar="DEMOS.yaml")
    train.add_argument("--iterations", type=limited("iterations"), default=500,
                       help="MMP steps of --model linear (default 500)")
    train.add_argument("--model", choices=("boosted", "linear"), default="boosted",
                       help="boosted: LEARCH's regression trees (default; it generalises better from 16 "
                            "games); linear: a weight per feature (MMP)")
    train.add_argument("--out", type=yaml_out, required=True, metavar="POLICY.yaml")
    train.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    train.set_defaults(handler=command_train)

    compare = commands.add_parser("compare", help="learned, best tuned, expert and default on the same games",
                                  description="Play every strategy against the opponent on the same games.")
    compare.add_argument("--opponent", required=True, help=OPPONENT_HELP)
    compare.add_argument("--policy", required=True, metavar="POLICY.yaml|rl:DIR/model.zip",
                         help="the learned policy (a policy file, or an RL baseline's model)")
    compare.add_argument("--trials", type=limited("trials"), default=200)
    compare.add_argument("--seed", type=limited("seed"), default=0)
    compare.add_argument("--out", type=output_folder, required=True, metavar="DIR")
    compare.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    add_opponent_timeout(compare)
    compare.set_defaults(handler=command_compare)

    demo = commands.add_parser("demo", help="the paper's Table I: train against both opponents and compare",
                               description="From 16 expert demonstrations per opponent, learn counter-strategies, "
                                           "compare over 200 games and print Table I beside the paper's.")
    demo.add_argument("--out", type=output_folder, default=Path("recordings"), metavar="DIR")
    demo.add_argument("--seed", type=limited("seed"), default=2010)
    demo.set_defaults(handler=command_demo)


def command_demos_expert(args: argparse.Namespace) -> int:
    from strategy_game.demos import save_game_demos
    from strategy_game.experiments import expert_demonstrations

    demos = expert_demonstrations(args.opponent, args.count, np.random.default_rng(args.seed), games=args.games)
    save_game_demos(args.out, args.opponent, demos)
    print(f"{len(demos)} expert demonstrations against {args.opponent} written to {args.out}")
    return 0


def command_train(args: argparse.Namespace) -> int:
    from strategy_game.demos import load_game_demos
    from strategy_game.learning import train

    refuse_overwriting_inputs({"--out": args.out}, {"--demos": [Path(args.demos)]})
    opponent, demos = load_game_demos(args.demos)
    start = time.perf_counter()
    policy, learner = train(demos, args.iterations, model=args.model)
    policy = replace(policy, training=dict(policy.training, opponent=opponent, demonstrations=str(args.demos)))
    policy.save(args.out)
    result = {"model": args.model, "iterations": args.iterations, "train_agreement": learner.train_agreement_,
              "examples": len(demos), "seconds": time.perf_counter() - start, "out": str(args.out)}
    if args.model == "linear":
        result.update(final_objective=learner.final_objective_, weights=policy.weights_by_name())
    else:
        result.update(trees=len(policy.trees), splits_per_feature=policy.importance())
    if args.json:
        print(strict_json(result))
    else:
        print(f"trained on {len(demos)} games in {result['seconds']:.2f} s: reproduces "
              f"{learner.train_agreement_:.0%} of the demonstrated placements; policy written to {args.out}")
    return 0


def command_compare(args: argparse.Namespace) -> int:
    from strategy_game.evaluation import compare_strategies
    from strategy_game.experiments import table_text

    if (args.out / "summary.json").exists() or (args.out / "games.jsonl").exists():
        raise InputError(f"--out: {args.out} already holds a comparison (summary.json, games.jsonl); choose "
                         "another folder, or remove them to run it again")
    with locked_folder(args.out, "comparison"):
        summary = compare_strategies(args.opponent, args.policy, args.trials, args.seed, args.out,
                                     args.opponent_timeout)
    print(strict_json(summary) if args.json else table_text(summary))
    return 0


def command_demo(args: argparse.Namespace) -> int:
    from strategy_game.experiments import record_telling_game, table_one, table_text

    folder = args.out / "strategy_game_demo"
    folder.mkdir(parents=True, exist_ok=True)
    for summary, agreement in table_one(folder, args.seed):
        print(f"trained on 16 expert games against {summary['opponent']} (reproduces {agreement:.0%} of the "
              f"placements)\n{table_text(summary)}\n")
    recording = args.out / "strategy_game_demo.rrd"
    record_telling_game(folder / "learned_vs_blitz.yaml", recording, args.seed)
    print(f"results in {folder}/; a game of the learned strategy against blitz: {recording}")
    return 0
