"""The console script `firesim`: import the command line, then run it, so that Ctrl-C even
while the command line is still being imported ends cleanly (exit 130, no traceback)."""

from __future__ import annotations

import sys


def main() -> int:
    try:
        from firesim.cli import main as run
    except KeyboardInterrupt:
        print("\nfiresim: interrupted", file=sys.stderr)
        return 130
    return run()
