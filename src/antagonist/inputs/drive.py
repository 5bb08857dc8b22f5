"""The base of everything that can drive the muscles of a :class:`~antagonist.Scenario`."""

from __future__ import annotations

__all__ = ["DriveSpec"]


class DriveSpec:
    """Base class of drive specs: open-loop schedules, controllers, and drives of your own.

    A subclass is a validated, frozen description (what a scenario file or a user gives);
    how it runs is registered once with :func:`antagonist.engine.drives.register_drive`.
    """

    __slots__ = ()
