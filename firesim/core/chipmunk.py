"""Pymunk's spaces stepped from compiled code: every episode's bodies moved in one call a substep.

Stepping many small spaces from Python is bound by the calls into pymunk (a few microseconds
each, several per space), not by Chipmunk's work. Compiled code reaches Chipmunk directly
instead: it writes each body's velocity into the body, calls `cpSpaceStep` through its
address, and reads each position back; the physics is still pymunk's own Chipmunk, step for
step, so an episode moves exactly as through pymunk's API.

A body's velocity and position are read and written at their offsets in Chipmunk's `cpBody`
(pymunk keeps the struct opaque). `LAYOUT` checks those offsets on a live body when this
module loads, and is None where they do not hold (another Chipmunk build): the environment
then steps the spaces through pymunk's API.

Writing `cpBody.v` directly skips `cpBodySetVelocity`'s `cpBodyActivate`, which only wakes
sleeping bodies and resets idle timers: the spaces here never sleep (`sleep_time_threshold`
is pymunk's default, infinity), checked when a space is taken on.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
import pymunk
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic


class Layout(NamedTuple):
    """Byte offsets in `cpBody` and the address of `cpSpaceStep`."""

    position: int
    velocity: int
    space_step: int


def address(cdata) -> int:
    """A cffi pointer as an integer."""
    from pymunk._chipmunk_cffi import ffi

    return int(ffi.cast("uintptr_t", cdata))


def _probe() -> Layout | None:
    """The offsets of p and v in cpBody, found on a live body and confirmed by a step; None if
    this Chipmunk build lays its bodies out otherwise."""
    try:
        from pymunk._chipmunk_cffi import ffi, lib
    except ImportError:
        return None
    space = pymunk.Space()
    body = pymunk.Body(1.0, 1.0)
    body.position, body.velocity = (1.25, -3.5), (7.75, 9.125)
    space.add(body, pymunk.Circle(body, 0.5))
    raw = np.frombuffer(ffi.buffer(ffi.cast("char *", body._body), 256), dtype=np.float64)
    position = [8 * i for i in range(raw.size - 1) if raw[i] == 1.25 and raw[i + 1] == -3.5]
    velocity = [8 * i for i in range(raw.size - 1) if raw[i] == 7.75 and raw[i + 1] == 9.125]
    if not position or not velocity:
        return None
    layout = Layout(position[0], velocity[0], address(ffi.addressof(lib, "cpSpaceStep")))
    _store(address(body._body) + layout.velocity, 2.0, -1.0)
    _space_step(layout.space_step, address(space._space), 0.5)
    if tuple(body.position) != (2.25, -4.0) or tuple(body.velocity) != (2.0, -1.0):
        return None
    return layout


@intrinsic
def _load(typingctx, where):
    """The float64 at an address."""
    def codegen(context, builder, signature, args):
        pointer = builder.inttoptr(args[0], ir.DoubleType().as_pointer())
        return builder.load(pointer)
    return types.float64(types.intp), codegen


@intrinsic
def _write(typingctx, where, value):
    """Store a float64 at an address."""
    def codegen(context, builder, signature, args):
        pointer = builder.inttoptr(args[0], ir.DoubleType().as_pointer())
        builder.store(args[1], pointer)
        return context.get_dummy_value()
    return types.void(types.intp, types.float64), codegen


@intrinsic
def _call_step(typingctx, function, space, dt):
    """cpSpaceStep(space, dt), called through its address."""
    def codegen(context, builder, signature, args):
        kind = ir.FunctionType(ir.VoidType(), [ir.IntType(8).as_pointer(), ir.DoubleType()])
        callee = builder.inttoptr(args[0], kind.as_pointer())
        builder.call(callee, [builder.inttoptr(args[1], ir.IntType(8).as_pointer()), args[2]])
        return context.get_dummy_value()
    return types.void(types.intp, types.intp, types.float64), codegen


@njit(cache=True, nogil=True)
def _store(where, x, y):  # pragma: no cover - compiled
    _write(where, x)
    _write(where + 8, y)


@njit(cache=True, nogil=True)
def _space_step(function, space, dt):  # pragma: no cover - compiled
    _call_step(function, space, dt)


@njit(cache=True, nogil=True)
def step_spaces(episodes, spaces, bodies, velocities, positions, dt, position_at, velocity_at,
                space_step):  # pragma: no cover - compiled
    """For each episode listed: set its bodies' velocities ((E, A, 2)), step its space by dt,
    and read its bodies' positions into `positions` (E, A, 2). spaces (E,) and bodies (E, A)
    are addresses."""
    for e in episodes:
        for a in range(bodies.shape[1]):
            _store(bodies[e, a] + velocity_at, velocities[e, a, 0], velocities[e, a, 1])
        _call_step(space_step, spaces[e], dt)
        for a in range(bodies.shape[1]):
            positions[e, a, 0] = _load(bodies[e, a] + position_at)
            positions[e, a, 1] = _load(bodies[e, a] + position_at + 8)


def sleepless(space: pymunk.Space) -> bool:
    return math.isinf(space.sleep_time_threshold)


LAYOUT: Layout | None = _probe()
