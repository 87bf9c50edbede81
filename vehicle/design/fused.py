"""Compiled arithmetic that numpy's loops use and numba does not spell: the fused
multiply-add (one rounding) of numpy's complex product on a CPU with FMA, for the design's
kernels that reproduce numpy's results to the bit (:mod:`vehicle.design.responses`,
:mod:`vehicle.design.polys`)."""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

__all__ = ["fma"]


@intrinsic
def fma(typingctx, a, b, c):
    """``a·b + c`` rounded once (LLVM's ``fma``); callable from compiled code only."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        d = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [d], ir.FunctionType(d, [d, d, d]))
        return builder.call(fn, args)

    return sig, codegen
