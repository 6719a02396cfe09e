"""Option groups the `firesim` commands share, and what they turn into: one place for each."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from pathlib import Path

from firesim.core.limits import LIMITS
from plumbing.commands import output_file
from plumbing.inputs import InputError

PROG = "firesim"


def limited(name: str) -> Callable[[str], int | float]:
    """The argparse type of a numeric option, from the domain's one table of limits."""
    return LIMITS[name].option()


rrd_path = output_file((".rrd",))
yaml_out = output_file((".yaml", ".yml"))
png_out = output_file((".png",))


def add_world_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--world", default="random", metavar="random|NAME|FILE",
                        help="a generated town (default), a bundled map by name (see `firesim maps`), a world file "
                             "(YAML) or OpenStreetMap footprints (.geojson)")
    parser.add_argument("--agents", type=limited("agents"), default=3, help="responders (default 3)")
    parser.add_argument("--buildings", type=limited("buildings"), default=18,
                        help="buildings in a generated town (default 18)")
    parser.add_argument("--seed", type=limited("seed"), default=0, help="seed of the episode (default 0)")


def add_output_options(parser: argparse.ArgumentParser, printed: str = "one JSON object",
                       quiet: str = "no progress bar") -> None:
    """--json and --quiet, which every command that works for a while has."""
    parser.add_argument("--json", action="store_true", help=f"print {printed} on stdout")
    parser.add_argument("--quiet", action="store_true", help=quiet)


def add_workers_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--workers", type=limited("workers"), help="worker processes (default: all cores)")


def add_long_run_options(parser: argparse.ArgumentParser, run: str, printed: str) -> None:
    """--workers, --resume, --json and --quiet of a long run that writes into --out."""
    add_workers_option(parser)
    parser.add_argument("--resume", action="store_true", help=f"continue an interrupted {run} in --out")
    add_output_options(parser, printed, "no progress messages")


def add_cluster_options(parser: argparse.ArgumentParser, needs_executor: bool = True) -> None:
    """--executor and --scheduler: where the trials run (a local pool, or Dask)."""
    parser.add_argument("--executor", choices=("local", "dask"), default="local",
                        help="local process pool, or dask.distributed (default local)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="an existing Dask scheduler, e.g. tcp://host:8786 " +
                             ("(with --executor dask; default: start a LocalCluster)" if needs_executor else
                              "(implies --executor dask; without it, --executor dask starts a LocalCluster)"))


def executor_of(args: argparse.Namespace, needs_executor: bool = True) -> str:
    """The executor the options ask for (--scheduler given alone implies Dask, where allowed)."""
    if args.scheduler and args.executor != "dask":
        if needs_executor:
            raise InputError("--scheduler: goes with --executor dask")
        return "dask"
    return args.executor


def world_files(args: argparse.Namespace) -> list[Path]:
    """The file the world option reads, if any (to refuse writing over it)."""
    from firesim.world.maps import resolve_world_path

    return [] if args.world == "random" else [resolve_world_path(args.world)]


def world_spec(args: argparse.Namespace):
    """The world option, loaded once (a file is validated before any work starts), checked for
    the responders' budget (--agents x buildings) before any work."""
    from firesim.core.limits import check_scale
    from firesim.world.files import load_world

    world = args.world if args.world == "random" else load_world(args.world)
    if world == "random":  # refused from its size at once, not after generating it
        from firesim.world.grid import DEFAULT_CELL, check_world_fits
        from firesim.world.town import town_side

        side = town_side(args.buildings)
        check_world_fits((side, side), DEFAULT_CELL, args.buildings, 0.0, source="--buildings")
    try:
        check_scale(args.agents, args.buildings if world == "random" else world.n_buildings)
    except ValueError as exc:
        raise InputError(f"--agents, --buildings: {exc}") from None
    return world


def checked_policy(spec: str, option: str) -> str:
    """Validate a policy option now (a file is loaded once here); workers load it again by name."""
    from firesim.control.names import absolute, resolve_policy

    try:
        resolve_policy(spec)
    except InputError as exc:
        raise InputError(f"{option}: {exc}") from None
    return absolute(spec)


def progress_enabled(args: argparse.Namespace) -> bool | None:
    """A progress bar on a terminal unless --quiet (None: plumbing.progress decides by the terminal)."""
    return None if not args.quiet else False


def messages(args: argparse.Namespace) -> Callable[[str], None]:
    """Progress messages on stderr, unless --quiet."""
    def say(text: str) -> None:
        if not args.quiet:
            print(text, file=sys.stderr, flush=True)
    return say


def check_spawn(args: argparse.Namespace) -> None:
    """--spawn needs a display for the viewer it starts: refuse at once where there is none."""
    if args.spawn and sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                                or os.environ.get("WAYLAND_DISPLAY")):
        raise InputError("--spawn: no display here (DISPLAY is not set) for a viewer; write a recording with "
                         "--record OUT.rrd and open it with `rerun OUT.rrd` where there is one")


# Kernels every episode runs, whose compiled code numba caches: a cold cache compiles them on the first.
_KERNELS = (("firesim.core.environment", "_burn"), ("firesim.control.market", "price_batch"))


def say_if_compiling() -> None:
    """One line on stderr when the compiled kernels are not in numba's cache yet (a first run)."""
    import importlib

    try:
        cold = [name for module, name in _KERNELS
                if not os.path.exists(vars(importlib.import_module(module))[name]._cache._cache_file._index_path)]
    except (AttributeError, KeyError, ImportError):  # another numba's internals: say nothing rather than guess
        return
    if cold:
        print(f"{PROG}: compiling the simulation's kernels (a first run, or their sources changed: 20-60 s on two "
              "cores; numba caches them for every later run)", file=sys.stderr, flush=True)
