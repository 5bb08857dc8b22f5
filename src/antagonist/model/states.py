"""How a part of the simulated system declares its states.

Every part with memory (the joint's mechanics; muscle activation dynamics; later
compliant tendons, delay lines, more joints) declares its states as :class:`StateDecl`
records: name, unit, initial value, bounds. The system (:mod:`antagonist.engine.system`)
lays the parts' declarations end to end into one state vector, so that engines, batches,
results, linearisations and phase portraits see one array with named entries, whatever
parts a scenario switches on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["StateDecl", "StateLayout"]


@dataclass(frozen=True)
class StateDecl:
    """One state of the simulated system.

    Attributes
    ----------
    name : str
        Signal name in results (``alpha``, ``a1``, ...).
    unit : str
        SI unit ("" for dimensionless).
    initial : float
        Value at t = 0. NaN means "from the first command" (an activation starting at the
        first excitation u(0)); the engine fills it in at the first sample.
    lower, upper : float
        Physically meaningful range; outside it the state is implausible. The engines
        check every state against its range once per grid interval (fixed step) or per
        recorded segment (reference) and stop a run that leaves it
        (:mod:`antagonist.engine.guards`).
    doc : str
        One line for documentation and result metadata.
    """

    name: str
    unit: str
    initial: float
    lower: float = -math.inf
    upper: float = math.inf
    doc: str = ""


@dataclass(frozen=True)
class StateLayout:
    """The states of a system in vector order, with each part's slice."""

    states: tuple[StateDecl, ...]
    slices: dict[str, slice]

    @classmethod
    def of(cls, parts: list[tuple[str, tuple[StateDecl, ...]]]) -> StateLayout:
        """Lay out ``(part name, declarations)`` pairs end to end."""
        states, slices, at = [], {}, 0
        for part, decls in parts:
            slices[part] = slice(at, at + len(decls))
            states.extend(decls)
            at += len(decls)
        return cls(tuple(states), slices)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.states)

    @property
    def units(self) -> dict[str, str]:
        return {s.name: s.unit for s in self.states}

    def __len__(self) -> int:
        return len(self.states)

    @property
    def lower(self) -> tuple[float, ...]:
        """Each state's lower bound, in vector order."""
        return tuple(s.lower for s in self.states)

    @property
    def upper(self) -> tuple[float, ...]:
        """Each state's upper bound, in vector order."""
        return tuple(s.upper for s in self.states)

    def index(self, name: str) -> int:
        """Position of the state ``name`` in the vector."""
        return self.names.index(name)
