"""The paper's curves, eqs. (3)-(5): the default family.

They are written once, in :mod:`antagonist.model.muscle`; this module only gathers them
beside the other families. They take the paper's variables directly (ΔL [m], V [m/s])
and need no optimal fibre length.
"""

from __future__ import annotations

from antagonist.model.muscle import (
    force_length_active_kernel,
    force_length_active_slope_kernel,
    force_length_passive_integral_kernel,
    force_length_passive_kernel,
    force_length_passive_slope_kernel,
    force_velocity_kernel,
    force_velocity_slope_kernel,
)

__all__ = [
    "force_length_active_kernel",
    "force_length_active_slope_kernel",
    "force_length_passive_integral_kernel",
    "force_length_passive_kernel",
    "force_length_passive_slope_kernel",
    "force_velocity_kernel",
    "force_velocity_slope_kernel",
]
