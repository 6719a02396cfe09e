"""Many episodes' random draws in one compiled call: each episode's own numpy Generator, drawn
through its bit generator's `next_double` and `next_uint32` (numpy's ctypes interface), the
functions numpy's own `Generator.random`, `Generator.poisson` and `Generator.integers` call,
number for number.

A tick draws from every episode's fire stream (a number per cell) and aftershock stream (a
Poisson count, then each strike's building and cell): a call each into numpy per episode cost
more than the draws once a batch holds hundreds of futures (the rollout planner's). `Streams`
reads each generator's state address and functions once; the compiled loops then call them
directly. The generators stay the episode's: what is drawn here is drawn from them, as
through their methods.
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Sequence

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from firesim.core import threads
from firesim.core.recent import Recent


class Streams:
    """The state addresses, `next_double` and `next_uint32` of a tuple of generators, and what
    `uniform_one` takes as each one's function: 0 for a PCG64 (drawn inline, `pcg64_fill`)."""

    def __init__(self, generators: tuple[np.random.Generator, ...]) -> None:
        interfaces = [g.bit_generator.ctypes for g in generators]
        self.states = np.array([i.state_address for i in interfaces], dtype=np.intp)
        self.next_double = np.array([ctypes.cast(i.next_double, ctypes.c_void_p).value for i in interfaces],
                                    dtype=np.intp)
        self.next_uint32 = np.array([ctypes.cast(i.next_uint32, ctypes.c_void_p).value for i in interfaces],
                                    dtype=np.intp)
        inline = np.array([INLINE_PCG64 and type(g.bit_generator) is np.random.PCG64 for g in generators], dtype=bool)
        self.uniform = np.where(inline, 0, self.next_double).astype(np.intp)


# The addresses of these generators, kept for the last few tuples asked (a batch's streams stay
# the same tuple from tick to tick).
streams: Recent[tuple[np.random.Generator, ...], Streams] = Recent(Streams, 8)


def uniform_into(generators: tuple[np.random.Generator, ...], starts: np.ndarray, out: np.ndarray) -> None:
    """out[starts[e]:starts[e+1]] = generators[e].random(that many), for every e."""
    known = streams(generators)
    _fill(known.uniform, known.states, starts, out)


_SPLIT_FROM = 2**16  # numbers from which drawing them on the cores pays for the threads


def uniform_on_cores(generator: np.random.Generator, out: np.ndarray) -> None:
    """generator.random(out=out), number for number, drawn on the cores: each core fills a
    stretch of `out` from a PCG64 jumped ahead to it (`advance`: a double takes one step of the
    stream), and the generator is left where drawing them all would leave it. numpy releases
    the GIL while it fills an array."""
    flat = out.reshape(-1)
    bits = generator.bit_generator
    if not isinstance(bits, np.random.PCG64) or threads.THREADS == 1 or flat.size < _SPLIT_FROM:
        generator.random(out=flat)
        return
    bounds = np.linspace(0, flat.size, threads.THREADS + 1).astype(np.int64)
    jobs = [(generator, flat[bounds[0]:bounds[1]])]
    for k in range(1, threads.THREADS):
        ahead = np.random.PCG64()
        ahead.state = bits.state
        ahead.advance(int(bounds[k]))
        jobs.append((np.random.Generator(ahead), flat[bounds[k]:bounds[k + 1]]))
    threads.run_all(_fill_from, jobs)
    bits.advance(int(flat.size - bounds[1]))


def _fill_from(generator: np.random.Generator, out: np.ndarray) -> None:
    known = Streams((generator,))
    uniform_one(known.uniform[0], known.states[0], out, 0, out.size)


def poisson_counts(generators: Sequence[np.random.Generator], lam: float) -> np.ndarray:
    """generators[e].poisson(lam) for every e (numpy's algorithm for lam < 10: multiply
    uniforms until the product falls to exp(-lam); beyond, numpy's own method is called)."""
    if not compiled_poisson(lam):
        return np.array([g.poisson(lam) for g in generators], dtype=np.int64)
    known = streams(tuple(generators))
    return _poisson(known.next_double, known.states, math.exp(-lam))


@intrinsic
def call_next_double(typingctx, function, state):
    """next_double(state), called through its address."""
    def codegen(context, builder, signature, args):
        kind = ir.FunctionType(ir.DoubleType(), [ir.IntType(8).as_pointer()])
        callee = builder.inttoptr(args[0], kind.as_pointer())
        return builder.call(callee, [builder.inttoptr(args[1], ir.IntType(8).as_pointer())])
    return types.float64(types.intp, types.intp), codegen


@intrinsic
def call_next_uint32(typingctx, function, state):
    """next_uint32(state), called through its address."""
    def codegen(context, builder, signature, args):
        kind = ir.FunctionType(ir.IntType(32), [ir.IntType(8).as_pointer()])
        callee = builder.inttoptr(args[0], kind.as_pointer())
        return builder.call(callee, [builder.inttoptr(args[1], ir.IntType(8).as_pointer())])
    return types.uint32(types.intp, types.intp), codegen


