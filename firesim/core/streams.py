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
    """The state addresses, `next_double` and `next_uint32` of a tuple of generators."""

    def __init__(self, generators: tuple[np.random.Generator, ...]) -> None:
        interfaces = [g.bit_generator.ctypes for g in generators]
        self.states = np.array([i.state_address for i in interfaces], dtype=np.intp)
        self.next_double = np.array([ctypes.cast(i.next_double, ctypes.c_void_p).value for i in interfaces],
                                    dtype=np.intp)
        self.next_uint32 = np.array([ctypes.cast(i.next_uint32, ctypes.c_void_p).value for i in interfaces],
                                    dtype=np.intp)


# The addresses of these generators, kept for the last few tuples asked (a batch's streams stay
# the same tuple from tick to tick).
streams: Recent[tuple[np.random.Generator, ...], Streams] = Recent(Streams, 8)


def uniform_into(generators: tuple[np.random.Generator, ...], starts: np.ndarray, out: np.ndarray) -> None:
    """out[starts[e]:starts[e+1]] = generators[e].random(that many), for every e."""
    known = streams(generators)
    _fill(known.next_double, known.states, starts, out)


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
    generator.random(out=out)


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
    """out[start:stop] = the generator's next uniforms (`Generator.random`)."""
    for i in range(start, stop):
        out[i] = call_next_double(function, state)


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


@njit(cache=True, nogil=True)
def _poisson(functions, states, limit):  # pragma: no cover - compiled
    counts = np.zeros(states.size, dtype=np.int64)
    for e in range(states.size):
        counts[e] = poisson_one(functions[e], states[e], limit)
    return counts
