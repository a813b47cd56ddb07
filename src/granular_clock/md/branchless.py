"""Choices compiled without jumps, for the kernels whose tests depend on random
signs (in a gas a velocity points either way): a mispredicted jump costs more than
computing both sides.

LLVM turns plain ``a if c else b`` into jumps whenever it sees fit, and splits a
jump on ``p & q`` into one jump per test. [`select`][granular_clock.md.branchless.select] is one
LLVM ``select`` marked unpredictable (kept as a conditional move or a masked move), and
[`opaque`][granular_clock.md.branchless.opaque] an integer the optimiser cannot see through (an
empty inline ``asm``), so that a jump on it stays a single jump on the combined test. Both are plain
Python functions too, for the kernels' ``py_func`` (tests).
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.extending import intrinsic, overload


def select(cond, a, b):
    """``a if cond else b``, both computed; compiled as a branch-free select."""
    return a if cond else b


def opaque(k):
    """``k`` (an integer); compiled so that the optimiser does not look inside."""
    return k


@intrinsic
def _select(typingctx, cond, a, b):
    if not isinstance(cond, types.Boolean):
        return None
    ty = typingctx.unify_types(a, b)
    if ty is None:
        return None
    sig = ty(cond, a, b)

    def codegen(context, builder, signature, args):
        c, x, y = args
        x = context.cast(builder, x, a, ty)
        y = context.cast(builder, y, b, ty)
        res = builder.select(c, x, y)
        res.set_metadata("unpredictable", builder.module.add_metadata([]))
        return res

    return sig, codegen


@intrinsic
def _opaque(typingctx, k):
    if not isinstance(k, types.Integer):
        return None
    sig = types.int64(k)

    def codegen(context, builder, signature, args):
        x = context.cast(builder, args[0], k, types.int64)
        fnty = ir.FunctionType(ir.IntType(64), [ir.IntType(64)])
        return builder.asm(fnty, "", "=r,0", [x], False)

    return sig, codegen


@overload(select, inline="always")
def _select_overload(cond, a, b):
    return lambda cond, a, b: _select(cond, a, b)


@overload(opaque, inline="always")
def _opaque_overload(k):
    return lambda k: _opaque(k)
