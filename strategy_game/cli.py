"""The `strategy-game` command line. The game itself is not built yet (see the README)."""

from __future__ import annotations

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    return argparse.ArgumentParser(
        prog="strategy-game",
        description="The adversarial strategy game of Duvallet & Stentz (2010). Not built yet: "
                    "its rules, opponents, expert and learned counter-strategies are planned work.")


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    parser.parse_args(argv)
    parser.print_help()
    return 0


if __name__ == "__main__":
    sys.exit(main())
