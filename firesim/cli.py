"""The `firesim` command line (DESIGN §3.4)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from learner.inputs import InputError

PROG = "firesim"


# ------------------------------------------------------------------ option types


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def seed_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer seed, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer seed, got {text!r}")
    return value


def rrd_path(text: str) -> Path:
    path = Path(text)
    if path.suffix != ".rrd":
        raise argparse.ArgumentTypeError(f"expected a file name ending in .rrd, got {text!r}")
    if path.exists() and path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a directory")
    return path


class _Parser(argparse.ArgumentParser):
    """argparse, but errors are one line: 'firesim run: error: --ticks: expected ...'."""

    def error(self, message: str) -> None:  # noqa: D102
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog=PROG, description="Disaster response with a market steered by imitation learning.")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    commands.required = True

    run = commands.add_parser("run", help="run one episode", description="Run one disaster-response episode.")
    add_world_options(run)
    run.add_argument("--ticks", type=positive_int, default=500, help="ticks of 1 s to simulate (default 500)")
    run.add_argument("--policy", default="default", help="default (nearest fire, the paper's baseline)")
    run.add_argument("--record", type=rrd_path, metavar="OUT.rrd", help="write a rerun recording of the episode")
    run.add_argument("--spawn", action="store_true", help="stream to a new rerun viewer instead of a file")
    run.add_argument("--json", action="store_true", help="print one JSON object with the results on stdout")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(handler=command_run)

    bench = commands.add_parser("bench", help="measure speed", description="Measure the speed of each part.")
    bench.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    bench.add_argument("--quiet", action="store_true", help="no progress messages")
    bench.set_defaults(handler=command_bench)
    return parser


def add_world_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--world", default="random", metavar="random|FILE",
                        help="a generated town (default) or a world file (YAML)")
    parser.add_argument("--agents", type=positive_int, default=3, help="responders (default 3)")
    parser.add_argument("--buildings", type=positive_int, default=18,
                        help="buildings in a generated town (default 18)")
    parser.add_argument("--seed", type=seed_int, default=0, help="seed of the episode (default 0)")


# ------------------------------------------------------------------ commands


def resolve_policy(spec: str):
    from firesim.policy import DefaultPolicy

    if spec == "default":
        return DefaultPolicy()
    raise InputError(f"--policy: expected 'default', got {spec!r}")


def command_run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from firesim.simulation import SimConfig, make_simulation
    from learner.progress import Progress

    policy = resolve_policy(args.policy)
    config = replace(SimConfig(), n_agents=args.agents, ticks=args.ticks)
    sim = make_simulation(args.seed, config, world=args.world, n_buildings=args.buildings, policy=policy)
    recorder = stream = None
    if args.record or args.spawn:
        from firesim import recording

        stream = recording.open_recording(args.record, recording.run_blueprint(policy.name), spawn=args.spawn)
        recorder = recording.EpisodeRecorder(stream, policy.name, sim)
    interrupted = False
    try:
        with Progress(args.ticks, "firesim run", enabled=None if not args.quiet else False) as bar:
            for _ in range(args.ticks):
                sim.step()
                if recorder is not None:
                    recorder.log_tick(sim)
                bar.advance()
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if stream is not None:
            from firesim import recording

            recording.close(stream, recorder)
    result = {"value_remaining": sim.value_remaining, "policy": policy.name, "seed": args.seed,
              "ticks": sim.tick, "agents": args.agents, "buildings": sim.world.n_buildings,
              "world": args.world}
    if args.json:
        print(json.dumps(result))
    else:
        print(f"value remaining {sim.value_remaining:.1%} after {sim.tick} ticks "
              f"({args.agents} agents, {sim.world.n_buildings} buildings, seed {args.seed}, policy {policy.name})")
        if args.record:
            print(f"recording written to {args.record}")
    if interrupted:
        print(f"{PROG} run: interrupted after {sim.tick} ticks", file=sys.stderr)
        return 130
    return 0


def command_bench(args: argparse.Namespace) -> int:
    from firesim.bench import run_bench

    result = run_bench(log=None if args.quiet or args.json else print)
    if args.json:
        print(json.dumps(result))
    return 0


# ------------------------------------------------------------------ entry point


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except InputError as exc:
        print(f"{PROG} {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
