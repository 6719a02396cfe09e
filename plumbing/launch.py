"""Console scripts: import a command line, then run it, so that Ctrl-C even while the command
line is still being imported ends cleanly (exit 130, no traceback)."""

from __future__ import annotations

import importlib
import sys


def launch(prog: str, cli_module: str) -> int:
    """Import `cli_module` and return its `main()`; only the standard library is imported first."""
    try:
        cli = importlib.import_module(cli_module)
    except KeyboardInterrupt:
        print(f"\n{prog}: interrupted", file=sys.stderr)
        return 130
    return cli.main()
