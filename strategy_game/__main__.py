import sys

from strategy_game.cli import main

sys.exit(main())
