"""The pieces the lane kernel (:mod:`antagonist.engine.lanes`) is built from.

The lane kernel keeps many variants side by side as struct-of-arrays: one row of
:data:`LANES` floats per quantity (a state, a plant constant, a cell of the load table),
so that a loop over the lanes of a row is a loop over contiguous memory, which LLVM
compiles to SIMD instructions. The physics kernels take arrays and NamedTuples; these
helpers hand them one lane's worth of that memory without copying it:

* :func:`lane_view` and :func:`block_view`: an array over part of another array's memory
  (a lane's column of rows, or a contiguous block), with no reference count (a null
  meminfo, as :func:`numba.carray` makes), so that making one costs a few instructions
  and no atomic update shared between threads. A view is valid while its base array
  lives; the lane kernel makes them from arrays it holds for the whole call.
* :func:`lane_record`: a NamedTuple of numbers (nested NamedTuples allowed) read from
  consecutive rows, one field per row, the way :func:`flat_record` lays it out.
* :func:`inlined`: a copy of a package kernel that LLVM inlines into its caller, its own
  callees likewise, so that a loop over lanes calling it has no calls left and can be
  vectorised. Inlining changes no arithmetic (IEEE semantics, no fastmath, no
  contraction): the copies compute the same numbers, bit for bit, as the originals.
"""

from __future__ import annotations

import types as pytypes
import typing

import numba
from numba.core import cgutils, types
from numba.core.registry import CPUDispatcher
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array

__all__ = ["LANES", "block_view", "flat_record", "inlined", "lane_record", "lane_view", "leaf_count"]

#: Lanes per block: the compile-time width of every row. 32 rows of the workspace of a
#: block (about 100 rows for a closed loop) stay within the 48 kB L1 cache of a core
#: for the whole run of the block, and the loop count is a multiple of every SIMD width.
LANES = 32


def _intp(context, builder, value):
    intp = context.get_value_type(types.intp)
    return value if value.type == intp else builder.sext(value, intp)


@intrinsic
def lane_view(typingctx, base, offset, shape, strides):
    """An array over ``base``'s memory from element ``offset`` with ``shape`` and ``strides``
    (both in elements), layout "A", not reference counted."""
    nd = len(shape)
    ret = types.Array(base.dtype, nd, "A")

    def codegen(context, builder, sig, args):
        src = make_array(sig.args[0])(context, builder, args[0])
        out = make_array(ret)(context, builder)
        itemsize = context.get_abi_sizeof(context.get_data_type(base.dtype))
        intp = context.get_value_type(types.intp)
        dims = [_intp(context, builder, v) for v in cgutils.unpack_tuple(builder, args[2], nd)]
        steps = [
            builder.mul(_intp(context, builder, v), intp(itemsize)) for v in cgutils.unpack_tuple(builder, args[3], nd)
        ]
        data = builder.gep(src.data, [_intp(context, builder, args[1])])
        populate_array(out, data=data, shape=dims, strides=steps, itemsize=intp(itemsize), meminfo=None)
        return out._getvalue()

    return ret(base, offset, shape, strides), codegen


@intrinsic
def block_view(typingctx, base, offset, shape):
    """A C-contiguous array over ``base``'s memory from element ``offset``, not reference counted."""
    nd = len(shape)
    ret = types.Array(base.dtype, nd, "C")

    def codegen(context, builder, sig, args):
        src = make_array(sig.args[0])(context, builder, args[0])
        out = make_array(ret)(context, builder)
        itemsize = context.get_abi_sizeof(context.get_data_type(base.dtype))
        intp = context.get_value_type(types.intp)
        dims = [_intp(context, builder, v) for v in cgutils.unpack_tuple(builder, args[2], nd)]
        steps = [intp(itemsize)]
        for d in reversed(dims[1:]):
            steps.insert(0, builder.mul(steps[0], d))
        data = builder.gep(src.data, [_intp(context, builder, args[1])])
        populate_array(out, data=data, shape=dims, strides=steps, itemsize=intp(itemsize), meminfo=None)
        return out._getvalue()

    return ret(base, offset, shape), codegen


def _leaves(typ):
    """The leaf types of a (nested) NamedTuple type, in field order."""
    if isinstance(typ, types.BaseNamedTuple):
        return [leaf for t in typ.types for leaf in _leaves(t)]
    return [typ]


@intrinsic
def lane_record(typingctx, base, offset, stride, like):
    """A NamedTuple of ``like``'s type whose k-th number is ``base[offset + k * stride]``
    (floats as they are, integers and booleans converted), as :func:`flat_record` lays it out."""
    if not isinstance(like, types.BaseNamedTuple):
        return None
    for leaf in _leaves(like):
        if not isinstance(leaf, types.Float | types.Integer | types.Boolean):
            return None

    def codegen(context, builder, sig, args):
        src = make_array(sig.args[0])(context, builder, args[0])
        first = _intp(context, builder, args[1])
        step = _intp(context, builder, args[2])
        count = [0]

        def build(typ):
            if isinstance(typ, types.BaseNamedTuple):
                return context.make_tuple(builder, typ, [build(t) for t in typ.types])
            index = builder.add(first, builder.mul(step, step.type(count[0])))
            count[0] += 1
            value = builder.load(builder.gep(src.data, [index]))
            return context.cast(builder, value, sig.args[0].dtype, typ)

        return build(like)

    return like(base, offset, stride, like), codegen


def flat_record(record) -> list[float]:
    """The numbers of a (nested) NamedTuple of numbers in field order, as :func:`lane_record` reads them."""
    if isinstance(record, tuple):
        return [x for field in record for x in flat_record(field)]
    return [float(record)]


def leaf_count(record_type) -> int:
    """How many numbers :func:`flat_record` gives for a NamedTuple class (from its annotations)."""
    hints = typing.get_type_hints(record_type)
    return sum(leaf_count(t) if hasattr(t, "_fields") else 1 for t in (hints[f] for f in record_type._fields))


_COPIES: dict = {}


def inlined(kernel):
    """A copy of package kernel ``kernel`` that LLVM always inlines (its package callees too).

    The copy is the same Python function (same code object) with its references to
    other package kernels rebound to their copies, compiled in memory with numba's
    ``forceinline``; callers that are cached carry the inlined code in their own entry.
    """
    if kernel in _COPIES:
        return _COPIES[kernel]
    fn = kernel.py_func
    namespace = dict(fn.__globals__)
    copy = pytypes.FunctionType(fn.__code__, namespace, fn.__name__, fn.__defaults__, fn.__closure__)
    copy.__qualname__, copy.__doc__ = fn.__qualname__, fn.__doc__
    options = {k: v for k, v in kernel.targetoptions.items() if k not in ("nopython", "inline", "cache")}
    twin = numba.njit(forceinline=True, **options)(copy)
    _COPIES[kernel] = twin
    for name in _names(fn.__code__):
        value = namespace.get(name)
        if isinstance(value, CPUDispatcher) and value.py_func.__module__.startswith("antagonist."):
            namespace[name] = inlined(value)
    return twin


def _names(code) -> set:
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, pytypes.CodeType):
            names |= _names(const)
    return names
