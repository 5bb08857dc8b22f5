"""The engines' compiled functions for drives defined outside the package, compiled in memory.

numba caches each compiled function's specialisations in one index file per function,
and loading that index unpickles the argument types of *every* specialisation in it. If
the engines cached a specialisation for a drive record defined in a user's module, every
later process would have to import that module just to load the engines' cache (and
fails with ModuleNotFoundError where it cannot). So the package's cache holds only the
package's own types, and drives registered from outside run on copies of the engine
functions that are compiled in memory, once per process: :func:`engine_functions`.

The copies are the same Python functions (same code objects) with their references to
one another rebound to the copies, so that no cached function is specialised for a
foreign type.
"""

from __future__ import annotations

import functools
import types
from types import SimpleNamespace

import numba

__all__ = ["engine_functions"]


def _family(with_batch: bool = True):
    from antagonist.engine import fixed_step, system

    family = {
        "system_rhs_kernel": system.system_rhs_kernel,
        "system_rhs": system.system_rhs,
        "rk4_step_kernel": fixed_step.rk4_step_kernel,
        "rk4_called_kernel": fixed_step.rk4_called_kernel,
        "interval_steps_kernel": fixed_step.interval_steps_kernel,
        "step_through_events_kernel": fixed_step.step_through_events_kernel,
        "sample_drive_kernel": fixed_step.sample_drive_kernel,
        "run_fixed_step_kernel": fixed_step.run_fixed_step_kernel,
    }
    if with_batch:
        from antagonist.engine import batch

        family["_run_many"] = batch._run_many
    return family


class _Cached(SimpleNamespace):
    """The cached entry points; the batch loop ``_run_many`` is looked up when first asked for,
    so that a single run does not import the batch engine (a fortieth of ``antagonist run``)."""

    def __getattr__(self, name):
        if name == "_run_many":
            from antagonist.engine.batch import _run_many

            return _run_many
        raise AttributeError(f"no engine function {name!r}")


@functools.cache
def _twins() -> SimpleNamespace:
    family = _family()
    namespaces, twins = [], {}
    for name, dispatcher in family.items():
        fn = dispatcher.py_func
        namespace = dict(fn.__globals__)
        copy = types.FunctionType(fn.__code__, namespace, fn.__name__, fn.__defaults__, fn.__closure__)
        copy.__qualname__, copy.__doc__ = fn.__qualname__, fn.__doc__
        options = {k: v for k, v in dispatcher.targetoptions.items() if k != "nopython"}
        twins[name] = numba.njit(**options)(copy)  # no cache=True: compiled in memory
        namespaces.append(namespace)
    for namespace in namespaces:
        namespace.update(twins)
    return SimpleNamespace(**twins)


def engine_functions(builtin: bool) -> SimpleNamespace:
    """The engines' entry points: the cached ones for the package's drives, else in-memory copies."""
    if builtin:
        return _Cached(**_family(with_batch=False))
    return _twins()
