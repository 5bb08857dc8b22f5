"""How physics functions are compiled.

Every equation of the model is written once, as a plain Python function of scalars, and
compiled with :func:`kernel` (``numba.njit``). Kernels call each other and are called from
compiled loops: the fast fixed-step engine, the batch runner, and the vectorised
evaluators behind the public numpy API. Structured parameters arrive as NamedTuples of
floats (see :mod:`antagonist.model.constants`), which numba passes by value at no cost.
:func:`elementwise` turns a kernel of scalar floats into a function of scalars or
broadcast arrays for the Python API.

Kernels cache their machine code on disk, so a second process does not compile again.
IEEE semantics are kept (no ``fastmath``): results are reproducible bit for bit.
"""

from __future__ import annotations

import functools

import numba
import numpy as np

__all__ = ["array_kernel", "elementwise", "kernel", "loop_kernel"]


def kernel(fn):
    """Compile a scalar physics function (scalars and NamedTuples in, scalars out)."""
    return numba.njit(cache=True, nogil=True, error_model="numpy")(fn)


def array_kernel(fn):
    """Compile a small kernel that takes arrays (load tables, schedules); inlined into callers.

    A call that is not inlined reference-counts each array argument, and those updates
    cost more than the arithmetic of these kernels (an RK4 step of this plant: 0.57 us
    with the array-taking kernels called, 0.17 us with them inlined). Inlining every
    scalar kernel as well gave no measurable gain and made the first compilation several
    times longer, so scalar kernels are plain :func:`kernel` calls.
    """
    return numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")(fn)


def loop_kernel(fn):
    """Compile a driver (a stepping loop, an integrator step, a controller sample).

    Drivers are not inlined: they run a few times per step, and inlining them would
    multiply the compiled code (and the compile time) for no measurable gain.
    """
    return numba.njit(cache=True, nogil=True, error_model="numpy")(fn)


def elementwise(compiled):
    """The kernel ``compiled`` (scalar floats in, float out) applied over broadcast arrays.

    Returns a float for scalar inputs and an ndarray otherwise.
    """
    vectorized = np.vectorize(compiled, otypes=[float])

    @functools.wraps(compiled.py_func)
    def apply(*args):
        out = vectorized(*(np.asarray(a, dtype=float) for a in args))
        return float(out) if out.ndim == 0 else out

    return apply
