"""``python -m optstroke.cli``."""

import sys

from optstroke.cli import main

sys.exit(main())
