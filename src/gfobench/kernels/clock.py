"""A wall clock inside nopython code: clock_gettime(CLOCK_MONOTONIC) as a numba intrinsic.

numba has no ``time.perf_counter`` in nopython mode.  On Linux ``perf_counter`` reads
CLOCK_MONOTONIC, so ``monotonic()`` here is on the same scale: a kernel gets the absolute
deadline ``t_end`` (perf_counter seconds, inf for none) and polls it each iteration (~25 ns).
The call is emitted as an external symbol, so kernels using it stay cacheable (a ctypes
function pointer would be a dynamic global, which numba refuses to cache).  The alternative,
a kernel that runs a bounded number of iterations per call with Python polling between the
chunks, would have to carry the algorithms' state (tau, the Polyak target) across calls and
pay a dispatch per chunk.  Linux only (``SUPPORTED``); ``check()`` compares the clocks.
"""

from __future__ import annotations

import sys
import time

from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

CLOCK_MONOTONIC = 1  # Linux
SUPPORTED = sys.platform.startswith("linux")


@intrinsic
def _clock_gettime(typingctx):
    """Seconds of CLOCK_MONOTONIC as a float64 (struct timespec of two int64 on LP64)."""

    def codegen(context, builder, signature, args):
        i32, i64, f64 = ir.IntType(32), ir.IntType(64), ir.DoubleType()
        timespec = ir.LiteralStructType([i64, i64])
        fnty = ir.FunctionType(i32, [i32, timespec.as_pointer()])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "clock_gettime")
        ts = cgutils.alloca_once(builder, timespec)
        builder.call(fn, [ir.Constant(i32, CLOCK_MONOTONIC), ts])
        zero = ir.Constant(i32, 0)
        sec = builder.load(builder.gep(ts, [zero, zero]))
        nsec = builder.load(builder.gep(ts, [zero, ir.Constant(i32, 1)]))
        return builder.fadd(builder.sitofp(sec, f64),
                            builder.fmul(builder.sitofp(nsec, f64), ir.Constant(f64, 1e-9)))

    return types.float64(), codegen


@njit(cache=True)
def monotonic() -> float:
    """time.perf_counter() (Linux), callable from nopython code."""
    # numba supplies the typing context of an intrinsic
    return _clock_gettime()  # type: ignore[call-arg]


def check() -> float:
    """|monotonic() - perf_counter()| now: ~1 us where the two clocks agree."""
    a = monotonic()
    b = time.perf_counter()
    return abs(b - a)
