"""`firesim compare`: paired trials of two policies; `firesim demo`: the paper's experiment."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from firesim.cli.options import (
    add_cluster_options,
    add_output_options,
    add_workers_option,
    add_world_options,
    checked_policy,
    executor_of,
    limited,
    progress_enabled,
    say_if_compiling,
    world_spec,
)
from plumbing.commands import output_folder
from plumbing.inputs import strict_json


def add_parser(commands) -> None:
    from firesim.control.names import POLICY_HELP

    compare = commands.add_parser("compare", help="paired trials of a policy against a baseline",
                                  description="Run paired trials (same world and random streams for both policies) "
                                              "and write trials.jsonl, summary.json and histogram.png to --out.")
    compare.add_argument("--policy", required=True, help=POLICY_HELP)
    compare.add_argument("--baseline", default="default", help="the policy to beat (default: default)")
    compare.add_argument("--trials", type=limited("trials"), default=100, help="paired trials (default 100)")
    compare.add_argument("--ticks", type=limited("ticks"), default=500, help="ticks per episode (default 500)")
    add_world_options(compare)
    add_workers_option(compare)
    add_cluster_options(compare)
    compare.add_argument("--out", type=output_folder, required=True, metavar="DIR", help="folder for the results")
    compare.add_argument("--record-trials", type=limited("record_trials"), default=0, metavar="K",
                         help="write side-by-side recordings of the first K trials into --out")
    compare.add_argument("--resume", action="store_true", help="continue an interrupted comparison in --out")
    add_output_options(compare, "the summary as one JSON object")
    compare.set_defaults(handler=command_compare)

    demo = commands.add_parser("demo", help="the main job: train, compare, record (as the paper did)",
                               description="Train on the six bundled demonstrations, compare learned against "
                                           "default over paired trials on all cores (and the bundled iterated "
                                           "policy on the same trials), record a telling trial side by side, and "
                                           "print our figures beside the paper's.")
    demo.add_argument("--trials", type=limited("trials"), default=100, help="paired trials (default 100)")
    demo.add_argument("--ticks", type=limited("ticks"), default=500, help="ticks per episode (default 500)")
    add_workers_option(demo)
    demo.add_argument("--seed", type=limited("seed"), default=2010, help="seed of the comparison (default 2010)")
    demo.add_argument("--out", type=output_folder, default=Path("recordings"), metavar="DIR",
                      help="where firesim_demo.rrd and the firesim_demo/ results go (default recordings)")
    demo.add_argument("--quiet", action="store_true", help="no progress bar")
    demo.set_defaults(handler=command_demo)


def command_compare(args: argparse.Namespace) -> int:
    from firesim.learning.evaluation import FireTrialSpec, compare, record_trial
    from firesim.world.maps import resolve_world_path
    from learner.evaluation import trial_seeds
    from plumbing.progress import Progress

    executor = executor_of(args)
    world = args.world if args.world == "random" else str(resolve_world_path(args.world).resolve())
    world_spec(args)  # validate a world file before any work
    spec = FireTrialSpec(checked_policy(args.policy, "--policy"), checked_policy(args.baseline, "--baseline"),
                         args.ticks, args.agents, args.buildings, world)
    say_if_compiling()  # one line on stderr when the kernels compile (a first run)
    with Progress(args.trials, "firesim compare", enabled=progress_enabled(args)) as bar:
        summary = compare(spec, args.trials, args.seed, args.out, executor, args.workers, args.scheduler,
                          args.resume, on_row=bar.advance)
    seeds = trial_seeds(args.seed, args.trials)
    for index in range(min(args.record_trials, args.trials)):
        record_trial(spec, index, seeds[index], args.out / f"trial_{index:03d}.rrd")
    if args.json:
        print(strict_json(summary))
    else:
        print(summary_text(summary))
        print(f"results in {args.out}/: trials.jsonl, summary.json, histogram.png")
    return 0


def summary_text(summary: dict) -> str:
    low, high = summary["difference_ci95"]
    return (f"{summary['trials']} paired trials: policy wins {summary['wins']}, loses {summary['losses']}, "
            f"ties {summary['ties']}\n"
            f"mean value remaining {summary['mean_policy']:.3f} (policy) vs {summary['mean_baseline']:.3f} "
            f"(baseline); difference {summary['mean_difference']:+.3f} [95% CI {low:+.3f}, {high:+.3f}]\n"
            f"Wilcoxon signed-rank p = {summary['p_value']:.2g}, sign test p = {summary['sign_test_p_value']:.2g}")


def command_demo(args: argparse.Namespace) -> int:
    from firesim.learning.experiments import paper_demo, paper_table
    from plumbing.progress import Progress

    start = time.perf_counter()

    def trained(result, path: Path) -> None:
        print(f"1. trained on the six bundled demonstrations: reproduces {result.planner.train_agreement_:.0%} of "
              f"them -> {path}")

    say_if_compiling()  # one line on stderr when the kernels compile (a first run)
    with Progress(2 * args.trials, "2. paired trials", enabled=progress_enabled(args)) as bar:
        demo = paper_demo(args.out, args.trials, args.ticks, args.seed, args.workers, trained, bar.advance)
    telling = demo.telling
    print(f"2. {args.trials} paired trials of {args.ticks} ticks (3 agents, 18 buildings), learned and the bundled "
          f"iterated policy each against the default -> {demo.folder}/")
    print(f"3. trial {telling['trial']} (learned {telling['policy']:.0%} vs default {telling['baseline']:.0%}) "
          f"recorded side by side with iterated -> {demo.recording}  (open with: rerun {demo.recording})\n")
    for name, paper, ours in paper_table(demo.summary, demo.iterated):
        print(f"  {name:<32} {paper:>18} {ours:>13}")
    print(f"\ndone in {time.perf_counter() - start:.0f} s; histogram: {demo.folder / 'histogram.png'}")
    return 0
