"""``python -m law_nav.cli <command>``: the same as ``law-nav <command>``."""
import sys

from law_nav.cli import main

sys.exit(main())