def compiled_poisson(lam: float) -> bool:
    """Whether `poisson_one` draws Poisson(lam) as numpy does (numpy multiplies uniforms below
    10, and returns 0 without drawing at 0)."""
    return 0 < lam < 10


@njit(cache=True, nogil=True)
def uniform_one(function, state, out, start, stop):  # pragma: no cover - compiled
    """out[start:stop] = the generator's next uniforms (`Generator.random`); function 0: a
    PCG64's, drawn inline (`pcg64_fill`)."""
    if function == 0:
        pcg64_fill(state, out, start, stop)
        return
    for i in range(start, stop):
        out[i] = call_next_double(function, state)


# ------------------------------------------------------------------ PCG64 inline
#
# numpy's PCG64 (pcg64.h): a 128-bit LCG, state = state * M + inc, each 64-bit output the
# state's XSL-RR (high ^ low, rotated right by the top six bits), a double its top 53 bits.
# Through its `next_double` a number costs ~3 ns, a call and one step of a chain in which
# every step waits for the last; here four chains run side by side, each jumping four steps
# (state * M^4 + inc * (M^3 + M^2 + M + 1)), the same numbers in the same order. The state is
# read and written where numpy keeps it (`pcg64_state.pcg_state` -> {state, inc}, each a
# little-endian __uint128_t): `_layout_holds` checks that on a live generator when the module
# loads, and where it does not hold every PCG64 is drawn through its `next_double`.

_M_HI, _M_LO = np.uint64(2549297995355413924), np.uint64(4865540595714422341)


@intrinsic
def _load_u64(typingctx, address):
    """The uint64 at an address."""
    def codegen(context, builder, signature, args):
        pointer = builder.inttoptr(args[0], ir.IntType(64).as_pointer())
        return builder.load(pointer, align=8)
    return types.uint64(types.intp), codegen


@intrinsic
def _store_u64(typingctx, address, value):
    """Write a uint64 at an address."""
    def codegen(context, builder, signature, args):
        pointer = builder.inttoptr(args[0], ir.IntType(64).as_pointer())
        builder.store(args[1], pointer, align=8)
        return context.get_dummy_value()
    return types.none(types.intp, types.uint64), codegen


@intrinsic
def _mul_high(typingctx, a, b):
    """The high 64 bits of the 128-bit product of two uint64."""
    def codegen(context, builder, signature, args):
        wide = ir.IntType(128)
        product = builder.mul(builder.zext(args[0], wide), builder.zext(args[1], wide))
        return builder.trunc(builder.lshr(product, ir.Constant(wide, 64)), ir.IntType(64))
    return types.uint64(types.uint64, types.uint64), codegen


@njit(cache=True, nogil=True, inline="always")
def _mul_add128(a_hi, a_lo, m_hi, m_lo, c_hi, c_lo):  # pragma: no cover - compiled
    """(a * m + c) mod 2^128, each number as its high and low 64 bits."""
    lo = a_lo * m_lo
    hi = _mul_high(a_lo, m_lo) + a_lo * m_hi + a_hi * m_lo
    total = lo + c_lo
    return hi + c_hi + np.uint64(total < lo), total


@njit(cache=True, nogil=True, inline="always")
def _double_of(hi, lo):  # pragma: no cover - compiled
    """numpy's double from a PCG64 state: XSL-RR, then the top 53 bits over 2^53."""
    x = hi ^ lo
    rotation = hi >> np.uint64(58)
    bits = (x >> rotation) | (x << ((np.uint64(64) - rotation) & np.uint64(63)))
    return np.float64(bits >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True, nogil=True)
