import sys

from strategy_game.entry import main

sys.exit(main())
