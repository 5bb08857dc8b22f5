"""What the commands share: argument types, the ``--params`` option, and output.

Nothing here imports numpy or the model's compiled kernels: the parser of every command
is built before any command runs, and ``--help`` and ``--version`` stop there. The
argument types check their values with :mod:`antagonist.validation` when they parse one.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import sys
from collections.abc import Callable, Iterator

from antagonist.errors import ValidationError

EXIT_USAGE = 2  # a bad argument or input file, or an unusable --out: found before any work
EXIT_FAILURE = 1  # the work failed: a simulation error, a full disk
EXIT_INFEASIBLE = 3  # equilibrium: the solution needs an activation outside [0, 1] (it is printed)
EXIT_INTERRUPTED = 130  # Ctrl-C: 128 + SIGINT, as a shell reports it

# The names of antagonist.model.presets.PRESETS, spelled out: importing that module loads
# numba (through the parameter records), which --help should not pay for. A test keeps
# the two equal.
PRESET_NAMES = ("paper", "calibrated")
#: The preset of the state commands (stiffness, equilibrium) without --params: the one the
#: shipped scenarios use.
DEFAULT_PRESET = "calibrated"


def number(unit: str = "", **bounds: float) -> Callable[[str], float]:
    """An argparse type: a finite float within ``bounds`` (the keywords ``ge``, ``gt``,
    ``le``, ``lt`` of :class:`antagonist.validation.Bounds`), else a one-line error naming
    ``unit`` and the allowed range."""

    def parse(text: str) -> float:
        from antagonist.validation import Bounds, check_number

        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
        try:
            return check_number("", value, Bounds(**bounds), unit)
        except ValidationError as err:
            raise argparse.ArgumentTypeError(err.message) from None

    return parse


def integer(low: int) -> Callable[[str], int]:
    """An argparse type: an integer >= ``low``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer >= {low}, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"must be an integer >= {low}, got {value}")
        return value

    return parse


ANGLE = number("rad")
ACTIVATION = number(ge=0.0, le=1.0)


def add_params(p: argparse.ArgumentParser):
    """``--params PRESET`` and ``--json``, as the state commands take them."""
    p.add_argument(
        "--params",
        default=DEFAULT_PRESET,
        choices=list(PRESET_NAMES),
        help="plant parameter set (default: %(default)s, as the shipped scenarios; 'paper' for every "
        "value as printed, e.g. Table 3's activations; see docs/model.md)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _numpy(*names: str) -> tuple[type, ...]:
    """numpy's types ``names`` (``"ndarray"``, ``"floating"``), or none while numpy is not
    loaded: no value can be a numpy object then, and importing numpy to learn that would
    cost commands that never use it (``list``) a tenth of a second."""
    np = sys.modules.get("numpy")
    return () if np is None else tuple(getattr(np, name) for name in names)


def clean(value):
    """JSON-ready: numpy scalars to Python, non-finite floats to None, complex to {real, imag}."""
    if isinstance(value, dict):
        return {k: clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, *_numpy("ndarray"))):
        return [clean(v) for v in value]
    if isinstance(value, (complex, *_numpy("complexfloating"))):
        return {"real": clean(value.real), "imag": clean(value.imag)}
    if isinstance(value, (bool, *_numpy("bool_"))):
        return bool(value)
    if isinstance(value, (float, *_numpy("floating"))):
        return float(value) if math.isfinite(value) else None
    return value


def say(line: str) -> None:
    """A progress or log line: on stderr, so that stdout holds only the command's output."""
    print(line, file=sys.stderr, flush=True)


@contextlib.contextmanager
def stdout_to_stderr(enabled: bool = True) -> Iterator[None]:
    """Send whatever the work prints to stdout (Python's ``print`` and, at the file
    descriptor, compiled libraries' output) to stderr instead, so that a ``--json``
    command's stdout is exactly one JSON document."""
    if not enabled:
        yield
        return
    sys.stdout.flush()
    try:
        saved = os.dup(1)
        os.dup2(2, 1)
    except OSError:  # no usable descriptors (an embedding host): redirect Python's stdout only
        saved = None
    try:
        with contextlib.redirect_stdout(sys.stderr):
            yield
    finally:
        sys.stderr.flush()
        if saved is not None:
            os.dup2(saved, 1)
            os.close(saved)


def print_json(record: dict):
    """Print ``record`` as one indented JSON object (see :func:`clean`)."""
    print(json.dumps(clean(record), indent=2))


def emit(args, record: dict, units: dict, title: str):
    """Print ``record`` as JSON (with ``--json``) or as aligned lines with units."""
    if args.json:
        print_json({**record, "units": units})
        return
    print(title)
    width = max(len(k) for k in record)
    for key, value in record.items():
        text = ", ".join(map(fmt, value)) if isinstance(value, (list, *_numpy("ndarray"))) else fmt(value)
        unit = units.get(key, "")
        print(f"  {key:<{width}}  {text}" + (f" [{unit}]" if unit else ""))


def fmt(v) -> str:
    """One value of the human-readable output."""
    if v is None:
        return "-"
    if isinstance(v, (bool, str, *_numpy("bool_"))):
        return str(v)
    if isinstance(v, (complex, *_numpy("complexfloating"))):
        return f"{v.real:.6g}{v.imag:+.6g}j"
    return f"{v:.6g}"
