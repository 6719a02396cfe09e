"""Responders as pymunk bodies: dynamic circles under velocity control among static buildings.

Each episode has its own pymunk Space, so an episode run in a batch is the same, bit for bit,
as the episode run alone (a shared space would order contacts, and round coordinates,
differently). Stepping many small spaces is then bound by the calls into pymunk, so the
velocities and positions of all bodies pass through pymunk's batch arrays in one call each
(and the environment does not step a space whose bodies all stand still).
"""

from __future__ import annotations

import atexit
import weakref

import numpy as np
import pymunk
from pymunk import batch

from firesim.core import chipmunk
from firesim.core.recent import Recent
from firesim.world.town import World

_AGENT, _WALL = 1, 2


def static_pieces(world: World) -> list[np.ndarray]:
    """The convex pieces of every footprint, as pymunk polygons take them (computed once per world)."""
    from firesim.world import geometry

    return geometry.convex_pieces_of([building.footprint for building in world.buildings])


class ResponderPhysics:
    def __init__(self, world: World, starts: np.ndarray, radius: float, pieces: list[np.ndarray] | None = None) -> None:
        self.space = pymunk.Space()
        self.space.iterations = 10
        static = self.space.static_body
        walls = []
        for piece in static_pieces(world) if pieces is None else pieces:
            shape = pymunk.Poly(static, piece.tolist())
            shape.collision_type = _WALL
            shape.friction = 0.0
            walls.append(shape)
        w, h = world.size
        corners = [(0, 0), (w, 0), (w, h), (0, h)]
        for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
            wall = pymunk.Segment(static, a, b, 0.5)
            wall.friction = 0.0
            walls.append(wall)
        self.space.add(*walls)  # in this order, as one by one
        self.bodies: list[pymunk.Body] = []
        for start in starts:
            body = pymunk.Body(1.0, pymunk.moment_for_circle(1.0, 0, radius))
            body.position = (float(start[0]), float(start[1]))
            shape = pymunk.Circle(body, radius)
            shape.friction = 0.0
            shape.collision_type = _AGENT
            self.space.add(body, shape)
            self.bodies.append(body)
        self._channel: _BatchChannel | None = None  # made when first stepped through pymunk
        self.addresses = _addresses(self.space, self.bodies)
        _alive.add(self)

    def positions(self) -> np.ndarray:
        if self._channel is None:
            return np.array([tuple(body.position) for body in self.bodies], dtype=float).reshape(-1, 2)
        return self._channel.positions().copy()

    def place(self, positions: np.ndarray) -> None:
        """Put the bodies at these positions, at rest (a space reused for another future)."""
        for body, (x, y) in zip(self.bodies, positions, strict=True):
            body.position = (float(x), float(y))
            body.velocity = (0.0, 0.0)

    def __deepcopy__(self, memo: dict) -> ResponderPhysics:
        """A copy with its own pymunk space (pymunk copies spaces whole, bodies in order)."""
        clone = object.__new__(ResponderPhysics)
        clone.space = self.space.copy()
        clone.bodies = list(clone.space.bodies)
        clone._channel = None
        clone.addresses = _addresses(clone.space, clone.bodies)
        _alive.add(clone)
        return clone

    def detach(self) -> None:
        """Take every shape and body out of the space, its own static body too (which pymunk
        adds to the space without listing it), at exit: see `_before_teardown`."""
        from pymunk._chipmunk_cffi import lib

        space = self.space
        space.remove(*space.shapes, *space.bodies)
        if lib.cpSpaceContainsBody(space._space, space.static_body._body):
            lib.cpSpaceRemoveBody(space._space, space.static_body._body)

    def step(self, velocities: np.ndarray, dt: float) -> np.ndarray:
        """Set every body's velocity, advance dt, and return the (n, 2) positions (a view, valid
        until the next step)."""
        if self._channel is None:
            self._channel = _BatchChannel(self.space, self.bodies)
        self._channel.step(velocities, dt)
        return self._channel.positions()


