"""`firesim iterate`: expert iteration; `firesim learning-curve`: value against demonstrations."""

from __future__ import annotations

import argparse

from firesim.cli.options import (
    add_cluster_options,
    add_long_run_options,
    executor_of,
    limited,
    messages,
    say_if_compiling,
)
from plumbing.commands import output_folder
from plumbing.inputs import strict_json


def add_parser(commands) -> None:
    iterate = commands.add_parser("iterate", help="expert iteration: rollouts on the learned market + DAgger",
                                  description="Round 0 learns from the six bundled scenes; round k labels states "
                                              "that round k-1's policy visits with a rollout planner on round k-1's "
                                              "market, aggregates the labels and trains again. Each round is "
                                              "measured on the same paired trials against the default and round 0 "
                                              "(DIR/rounds.jsonl, drawn in DIR/rounds.png); about 3 minutes a "
                                              "round on two cores.")
    iterate.add_argument("--rounds", type=limited("rounds"), required=True, help="rounds after round 0 (1-20)")
    iterate.add_argument("--out", type=output_folder, required=True, metavar="DIR", help="folder for the rounds")
    iterate.add_argument("--seed", type=limited("seed"), default=0, help="seed of the labelled episodes and trials")
    iterate.add_argument("--teach", choices=("choice", "values"), default="choice",
                         help="what a label teaches: the planner's choice (default) or the values of every candidate "
                              "it weighed (cost-sensitive)")
    add_long_run_options(iterate, "iteration", "the rounds as one JSON object")
    add_cluster_options(iterate, needs_executor=False)
    iterate.set_defaults(handler=command_iterate)

    curve = commands.add_parser("learning-curve", help="value and wins against the number of demonstrations",
                                description="Train on 1, 2, 3 and 6 bundled scenes, then on 12, 24 and 48 of the "
                                            "rollout expert's demonstrations; play every policy against the "
                                            "default on the same paired trials; draw DIR/learning_curve.png.")
    curve.add_argument("--out", type=output_folder, required=True, metavar="DIR", help="folder for the points")
    curve.add_argument("--trials", type=limited("trials"), default=100, help="paired trials per point (default 100)")
    curve.add_argument("--seed", type=limited("seed"), default=7, help="seed of the paired trials (default 7)")
    add_long_run_options(curve, "curve", "one JSON object")
    curve.set_defaults(handler=command_learning_curve)


def command_iterate(args: argparse.Namespace) -> int:
    from firesim.learning.iteration import Iteration, IterationSettings, rounds_table

    settings = IterationSettings(teach=args.teach)
    say_if_compiling()  # one line on stderr when the kernels compile (a first run)
    rows = Iteration(args.out, args.seed, settings, workers=args.workers, resume=args.resume,
                     executor=executor_of(args, needs_executor=False), scheduler=args.scheduler,
                     say=messages(args)).run(args.rounds)
    if args.json:
        print(strict_json({"rounds": rows, "out": str(args.out)}))
        return 0
    print(rounds_table(rows))
    print(f"policies and results in {args.out}/round_*/; rows in {args.out}/rounds.jsonl, drawn in "
          f"{args.out}/rounds.png")
    return 0


def command_learning_curve(args: argparse.Namespace) -> int:
    from firesim.learning.curve import learning_curve

    say_if_compiling()  # one line on stderr when the kernels compile (a first run)
    result = learning_curve(args.out, args.trials, args.seed, workers=args.workers, resume=args.resume,
                            say=messages(args))
    if args.json:
        print(strict_json(result))
        return 0
    print(f"{'demos':>5} {'source':>7} {'mean':>6} {'95% interval':>15} {'wins':>5}")
    for p in result["points"]:
        print(f"{p['demonstrations']:>5} {p['source']:>7} {p['mean_policy']:>6.3f} "
              f"[{p['ci95'][0]:.3f}, {p['ci95'][1]:.3f}] {p['wins']:>5}")
    print(f"default {result['points'][0]['mean_default']:.3f}; picture {result['picture']}")
    return 0
