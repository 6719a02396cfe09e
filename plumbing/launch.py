"""Console scripts: import a command line, then run it, so that Ctrl-C even while the command
line is still being imported ends cleanly (exit 130, no traceback)."""

from __future__ import annotations

import importlib
import os
import sys


def _quiet_interrupts(unraisable) -> None:
    """A Ctrl-C that lands inside a callback of compiled code (numba's object cache, while it
    compiles) cannot be raised there: Python would print it as a traceback. It is dropped
    quietly instead (pressing again ends the command as usual); anything else is reported."""
    if unraisable.exc_type is not None and issubclass(unraisable.exc_type, KeyboardInterrupt):
        return
    sys.__unraisablehook__(unraisable)


def launch(prog: str, cli_module: str) -> int:
    """Import `cli_module` and return its `main()`; only the standard library is imported first."""
    sys.unraisablehook = _quiet_interrupts
    # rerun's own log lines (a sink's write failure, in several lines) would break the rule that
    # an error is one line; the commands report those failures themselves. RUST_LOG=warn shows them.
    os.environ.setdefault("RUST_LOG", "off")
    try:
        cli = importlib.import_module(cli_module)
    except KeyboardInterrupt:
        print(f"\n{prog}: interrupted", file=sys.stderr)
        return 130
    except ImportError as exc:  # a Ctrl-C while a C extension initialised (`commands.interrupted_import`)
        from plumbing.commands import interrupted_import

        if not interrupted_import(exc):
            raise
        print(f"\n{prog}: interrupted", file=sys.stderr)
        return 130
    return cli.main()
