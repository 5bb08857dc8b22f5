"""``python -m antagonist.cli``: the command-line interface."""

import sys

from antagonist.cli import main

sys.exit(main())
