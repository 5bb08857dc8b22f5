"""``python -m antagonist``: the command-line interface."""

from antagonist.cli import console

console()
