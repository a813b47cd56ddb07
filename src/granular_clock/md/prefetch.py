"""A software prefetch for the compiled kernels.

``prefetch(arr, i, j)`` asks the processor to bring the cache line holding
``arr[i, j]`` (a 2-D array; ``prefetch_1d(arr, i)``: ``arr[i]``) towards the
core, without waiting for it and without any effect on the program's values (an
out-of-range address is harmless: a prefetch never faults).  Compiled, it is
LLVM's ``llvm.prefetch`` (read, high locality); in plain Python (the kernels'
``py_func``) it does nothing.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic, overload


def prefetch(arr, i, j):
    """Hint that ``arr[i, j]`` will be read soon (no effect in plain Python)."""
    return None


def prefetch_1d(arr, i):
    """Hint that ``arr[i]`` will be read soon (no effect in plain Python)."""
    return None


def _emit_prefetch(context, builder, aryty, ary_value, indices, index_types):
    ary = context.make_array(aryty)(context, builder, ary_value)
    idx = [context.cast(builder, v, t, types.intp) for v, t in zip(indices, index_types,
                                                                 strict=True)]
    ptr = cgutils.get_item_pointer(context, builder, aryty, ary, idx, wraparound=False)
    i8p = ir.IntType(8).as_pointer()
    i32 = ir.IntType(32)
    fnty = ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32])
    fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.prefetch.p0")
    builder.call(fn, [builder.bitcast(ptr, i8p), i32(0), i32(3), i32(1)])
    return context.get_dummy_value()


@intrinsic
def _prefetch_1d(typingctx, arr, i):
    if not (isinstance(arr, types.Array) and arr.ndim == 1 and isinstance(i, types.Integer)):
        return None
    sig = types.none(arr, i)

    def codegen(context, builder, signature, args):
        return _emit_prefetch(context, builder, signature.args[0], args[0], args[1:],
                              signature.args[1:])

    return sig, codegen


@intrinsic
def _prefetch(typingctx, arr, i, j):
    if not (isinstance(arr, types.Array) and arr.ndim == 2):
        return None
    if not (isinstance(i, types.Integer) and isinstance(j, types.Integer)):
        return None
    sig = types.none(arr, i, j)

    def codegen(context, builder, signature, args):
        return _emit_prefetch(context, builder, signature.args[0], args[0], args[1:],
                              signature.args[1:])

    return sig, codegen


@overload(prefetch, inline="always")
def _prefetch_overload(arr, i, j):
    return lambda arr, i, j: _prefetch(arr, i, j)


@overload(prefetch_1d, inline="always")
def _prefetch_1d_overload(arr, i):
    return lambda arr, i: _prefetch_1d(arr, i)
