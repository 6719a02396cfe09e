"""Console scripts: import a command line, then run it, so that Ctrl-C even while the command
line is still being imported ends cleanly (exit 130, no traceback)."""

from __future__ import annotations

import _thread
import importlib
import os
import sys
import threading


def _redeliver_interrupts(unraisable) -> None:
    """A Ctrl-C or SIGTERM that lands inside a callback of compiled code (numba's object cache
    while it compiles, its dispatcher's look at an argument's type) cannot be raised there:
    Python would print it as a traceback and carry on, and the command would run to its end.
    It is delivered again instead, a moment later from another thread (raised in this hook it
    would be lost the same way), to be raised at a bytecode outside the callback
    (`plumbing.interrupts`); anything else is reported."""
    if unraisable.exc_type is not None and issubclass(unraisable.exc_type, KeyboardInterrupt):
        interrupts = sys.modules.get("plumbing.interrupts")
        if interrupts is not None:  # delivered again here, so `interrupts.check` must not raise it too
            interrupts.answered()
        again = threading.Timer(REDELIVERY_S, _thread.interrupt_main)
        again.daemon = True
        again.start()
        return
    sys.__unraisablehook__(unraisable)


REDELIVERY_S = 0.005  # long enough for the compiled code to return from its callback


def launch(prog: str, cli_module: str) -> int:
    """Import `cli_module` and return its `main()`; only the standard library is imported first."""
    sys.unraisablehook = _redeliver_interrupts
    # rerun's own log lines (a sink's write failure, in several lines) would break the rule that
    # an error is one line; the commands report those failures themselves. RUST_LOG=warn shows them.
    os.environ.setdefault("RUST_LOG", "off")
    try:
        cli = importlib.import_module(cli_module)
    except KeyboardInterrupt:
        print(f"\n{prog}: interrupted", file=sys.stderr)
        return 130
    except ImportError as exc:  # a Ctrl-C while a C extension initialised (`interrupts.caused_by_interrupt`)
        from plumbing.interrupts import caused_by_interrupt

        if not caused_by_interrupt(exc):
            raise
        print(f"\n{prog}: interrupted", file=sys.stderr)
        return 130
    return cli.main()
