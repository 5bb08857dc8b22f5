"""Exceptions raised by antagonist.

Every invalid input raises :class:`ValidationError`, whose message starts with the name
(or key path) of the offending input, then says what is allowed and what was given::

    ValidationError: MuscleParams.w_l0: must be > 0 [m], got -0.1

The command line prints that one line and exits with status 2.
"""

from __future__ import annotations

__all__ = ["AntagonistError", "SimulationError", "ValidationError"]


class AntagonistError(Exception):
    """Base class of the errors this package raises on purpose."""


class ValidationError(AntagonistError, ValueError):
    """An input is outside its allowed range, of the wrong type, or unknown.

    Parameters
    ----------
    key : str
        Name or key path of the input, e.g. ``"a1"`` or ``"loads[1].duration"``.
    message : str
        What is allowed and what was given, e.g. ``"must be > 0, got -0.02"``.
    """

    def __init__(self, key: str, message: str):
        self.key = key
        self.message = message
        super().__init__(f"{key}: {message}" if key else message)

    def under(self, prefix: str) -> ValidationError:
        """The same error with ``prefix`` put in front of its key path."""
        if not prefix:
            return self
        sep = "" if not self.key or self.key.startswith("[") else "."
        return ValidationError(f"{prefix}{sep}{self.key}", self.message)


class SimulationError(AntagonistError, RuntimeError):
    """A simulation could not continue (for example it diverged)."""
