"""Arrays without reference counting, for the engines' inner loops.

numba counts references to every array it passes around: each time an array is bound to
a variable of an inlined kernel, copied out of a record or sliced, compiled code calls
``NRT_incref``/``NRT_decref``, an atomic increment and decrement of the array's memory
record. LLVM cannot remove most of these calls inside loops with branches (numba's
reference-count pruning handles straight-line code and simple diamonds). In the
fixed-step engine they were about 40 % of the run time of Fig. 3c (``perf record`` of a
loop of ``run_fixed``: ``NRT_incref`` and ``NRT_decref`` the two hottest symbols).

:func:`borrowed` returns the same array (same data, shape and strides) with no memory
record: numba's reference counting then skips it (``NRT_incref`` returns at once on a
null record); :func:`~antagonist.engine.lane_views.block_view` makes such views of a part
of an array (a block of lanes). The caller must keep the array itself alive while the
borrowed one is in use: a kernel's own arguments are; an array a kernel allocates is
freed after its last use, so a kernel that borrows from its own allocation calls
:func:`alive` on it after the borrowed view's last use.
"""

from __future__ import annotations

from numba.core import cgutils, types
from numba.extending import intrinsic

__all__ = ["alive", "borrowed"]


def _strip(context, builder, typ, value):
    """``value`` of numba type ``typ`` with the memory record of every array in it set to null."""
    if isinstance(typ, types.Array):
        source = context.make_array(typ)(context, builder, value=value)
        view = context.make_array(typ)(context, builder)
        for name in ("nitems", "itemsize", "data", "shape", "strides"):
            setattr(view, name, getattr(source, name))
        view.meminfo = cgutils.get_null_value(view.meminfo.type)
        view.parent = cgutils.get_null_value(view.parent.type)
        return view._getvalue()
    if isinstance(typ, types.BaseTuple):  # tuples and NamedTuples (records of arrays), field by field
        for i, field in enumerate(typ):
            if _holds_arrays(field):
                value = builder.insert_value(value, _strip(context, builder, field, builder.extract_value(value, i)), i)
    return value


def _holds_arrays(typ) -> bool:
    if isinstance(typ, types.Array):
        return True
    return isinstance(typ, types.BaseTuple) and any(_holds_arrays(field) for field in typ)


@intrinsic
def borrowed(typingctx, value):
    """``value`` (an array, or a tuple or NamedTuple holding arrays) with every array borrowed:
    same data, shape and strides, no memory record (compiled code only; see the module docstring)."""
    if not _holds_arrays(value):
        return None

    def codegen(context, builder, signature, args):
        return _strip(context, builder, value, args[0])

    return value(value), codegen


@intrinsic
def alive(typingctx, array):
    """A use of ``array`` (or a tuple of arrays) that does nothing: numba keeps it, and what is
    borrowed from it, until here."""
    if not _holds_arrays(array):
        return None

    def codegen(context, builder, signature, args):
        return context.get_dummy_value()

    return types.none(array), codegen
