"""The world: building footprints in metres (y up), responders' start positions, first fires.

Worlds are generated here (towns of a few blocks of closely spaced buildings with wider
streets between the blocks) or read from files by `firesim.world.files`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

from firesim.world import geometry
from plumbing.inputs import InputError


class WorldError(InputError):
    """A world that cannot be simulated: too large to fit in memory, or with no room for the responders."""


@dataclass(frozen=True)
class Building:
    id: str
    footprint: geometry.Footprint  # metres; a (k, 2) vertex array is taken as a simple polygon

    def __post_init__(self) -> None:
        if not isinstance(self.footprint, (Polygon, MultiPolygon)):
            object.__setattr__(self, "footprint", geometry.polygon(self.footprint))

    @cached_property
    def area(self) -> float:
        return float(self.footprint.area)

    @cached_property
    def centroid(self) -> np.ndarray:
        return np.array(self.footprint.centroid.coords[0])

    @cached_property
    def radius(self) -> float:
        """Metres from the centroid to the farthest vertex."""
        return float(np.sqrt(((geometry.vertices(self.footprint) - self.centroid) ** 2).sum(axis=1)).max())


def measure(buildings: Sequence[Building]) -> None:
    """Every building's area, centroid and radius, for the simple polygons among them measured
    at once (one call into GEOS for all, not one each): the same numbers their own properties
    give, kept as those properties keep them."""
    simple = [b for b in buildings if isinstance(b.footprint, Polygon) and "radius" not in b.__dict__]
    if not simple:
        return
    footprints = np.array([b.footprint for b in simple], dtype=object)
    areas = shapely.area(footprints)
    centroids = shapely.get_coordinates(shapely.centroid(footprints))
    vertices, ring = shapely.get_coordinates(shapely.get_exterior_ring(footprints), return_index=True)
    last = np.r_[ring[1:] != ring[:-1], True]  # each ring's closing repeat of its first vertex
    vertices, ring = vertices[~last], ring[~last]
    offset = vertices - centroids[ring]
    reach = np.sqrt(offset[:, 0] ** 2 + offset[:, 1] ** 2)  # as ((v - c) ** 2).sum(axis=1), per vertex
    radii = np.maximum.reduceat(reach, np.flatnonzero(np.r_[True, ring[1:] != ring[:-1]]))
    for building, area, centroid, radius in zip(simple, areas, centroids, radii, strict=True):
        building.__dict__.update(area=float(area), centroid=centroid, radius=float(radius))


@dataclass(frozen=True)
class World:
    size: tuple[float, float]  # (width, height) in metres
    buildings: tuple[Building, ...]
    agent_starts: np.ndarray | None = None  # (n, 2) metres; None: placed at the station
    station: tuple[float, float] | None = None  # where responders gather; None: bottom edge, middle
    fires: tuple[str, ...] = field(default=())  # ids of buildings burning at the start
    skipped: dict = field(default_factory=dict)  # what a map import passed over, by reason

    @property
    def n_buildings(self) -> int:
        return len(self.buildings)

    def building_index(self) -> dict[str, int]:
        return {b.id: i for i, b in enumerate(self.buildings)}

    def outlines(self) -> tuple[list[np.ndarray], np.ndarray]:
        """Every ring of every footprint (outer rings and holes), and the building of each ring."""
        rings, owners = [], []
        for index, building in enumerate(self.buildings):
            found = geometry.outlines(building.footprint)
            rings.extend(found)
            owners.extend([index] * len(found))
        return rings, np.array(owners, dtype=np.int64)

    def station_point(self) -> np.ndarray:
        if self.station is not None:
            return np.asarray(self.station, dtype=float)
        return np.array([self.size[0] / 2.0, 4.0])


# ------------------------------------------------------------------ generation


@dataclass(frozen=True)
class TownLayout:
    """How generated towns look. Lengths in metres."""

    side_per_18_buildings: float = 200.0  # the world's side for 18 buildings; grows with sqrt(count)
    street_width: float = 20.0  # between blocks: wide enough that fire seldom jumps it
    min_gap: float = 2.0  # between buildings inside a block: narrow enough for fire to jump
    min_side: float = 4.0
    max_side: float = 20.0
    buildings_per_block: float = 4.5  # on average
    initial_fires: int = 2


def town_side(n_buildings: int, layout: TownLayout = TownLayout()) -> float:
    """Metres on a side of a generated town of `n_buildings` (known before it is generated)."""
    return layout.side_per_18_buildings * math.sqrt(max(n_buildings, 18) / 18.0)


def generate_world(n_buildings: int, rng: np.random.Generator, layout: TownLayout = TownLayout()) -> World:
    """A town of `n_buildings` rectangles grouped in blocks, seeded by `rng`."""
    if n_buildings < 1:
        raise ValueError("a world needs at least one building")
    scale = math.sqrt(max(n_buildings, 18) / 18.0)
    side = town_side(n_buildings, layout)
    per_side = max(3, round(3 * scale))
    pitch = side / per_side
    block_side = pitch - layout.street_width
    slots = per_side * per_side
    n_blocks = int(np.clip(round(n_buildings / layout.buildings_per_block), 1, slots))
    chosen = rng.choice(slots, size=n_blocks, replace=False)
    counts = 1 + rng.multinomial(n_buildings - n_blocks, np.full(n_blocks, 1.0 / n_blocks))

    from firesim.world.blocks import fill_block  # compiled: loaded when a town is generated

    rects: list[np.ndarray] = []  # (x0, y0, x1, y1)
    for slot, count in zip(chosen, counts, strict=True):
        bx = (slot % per_side) * pitch + layout.street_width / 2
        by = (slot // per_side) * pitch + layout.street_width / 2
        placed, refusal = fill_block(bx, by, block_side, int(count), rng, layout.max_side, layout.min_side,
                                     layout.min_gap)
        if refusal is not None:
            raise WorldError(refusal)
        rects.extend(placed)
    x0, y0, x1, y1 = np.array(rects, dtype=float).reshape(-1, 4).T
    centers, sizes = np.column_stack([(x0 + x1) / 2, (y0 + y1) / 2]), np.column_stack([x1 - x0, y1 - y0])
    footprints = geometry.rectangles(centers, sizes)
    buildings = tuple(Building(f"b{i}", footprint) for i, footprint in enumerate(footprints))
    fires = tuple(buildings[i].id for i in rng.choice(len(buildings), size=min(layout.initial_fires,
                                                                                len(buildings)), replace=False))
    return World(size=(side, side), buildings=buildings, fires=fires)


__all__ = ["Building", "World", "WorldError", "TownLayout", "generate_world", "measure", "town_side"]
