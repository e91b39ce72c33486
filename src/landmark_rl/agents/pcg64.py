"""numpy's PCG64 inlined in the compiled kernels: the same stream as ``Generator.random()``.

numba runs ``np.random.Generator.random()`` through the bit generator's C function pointer
(``next_double``), an indirect call of ≈7 ns per draw that LLVM cannot inline. The kernels draw
only through ``rng.random()`` (:mod:`landmark_rl.agents.kernels`), so they can run instead on a
:class:`PCG64State` (a numba structref with a ``random()`` method): the PCG64 state taken out of
the Generator at kernel entry (:func:`take_state`) and written back at exit
(:func:`give_back`), so that the draws are numpy's very draws and the caller's Generator goes
on exactly as if the kernel had used it.

numpy's PCG64 (``pcg64.h``, ``pcg_setseq_128_xsl_rr_64``): a 128-bit LCG
``state = state · M + inc (mod 2^128)``, stepped *before* each output; output XSL-RR:
``rotr64(hi ^ lo, state >> 122)``; ``next_double = (next_uint64 >> 11) · 2^-53``. Here the
128-bit state is two uint64 fields and the step one i128 multiply-add emitted as LLVM IR
(:func:`pcg_step`). ``random()`` never reads or writes numpy's buffered uint32
(``has_uint32``/``uinteger``, used only by 32-bit draws), which :func:`give_back` leaves as it
was.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.experimental import structref
from numba.extending import intrinsic, overload_method

#: PCG64's 128-bit multiplier (PCG_DEFAULT_MULTIPLIER_128).
MULTIPLIER = (2549297995355413924 << 64) + 4865540595714422341
_MASK64 = (1 << 64) - 1


@structref.register
class PCG64StateType(types.StructRef):
    """numba type of :class:`PCG64State`."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class PCG64State(structref.StructRefProxy):
    """A PCG64 state (high and low words of the state and of the increment) for compiled code."""


structref.define_proxy(PCG64State, PCG64StateType, ["hi", "lo", "inc_hi", "inc_lo"])


@intrinsic
def pcg_step(typingctx, hi, lo, inc_hi, inc_lo):  # pragma: no cover - compiled
    """(hi, lo) of ``state · MULTIPLIER + inc mod 2^128``, as one i128 multiply-add."""
    u64 = types.uint64
    sig = types.UniTuple(u64, 2)(u64, u64, u64, u64)

    def codegen(context, builder, signature, args):
        i128 = ir.IntType(128)
        i64 = ir.IntType(64)
        shift = ir.Constant(i128, 64)
        h, lo_, ih, il = (builder.zext(a, i128) for a in args)
        state = builder.or_(builder.shl(h, shift), lo_)
        inc = builder.or_(builder.shl(ih, shift), il)
        new = builder.add(builder.mul(state, ir.Constant(i128, MULTIPLIER)), inc)
        words = [builder.trunc(builder.lshr(new, shift), i64), builder.trunc(new, i64)]
        return context.make_tuple(builder, signature.return_type, words)

    return sig, codegen


@overload_method(PCG64StateType, "random", inline="always")
def _random(st):  # pragma: no cover - compiled
    """``Generator.random()`` of numpy's PCG64: one step, XSL-RR output, 53 bits."""

    def impl(st):
        hi, lo = pcg_step(st.hi, st.lo, st.inc_hi, st.inc_lo)
        st.hi = hi
        st.lo = lo
        rot = hi >> np.uint64(58)
        x = hi ^ lo
        out = (x >> rot) | (x << ((np.uint64(64) - rot) & np.uint64(63)))
        return np.float64(out >> np.uint64(11)) * (1.0 / 9007199254740992.0)

    return impl


def take_state(rng: np.random.Generator) -> PCG64State | None:
    """The PCG64 state of ``rng`` for the kernels, or None when its bit generator is not PCG64."""
    if type(rng.bit_generator) is not np.random.PCG64:
        return None
    state = rng.bit_generator.state["state"]
    s, inc = int(state["state"]), int(state["inc"])
    return PCG64State(
        np.uint64(s >> 64), np.uint64(s & _MASK64), np.uint64(inc >> 64), np.uint64(inc & _MASK64)
    )


@njit(cache=True)
def state_words(st):  # pragma: no cover - compiled
    """(hi, lo) of the state of ``st``."""
    return st.hi, st.lo


def give_back(rng: np.random.Generator, st: PCG64State) -> None:
    """Write the state the kernel advanced back into ``rng`` (the buffered uint32 untouched)."""
    hi, lo = state_words(st)
    full = rng.bit_generator.state
    full["state"]["state"] = (int(hi) << 64) | int(lo)
    rng.bit_generator.state = full
