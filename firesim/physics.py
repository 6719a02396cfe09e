"""Responders as pymunk bodies: dynamic circles under velocity control among static buildings."""

from __future__ import annotations

import numpy as np
import pymunk
from pymunk import batch

from firesim import geometry
from firesim.world import World

_AGENT, _WALL = 1, 2


class ResponderPhysics:
    def __init__(self, world: World, starts: np.ndarray, radius: float) -> None:
        self.space = pymunk.Space()
        self.space.iterations = 10
        static = self.space.static_body
        for building in world.buildings:
            for piece in geometry.convex_pieces(building.footprint):
                shape = pymunk.Poly(static, [tuple(p) for p in piece])
                shape.collision_type = _WALL
                shape.friction = 0.0
                self.space.add(shape)
        w, h = world.size
        corners = [(0, 0), (w, 0), (w, h), (0, h)]
        for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
            wall = pymunk.Segment(static, a, b, 0.5)
            wall.friction = 0.0
            self.space.add(wall)
        self.bodies: list[pymunk.Body] = []
        for start in starts:
            body = pymunk.Body(1.0, pymunk.moment_for_circle(1.0, 0, radius))
            body.position = (float(start[0]), float(start[1]))
            shape = pymunk.Circle(body, radius)
            shape.friction = 0.0
            shape.collision_type = _AGENT
            self.space.add(body, shape)
            self.bodies.append(body)
        # pymunk's batch API sets and reads every body in one call; it walks the bodies in the
        # space's own order, which must be ours (checked once, else we fall back to one by one).
        ids = batch.Buffer()
        batch.get_space_bodies(self.space, batch.BodyFields.BODY_ID, ids)
        order = list(memoryview(ids.int_buf()).cast("P"))[: len(self.bodies)]
        self._batched = order == [b.id for b in self.bodies]
        self._velocity = np.zeros((len(self.bodies), 2))
        self._velocity_buffer = batch.Buffer()
        self._velocity_buffer.set_float_buf(self._velocity)
        self._position_buffer = batch.Buffer()

    def positions(self) -> np.ndarray:
        if self._batched:
            self._position_buffer.clear()
            batch.get_space_bodies(self.space, batch.BodyFields.POSITION, self._position_buffer)
            flat = np.frombuffer(self._position_buffer.float_buf(), dtype=np.float64)
            return flat[: 2 * len(self.bodies)].reshape(-1, 2).copy()
        return np.array([tuple(b.position) for b in self.bodies], dtype=np.float64).reshape(-1, 2)

    def step(self, velocities: np.ndarray, dt: float) -> None:
        if self._batched:
            self._velocity[:] = velocities
            batch.set_space_bodies(self.space, batch.BodyFields.VELOCITY, self._velocity_buffer)
        else:
            for body, (vx, vy) in zip(self.bodies, velocities.tolist(), strict=True):
                body.velocity = (vx, vy)
        self.space.step(dt)
