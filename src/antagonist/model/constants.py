"""Parameter records as the compiled kernels see them.

The frozen dataclasses of :mod:`antagonist.model.parameters` are what users build and
validate; kernels cannot take dataclasses, so each parameter set is flattened once into
these NamedTuples of floats, which numba passes by value. Field meanings and units are
those of the dataclasses; nothing here is validated again.
"""

from __future__ import annotations

from typing import NamedTuple

__all__ = ["MuscleConstants", "PlantConstants"]


class MuscleConstants(NamedTuple):
    """One muscle, Table 2 (see :class:`~antagonist.model.parameters.MuscleParams`)."""

    l_off: float
    w_l0: float
    f_max: float
    k_p: float
    p_l0: float
    v_max: float
    n_n: float
    k_v: float


class PlantConstants(NamedTuple):
    """Joint, both muscles and the tip load mass, with derived quantities precomputed.

    ``inertia`` is J + M_L l² and ``gravity_moment`` is (m l/2 + M_L l) g, or 0 with
    gravity switched off, so that τ_G = gravity_moment · cos α (eq. 7, MODEL.md 1).
    ``limits_on`` is 1.0 or 0.0. ``extensor`` and ``flexor`` are MuscleConstants for the
    paper's curves, or the record of another curve family (:mod:`antagonist.model.curves`),
    whose type picks the family's compiled curves.
    """

    r: float
    extensor: MuscleConstants
    flexor: MuscleConstants
    inertia: float
    gravity_moment: float
    length: float
    alpha_min: float
    alpha_max: float
    limits_on: float
    limit_stiffness: float
    limit_damping: float