class _BatchChannel:
    """Velocities in, positions out, for all of one space's bodies, one pymunk call each way.

    Uses pymunk's batch iterators directly on arrays that pymunk owns (views, no copies), and
    checks once that they walk the bodies in our order; otherwise it sets and reads the
    bodies one by one.
    """

    def __init__(self, space: pymunk.Space, bodies: list[pymunk.Body]) -> None:
        self.space, self.bodies = space, bodies
        n = 2 * len(bodies)
        try:
            from pymunk._chipmunk_cffi import ffi, lib

            ids = batch.Buffer()
            batch.get_space_bodies(space, batch.BodyFields.BODY_ID, ids)
            order = list(memoryview(ids.int_buf()).cast("P"))[: len(bodies)]
            if order != [b.id for b in bodies]:
                raise LookupError("pymunk walks the bodies in another order")
            self._lib, self._pointer = lib, space._space
            self._each = lib.cpSpaceEachBody
            self._get = ffi.addressof(lib, "pmSpaceBodyGetIteratorFuncBatched")
            self._set = ffi.addressof(lib, "pmSpaceBodySetIteratorFuncBatched")
            # Capacity beyond what is pushed, so pymunk never reallocates under our views.
            self._position_data, self._position_array, self._position_view = _batched(
                ffi, lib, batch.BodyFields.POSITION, n + 16)
            self._velocity_data, self._velocity_array, self._velocity_view = _batched(
                ffi, lib, batch.BodyFields.VELOCITY, n + 16)
            self._velocity_array.num = n
            self._fast = True
            self._read()
            if not np.array_equal(self._position_view[:n], [c for b in bodies for c in b.position]):
                raise LookupError("pymunk's batch layout is not (x, y) per body")
        except (ImportError, AttributeError, LookupError):
            self._fast = False
        self._positions = np.zeros((len(bodies), 2))

    def _read(self) -> None:
        self._position_array.num = 0
        self._each(self._pointer, self._get, self._position_data)

    def positions(self) -> np.ndarray:
        if self._fast:
            self._read()
            return self._position_view[: 2 * len(self.bodies)].reshape(-1, 2)
        self._positions[:] = [tuple(b.position) for b in self.bodies]
        return self._positions

    def step(self, velocities: np.ndarray, dt: float) -> None:
        if self._fast:
            self._velocity_view[: 2 * len(self.bodies)] = velocities.ravel()
            self._velocity_array.num = 0
            self._each(self._pointer, self._set, self._velocity_data)
            self._velocity_array.num = 2 * len(self.bodies)
            self._lib.cpSpaceStep(self._pointer, dt)
        else:
            for body, (vx, vy) in zip(self.bodies, velocities.tolist(), strict=True):
                body.velocity = (vx, vy)
            self.space.step(dt)


def _addresses(space: pymunk.Space, bodies: list[pymunk.Body]) -> tuple[int, list[int]] | None:
    """The space's and its bodies' addresses, for stepping from compiled code (`chipmunk`), or
    None where that is not possible."""
    if chipmunk.LAYOUT is None or not chipmunk.sleepless(space):
        return None
    return chipmunk.address(space._space), [chipmunk.address(body._body) for body in bodies]


class Handles:
    """Where a batch's spaces and bodies live, for `chipmunk.step_spaces` (None: step through pymunk)."""

    def __init__(self, bodies: tuple[ResponderPhysics, ...]) -> None:
        found = [b.addresses for b in bodies]
        if any(f is None for f in found):
            self.spaces = self.bodies = None
        else:
            self.spaces = np.array([f[0] for f in found], dtype=np.intp)
            self.bodies = np.array([f[1] for f in found], dtype=np.intp).reshape(len(bodies), -1)


# The addresses of a batch's spaces, kept for the last few batches asked (a state's bodies stay
# the same tuple from tick to tick).
handles: Recent[tuple[ResponderPhysics, ...], Handles] = Recent(Handles, 4)

_alive: weakref.WeakSet[ResponderPhysics] = weakref.WeakSet()


@atexit.register
def _before_teardown() -> None:
    """Empty the spaces still alive when the program ends. pymunk frees a space by listing its
    shapes and bodies through Python callbacks; a space still held by a module (here `handles`,
    or a script's globals) is freed after the interpreter has restored its builtins, when those
    callbacks no longer run, and the shapes then free themselves from a freed space: a segfault
    at exit. Emptied first, a space has nothing to list."""
    handles.clear()
    for physics in list(_alive):
        physics.detach()


def _batched(ffi, lib, fields: batch.BodyFields, capacity: int):
    data = ffi.new("pmBatchedData *")
    data.fields = fields.value
    array = ffi.gc(lib.pmFloatArrayNew(capacity), lib.pmFloatArrayFree)
    data.floatArray = array
    data.intArray = ints = ffi.gc(lib.pmIntArrayNew(0), lib.pmIntArrayFree)
    data = ffi.gc(data, lambda _d, keep=(array, ints): None)  # the struct keeps its arrays alive
    view = np.frombuffer(ffi.buffer(array.arr, ffi.sizeof("cpFloat") * array.max), dtype=np.float64)
    return data, array, view