def pcg64_fill(state, out, start, stop):  # pragma: no cover - compiled
    """out[start:stop] = the next uniforms of the PCG64 whose `state_address` is `state`, as its
    `next_double` draws them; its state left where they leave it."""
    rng = np.intp(_load_u64(state))  # pcg64_state.pcg_state: the {state, inc} it steps
    s_lo, s_hi = _load_u64(rng), _load_u64(rng + 8)
    i_lo, i_hi = _load_u64(rng + 16), _load_u64(rng + 24)
    # Four chains at the next four states; each then jumps four steps.
    a_hi, a_lo = _mul_add128(s_hi, s_lo, _M_HI, _M_LO, i_hi, i_lo)
    b_hi, b_lo = _mul_add128(a_hi, a_lo, _M_HI, _M_LO, i_hi, i_lo)
    c_hi, c_lo = _mul_add128(b_hi, b_lo, _M_HI, _M_LO, i_hi, i_lo)
    d_hi, d_lo = _mul_add128(c_hi, c_lo, _M_HI, _M_LO, i_hi, i_lo)
    m2_hi, m2_lo = _mul_add128(_M_HI, _M_LO, _M_HI, _M_LO, np.uint64(0), np.uint64(0))
    m4_hi, m4_lo = _mul_add128(m2_hi, m2_lo, m2_hi, m2_lo, np.uint64(0), np.uint64(0))
    # inc * (M^3 + M^2 + M + 1): what four steps add, found as the state four steps from zero.
    j_hi, j_lo = i_hi, i_lo  # (0 * M + inc), then three steps more
    for _ in range(3):
        j_hi, j_lo = _mul_add128(j_hi, j_lo, _M_HI, _M_LO, i_hi, i_lo)
    i = start
    last_hi, last_lo = s_hi, s_lo
    while i + 4 <= stop:
        out[i], out[i + 1] = _double_of(a_hi, a_lo), _double_of(b_hi, b_lo)
        out[i + 2], out[i + 3] = _double_of(c_hi, c_lo), _double_of(d_hi, d_lo)
        last_hi, last_lo = d_hi, d_lo
        a_hi, a_lo = _mul_add128(a_hi, a_lo, m4_hi, m4_lo, j_hi, j_lo)
        b_hi, b_lo = _mul_add128(b_hi, b_lo, m4_hi, m4_lo, j_hi, j_lo)
        c_hi, c_lo = _mul_add128(c_hi, c_lo, m4_hi, m4_lo, j_hi, j_lo)
        d_hi, d_lo = _mul_add128(d_hi, d_lo, m4_hi, m4_lo, j_hi, j_lo)
        i += 4
    left = stop - i
    if left > 0:
        out[i] = _double_of(a_hi, a_lo)
        last_hi, last_lo = a_hi, a_lo
    if left > 1:
        out[i + 1] = _double_of(b_hi, b_lo)
        last_hi, last_lo = b_hi, b_lo
    if left > 2:
        out[i + 2] = _double_of(c_hi, c_lo)
        last_hi, last_lo = c_hi, c_lo
    _store_u64(rng, last_lo)
    _store_u64(rng + 8, last_hi)


def _layout_holds() -> bool:
    """Whether numpy's PCG64 keeps its state as `pcg64_fill` reads it, and draws as it does:
    tried on live generators, every count of numbers from 0 to 13 and a few hundred."""
    try:
        probe = np.random.PCG64(20261218)
        rng = ctypes.c_void_p.from_address(probe.ctypes.state_address).value
        words = (ctypes.c_uint64 * 4).from_address(rng)
        state, inc = probe.state["state"]["state"], probe.state["state"]["inc"]
        if [words[0], words[1], words[2], words[3]] != [state % 2**64, state >> 64, inc % 2**64, inc >> 64]:
            return False
        for count in [*range(14), 257, 1000]:
            ours, theirs = np.random.PCG64(count), np.random.PCG64(count)
            got = np.empty(count + 2)
            pcg64_fill(ours.ctypes.state_address, got, 1, count + 1)
            if not (np.array_equal(got[1:-1], np.random.Generator(theirs).random(count))
                    and ours.state == theirs.state):
                return False
        return True
    except Exception:  # noqa: BLE001 - any surprise here means: draw through numpy
        return False


@njit(cache=True, nogil=True)
def poisson_one(function, state, limit):  # pragma: no cover - compiled
    """The generator's next Poisson count (numpy's random_poisson_mult); limit = exp(-lam)."""
    count, product = 0, 1.0
    while True:
        product *= call_next_double(function, state)
        if product > limit:
            count += 1
        else:
            return count


BOUNDED_LIMIT = 2**32  # `bounded_one` draws as numpy does for every high up to this


@njit(cache=True, nogil=True)
def bounded_one(function, state, high):  # pragma: no cover - compiled
    """The generator's next `Generator.integers(high)`, 1 <= high <= BOUNDED_LIMIT, from its
    `next_uint32` (`function`): numpy's Lemire rejection for a 32-bit range (its
    random_bounded_uint64_fill, which buffers nothing for 32 bits: an array of them is drawn
    as the same numbers one at a time)."""
    rng = np.uint64(high - 1)
    if rng == np.uint64(0):
        return np.int64(0)
    low32 = np.uint64(0xFFFFFFFF)
    if rng == low32:
        return np.int64(call_next_uint32(function, state))
    excl = rng + np.uint64(1)
    m = np.uint64(call_next_uint32(function, state)) * excl
    left = m & low32
    if left < excl:
        threshold = (low32 - rng) % excl
        while left < threshold:
            m = np.uint64(call_next_uint32(function, state)) * excl
            left = m & low32
    return np.int64(m >> np.uint64(32))


@njit(cache=True, nogil=True)
def _fill(functions, states, starts, out):  # pragma: no cover - compiled
    for e in range(states.size):
        uniform_one(functions[e], states[e], out, starts[e], starts[e + 1])


INLINE_PCG64 = _layout_holds()


@njit(cache=True, nogil=True)
def _poisson(functions, states, limit):  # pragma: no cover - compiled
    counts = np.zeros(states.size, dtype=np.int64)
    for e in range(states.size):
        counts[e] = poisson_one(functions[e], states[e], limit)
    return counts
