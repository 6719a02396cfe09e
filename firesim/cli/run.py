"""`firesim run`: one episode, optionally recorded."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from firesim.cli.options import (
    PROG,
    add_output_options,
    add_world_options,
    check_spawn,
    limited,
    progress_enabled,
    rrd_path,
    say_if_compiling,
    world_files,
    world_spec,
)
from plumbing import interrupts
from plumbing.commands import refuse_overwriting_inputs
from plumbing.inputs import strict_json


def add_parser(commands) -> None:
    from firesim.control.names import POLICY_HELP

    run = commands.add_parser("run", help="run one episode", description="Run one disaster-response episode.")
    add_world_options(run)
    run.add_argument("--ticks", type=limited("ticks"), default=500, help="ticks of 1 s to simulate (default 500)")
    run.add_argument("--policy", default="default", help=POLICY_HELP)
    run.add_argument("--record", type=rrd_path, metavar="OUT.rrd", help="write a rerun recording of the episode")
    run.add_argument("--spawn", action="store_true", help="stream to a new rerun viewer instead of a file")
    add_output_options(run, "one JSON object with the results")
    run.set_defaults(handler=command_run)


def command_run(args: argparse.Namespace) -> int:
    from contextlib import nullcontext
    from dataclasses import replace

    from firesim.control.episode import SimConfig, make_simulation, run_episode
    from firesim.control.names import resolve_policy
    from plumbing.progress import Progress

    check_spawn(args)
    from firesim.control.names import policy_file

    read = [Path(f) for f in [policy_file(args.policy)] if f]
    refuse_overwriting_inputs({"--record": args.record}, {"--world": world_files(args), "--policy": read})
    policy = resolve_policy(args.policy)
    config = replace(SimConfig(), n_agents=args.agents, ticks=args.ticks)
    world = world_spec(args)  # a world file is validated before anything is said of compiling
    say_if_compiling()  # one line on stderr when the kernels compile (a first run)
    sim = make_simulation(args.seed, config, world=world, n_buildings=args.buildings, policy=policy)
    interrupted = False
    if args.record or args.spawn:
        from firesim.viz.recording import recorded_episode

        recording = recorded_episode(args.record, args.spawn, sim, policy.name)
    else:
        recording = nullcontext()
    with Progress(args.ticks, "firesim run", enabled=progress_enabled(args)) as bar, recording as recorder:
        def after_tick(sim) -> None:
            if recorder is not None:
                recorder.log_tick(sim)
            bar.advance()
        try:
            run_episode(sim, args.ticks, after_tick)
        except KeyboardInterrupt:
            interrupted = True
            interrupts.answered()  # reported below, after the episode's result
    print_run(args, sim, policy.name)
    if interrupted:
        print(f"{PROG} run: interrupted after {sim.tick} ticks", file=sys.stderr)
        return 130
    return 0


def print_run(args: argparse.Namespace, sim, policy_name: str) -> None:
    result = {"value_remaining": sim.value_remaining, "policy": policy_name, "seed": args.seed, "ticks": sim.tick,
              "agents": args.agents, "buildings": sim.world.n_buildings, "world": args.world}
    if sim.world.skipped:
        result["skipped"] = sim.world.skipped
    if args.json:
        print(strict_json(result))
        return
    if sim.world.skipped:
        print("map import skipped " + ", ".join(f"{n} {k.replace('_', ' ')}" for k, n in sim.world.skipped.items()))
    print(f"value remaining {sim.value_remaining:.1%} after {sim.tick} ticks ({args.agents} agents, "
          f"{sim.world.n_buildings} buildings, seed {args.seed}, policy {policy_name})")
    if args.record:
        print(f"recording written to {args.record}")
