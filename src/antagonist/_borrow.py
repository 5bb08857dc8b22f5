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
null record). The caller must keep the array itself alive while the borrowed one is in
use: a kernel's own arguments are; an array a kernel allocates is freed after its last use,
so a kernel that borrows from its own allocation calls :func:`alive` on it after the
borrowed view's last use.
"""

from __future__ import annotations

from numba.core import cgutils, types
from numba.extending import intrinsic

__all__ = ["alive", "borrowed"]


@intrinsic
def borrowed(typingctx, array):
    """``array`` as a view without a memory record (compiled code only; see the module docstring)."""
    if not isinstance(array, types.Array):
        return None

    def codegen(context, builder, signature, args):
        source = context.make_array(array)(context, builder, value=args[0])
        view = context.make_array(array)(context, builder)
        for name in ("nitems", "itemsize", "data", "shape", "strides"):
            setattr(view, name, getattr(source, name))
        view.meminfo = cgutils.get_null_value(view.meminfo.type)
        view.parent = cgutils.get_null_value(view.parent.type)
        return view._getvalue()

    return array(array), codegen


@intrinsic
def alive(typingctx, array):
    """A use of ``array`` that does nothing: numba keeps it (and what is borrowed from it) until here."""
    if not isinstance(array, types.Array):
        return None

    def codegen(context, builder, signature, args):
        return context.get_dummy_value()

    return types.none(array), codegen
