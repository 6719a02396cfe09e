"""The console script `strategy-game`: import the command line, then run it, so that Ctrl-C even
while the command line is still being imported ends cleanly (exit 130, no traceback)."""

from __future__ import annotations

import sys


def main() -> int:
    try:
        from strategy_game.cli import main as run
    except KeyboardInterrupt:
        print("\nstrategy-game: interrupted", file=sys.stderr)
        return 130
    return run()
