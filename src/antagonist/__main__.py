"""``python -m antagonist``: the command-line interface."""

import sys

from antagonist.cli import main

sys.exit(main())
