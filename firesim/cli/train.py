"""`firesim train`: learn a policy from demonstrations; `firesim policy`: a policy's card."""

from __future__ import annotations

import argparse
from pathlib import Path

from firesim.cli.options import (
    add_output_options,
    limited,
    png_out,
    progress_enabled,
    rrd_path,
    say_if_compiling,
    yaml_out,
)
from plumbing.commands import refuse_overwriting_inputs
from plumbing.inputs import strict_json


def add_parser(commands) -> None:
    from firesim.learning.defaults import TRAINING

    train = commands.add_parser("train", help="learn a policy from demonstrations (MMP)",
                                description="Learn the market's bias from demonstrations by Maximum Margin Planning.")
    train.add_argument("--demos", action="append", metavar="DEMOS.yaml",
                       help="demonstration file (repeatable; default: the six bundled scenes)")
    train.add_argument("--iterations", type=limited("iterations"), default=500,
                       help="subgradient steps (default 500)")
    train.add_argument("--regularization", type=limited("regularization"), default=TRAINING["regularization"],
                       help=f"lambda (default {TRAINING['regularization']})")
    train.add_argument("--step-size", type=limited("step_size"), default=TRAINING["step_size"],
                       help=f"seconds of bias per unit of feature per step (default {TRAINING['step_size']})")
    train.add_argument("--schedule", choices=("constant", "sqrt", "inverse"), default=TRAINING["schedule"],
                       help="step size: constant, step/sqrt(t), or 1/(lambda t) (default constant)")
    train.add_argument("--loss-scale", type=limited("loss_scale"), default=TRAINING["loss_scale"],
                       help=f"margin in seconds per responder sent elsewhere (default {TRAINING['loss_scale']})")
    train.add_argument("--no-averaging", action="store_true", help="return the last iterate, not the tail average")
    train.add_argument("--inference", choices=("auction", "optimal"), default="auction",
                       help="market for the loss-augmented problem (default auction)")
    train.add_argument("--model", choices=("linear", "boosted"), default="linear",
                       help="linear: a weight per feature (default); boosted: then LEARCH's regression trees on top")
    train.add_argument("--out", type=yaml_out, required=True, metavar="POLICY.yaml")
    train.add_argument("--record", type=rrd_path, metavar="OUT.rrd", help="record the objective and agreement curves")
    add_output_options(train)
    train.set_defaults(handler=command_train)

    card = commands.add_parser("policy", help="describe a policy file: its card",
                               description="What a policy's weights mean, in words and units (seconds of bias "
                                           "per unit of feature), where it came from, and a bar chart.")
    card.add_argument("policy_file", metavar="POLICY.yaml")
    card.add_argument("--png", type=png_out, metavar="CARD.png", help="draw the card's bar chart to a PNG")
    card.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    card.set_defaults(handler=command_policy)


def command_train(args: argparse.Namespace) -> int:
    from firesim.learning.demos import bundled_path
    from firesim.learning.training import train_policy
    from plumbing.progress import Progress

    paths = args.demos or [str(bundled_path())]
    refuse_overwriting_inputs({"--out": args.out, "--record": args.record}, {"--demos": [Path(p) for p in paths]})
    say_if_compiling()  # one line on stderr when the kernels compile (a first run)
    with Progress(args.iterations, "MMP", enabled=progress_enabled(args)) as bar:
        trained = train_policy(paths, args.iterations, regularization=args.regularization, step_size=args.step_size,
                               schedule=args.schedule, loss_scale=args.loss_scale, averaging=not args.no_averaging,
                               inference=args.inference, on_iteration=lambda t: bar.advance(), model=args.model)
    if args.record:
        record_curves(args.record, trained.planner)
    trained.policy.save(args.out)  # last, so a failing recording leaves no policy behind
    result = dict(trained.report(), iterations=args.iterations, out=str(args.out))
    if args.json:
        print(strict_json(result))
        return 0
    trees = f", {result['trees']} trees on top" if "trees" in result else ""
    print(f"trained on {len(trained.examples)} demonstrations in {trained.seconds:.2f} s: objective "
          f"{result['final_objective']:.3f}{trees}, reproduces {result['train_agreement']:.0%} of the demonstrated "
          "decisions")
    for name, weight in result["weights"].items():
        print(f"  {name:>15} {weight:9.3f}")
    print(f"policy written to {args.out}")
    return 0


def record_curves(path: Path, planner) -> None:
    """The objective and agreement curves of a training run, to a recording."""
    from firesim.viz import demo_recording, recording

    stream = recording.open_recording(path, demo_recording.training_blueprint())
    try:
        demo_recording.record_training(stream, planner.objective_curve_, planner.agreement_curve_)
    finally:
        recording.close(stream)


def command_policy(args: argparse.Namespace) -> int:
    from firesim.control.names import load_firesim_policy
    from firesim.viz.policy_card import card, card_text, draw_card

    refuse_overwriting_inputs({"--png": args.png}, {"POLICY.yaml": [Path(args.policy_file)]})
    info = card(load_firesim_policy(args.policy_file))
    if args.png:
        draw_card(info, args.png)
    if args.json:
        print(strict_json(info))
    else:
        print(card_text(info) + (f"\ncard drawn to {args.png}" if args.png else ""))
    return 0
