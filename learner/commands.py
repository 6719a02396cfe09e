"""Plumbing shared by the command lines: one-line argparse errors, and running a handler
with user errors as exit status 2 and Ctrl-C as exit status 130, never a traceback."""

from __future__ import annotations

import argparse
import sys

from learner.inputs import InputError, UndefinedNumber


class OneLineParser(argparse.ArgumentParser):
    """argparse, but errors are one line: 'firesim run: error: --ticks: expected ...'."""

    def error(self, message: str) -> None:  # noqa: D102
        self.exit(2, f"{self.prog}: error: {message}\n")


def run_handler(prog: str, args: argparse.Namespace, interrupted_hint: str = "") -> int:
    """Call `args.handler(args)`; an InputError prints one line and returns 2."""
    command = " ".join(x for x in (prog, args.command, getattr(args, "demos_command", None)) if x)
    try:
        return args.handler(args)
    except InputError as exc:
        print(f"{command}: error: {exc}", file=sys.stderr)
        return 2
    except UndefinedNumber as exc:
        print(f"{command}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"\n{command}: interrupted{interrupted_hint}", file=sys.stderr)
        return 130
