"""Scratch arrays on the stack of a numba-compiled function (no heap allocation).

The kneed walker's kernels (:mod:`pipeline.dynamics.kneed_eom`) need a dozen small
scratch arrays at every right-hand-side evaluation. Inside a compiled function they are
written as views of a stack buffer::

    A = carray(stack_f8(100), (10, 10))      # 100 float64 in this function's frame

``stack_f8(n)`` / ``stack_i8(n)`` (``n`` a literal int) reserve ``n`` float64 / int64 in the
frame of the compiled function that calls them, and ``numba.carray`` views them as an
array; the buffer lives until that function returns, so the view must not be returned
or kept (call them in the function that uses the array, never in a helper). The Python
engine runs the same code with :func:`py_stack_f8`, :func:`py_stack_i8` and
:func:`py_carray` bound in their place (:func:`~pipeline.dynamics.numerics.specialise
.bind_globals`): a fresh numpy array per call.

Why not an explicit workspace (arrays allocated once per integration and passed down):
measured on this code (``benchmarks/bench_maps.py --cells 12 --no-reference`` with CPU
time, best of two runs each, on a shared 2-core machine), a workspace of preallocated
arrays passed as a named tuple halved the map throughput, 10.6 → 5.7 cells/s (one
right-hand side 1.12 → 2.49 µs), with bit-identical results: numba cannot know that the
workspace does not alias the inputs, and passes it through every call.
"""

from __future__ import annotations

import numpy as np
from numba import types as nbt
from numba.core import cgutils
from numba.extending import intrinsic


def _stack_buffer(dtype):
    def typer(typingctx, size):
        if not isinstance(size, nbt.IntegerLiteral):
            return None
        n = size.literal_value

        def codegen(context, builder, sig, args):
            ty = context.get_value_type(dtype)
            return cgutils.alloca_once(builder, ty, size=context.get_constant(nbt.intp, n))

        return nbt.CPointer(dtype)(size), codegen

    return typer


@intrinsic
def stack_f8(typingctx, size):
    """A pointer to ``size`` (a literal int) float64 in the stack frame of the compiled
    function that calls it (view it with ``numba.carray``)."""
    return _stack_buffer(nbt.float64)(typingctx, size)


@intrinsic
def stack_i8(typingctx, size):
    """:func:`stack_f8` for int64."""
    return _stack_buffer(nbt.int64)(typingctx, size)


def py_stack_f8(size: int):
    """Python stand-in for :func:`stack_f8`: the dtype, for :func:`py_carray`."""
    return np.float64


def py_stack_i8(size: int):
    """Python stand-in for :func:`stack_i8`: the dtype, for :func:`py_carray`."""
    return np.int64


def py_carray(buffer, shape):
    """Python stand-in for ``numba.carray`` over a :func:`py_stack_f8`/:func:`py_stack_i8`
    buffer: a new uninitialised array."""
    return np.empty(shape, dtype=buffer)
