"""``python -m antagonist.cli``: the command-line interface."""

from antagonist.cli import console

console()
