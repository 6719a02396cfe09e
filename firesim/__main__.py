import sys

from firesim.entry import main

sys.exit(main())
