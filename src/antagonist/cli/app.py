"""The top-level parser, dispatch to the commands, and errors mapped to exit statuses."""

from __future__ import annotations

import argparse
import atexit
import os
import re
import sys
from collections.abc import Sequence

from antagonist._version import __version__
from antagonist.cli import curves, equilibrium, export, reproduce, run, stability, stiffness, sweep
from antagonist.cli import list as list_command
from antagonist.cli.common import EXIT_FAILURE, EXIT_INFEASIBLE, EXIT_INTERRUPTED, EXIT_USAGE
from antagonist.errors import AntagonistError, ValidationError

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing, which --help does not need
if TYPE_CHECKING:
    from typing import NoReturn

__all__ = ["build_parser", "console", "main"]

UNITS_HELP = (
    "All quantities in SI units: angles in rad, angular velocities in rad/s, torques in "
    "Nm, forces in N, masses in kg, stiffness in Nm/rad, viscosity in Nms/rad; "
    "activations in [0, 1]."
)

NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)(e[-+]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)

# In the order they are listed by --help.
COMMANDS = (stiffness, equilibrium, stability, run, reproduce, sweep, export, curves, list_command)


class _Parser(argparse.ArgumentParser):
    """argparse, but errors are one line without the usage block, and every negative
    number is a value (``--alpha -1e-3``, ``--omega -inf``), not an unknown option."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # argparse's own pattern knows only -1 and -1.5; no option here starts with a digit.
        self._negative_number_matcher = NEGATIVE_NUMBER

    def error(self, message: str):
        message = message.removeprefix("argument ")
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command; each sets ``run`` to its command function."""
    parser = _Parser(
        prog="antagonist",
        description="Simulate, analyse and control a joint driven by two antagonistic Hill-type muscles.",
        epilog=UNITS_HELP
        + f" Exit status: 0 done, 1 the work failed, 2 a bad argument, {EXIT_INFEASIBLE} (equilibrium) no "
        f"feasible equilibrium, {EXIT_INTERRUPTED} interrupted. Progress goes to stderr: with --json, stdout "
        "is one JSON document.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)
    for module in COMMANDS:
        module.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status.

    0: done; 1: the work failed (:class:`~antagonist.errors.AntagonistError`, a file that
    cannot be written); 2: a bad argument or input, refused before any work; 3: ``equilibrium``
    found no feasible equilibrium (printed all the same); 130: interrupted (Ctrl-C). Errors
    are one line on stderr, without a traceback; progress lines go to stderr too.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except KeyboardInterrupt:  # Ctrl-C: files are written atomically, so none is left half-written
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # output piped into e.g. `head`, which stopped reading
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - silence the flush at exit
        return EXIT_FAILURE
    except ValidationError as err:
        print(f"{parser.prog} {args.command}: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except AntagonistError as err:
        print(f"{parser.prog} {args.command}: error: {err}", file=sys.stderr)
        return EXIT_FAILURE
    except OSError as err:  # a full disk, a vanished directory, no permission
        print(f"{parser.prog} {args.command}: error: cannot write the output ({err})", file=sys.stderr)
        return EXIT_FAILURE


def console() -> NoReturn:
    """The ``antagonist`` command (its console script, ``python -m antagonist``): :func:`main`
    on ``sys.argv``, then the end of the process.

    It ends the way the interpreter does (other threads joined, ``atexit`` handlers run,
    stdout and stderr flushed), except that it skips the teardown after that, in which
    Python frees every module and object one by one: after ``run`` that teardown took 0.2
    to 0.35 s of CPU, a fifth of the process, mostly numba's and matplotlib's objects.
    Every file a command writes is closed by then. :func:`main` itself returns, for
    callers in Python; ``--help``, ``--version`` and bad arguments end through argparse's
    ``SystemExit``, the usual way.
    """
    status = int(main() or 0)
    threading = sys.modules.get("threading")
    shutdown, exit_handlers = getattr(threading, "_shutdown", None), getattr(atexit, "_run_exitfuncs", None)
    if (threading is not None and shutdown is None) or exit_handlers is None:  # another Python: the usual way
        sys.exit(status)
    if shutdown is not None:
        shutdown()  # what the interpreter does first: join the other (non-daemon) threads
    exit_handlers()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe or stream: nothing more can be said
            status = status or EXIT_FAILURE
    os._exit(status)
