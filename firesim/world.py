"""The world: building footprints in metres (y up), responders' start positions, first fires.

Worlds are generated (towns of a few blocks of closely spaced buildings with wider streets
between the blocks) or loaded from the YAML form of DESIGN §3.3.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
import yaml
from shapely.geometry import MultiPolygon, Polygon

from firesim import geometry
from learner.inputs import Fields, as_list, atomic_write_text, finite_number, positive_number, read_yaml

WORLD_VERSION = 1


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


def generate_world(n_buildings: int, rng: np.random.Generator, layout: TownLayout = TownLayout()) -> World:
    """A town of `n_buildings` rectangles grouped in blocks, seeded by `rng`."""
    if n_buildings < 1:
        raise ValueError("a world needs at least one building")
    scale = math.sqrt(max(n_buildings, 18) / 18.0)
    side = layout.side_per_18_buildings * scale
    per_side = max(3, round(3 * scale))
    pitch = side / per_side
    block_side = pitch - layout.street_width
    slots = per_side * per_side
    n_blocks = int(np.clip(round(n_buildings / layout.buildings_per_block), 1, slots))
    chosen = rng.choice(slots, size=n_blocks, replace=False)
    counts = 1 + rng.multinomial(n_buildings - n_blocks, np.full(n_blocks, 1.0 / n_blocks))

    rects: list[np.ndarray] = []  # (x0, y0, x1, y1)
    for slot, count in zip(chosen, counts, strict=True):
        bx = (slot % per_side) * pitch + layout.street_width / 2
        by = (slot // per_side) * pitch + layout.street_width / 2
        rects.extend(_fill_block(bx, by, block_side, int(count), rng, layout))
    buildings = tuple(
        Building(f"b{i}", geometry.rectangle(((r[0] + r[2]) / 2, (r[1] + r[3]) / 2), (r[2] - r[0], r[3] - r[1])))
        for i, r in enumerate(rects)
    )
    fires = tuple(buildings[i].id for i in rng.choice(len(buildings), size=min(layout.initial_fires,
                                                                                len(buildings)), replace=False))
    return World(size=(side, side), buildings=buildings, fires=fires)


def _fill_block(x0: float, y0: float, side: float, count: int, rng: np.random.Generator,
                layout: TownLayout) -> list[np.ndarray]:
    """Place `count` non-overlapping rectangles (at least min_gap apart) in a square block."""
    placed: list[np.ndarray] = []
    max_side = layout.max_side
    attempts = 0
    while len(placed) < count:
        attempts += 1
        if attempts % 200 == 0:  # crowded block: make the remaining buildings smaller
            max_side = max(layout.min_side, max_side * 0.8)
        w, h = rng.uniform(layout.min_side, max_side, size=2)
        x = rng.uniform(x0, x0 + side - w)
        y = rng.uniform(y0, y0 + side - h)
        rect = np.array([x, y, x + w, y + h])
        gap = layout.min_gap
        if all(rect[0] >= o[2] + gap or rect[2] <= o[0] - gap or rect[1] >= o[3] + gap or rect[3] <= o[1] - gap
               for o in placed):
            placed.append(rect)
    return placed


# ------------------------------------------------------------------ files


def world_to_dict(world: World) -> dict:
    doc: dict = {
        "version": WORLD_VERSION,
        "size": [float(world.size[0]), float(world.size[1])],
        "buildings": [_building_to_dict(b) for b in world.buildings],
    }
    if world.agent_starts is not None:
        doc["agents"] = np.round(world.agent_starts, 3).tolist()
    if world.station is not None:
        doc["station"] = [float(v) for v in world.station]
    if world.fires:
        doc["fires"] = list(world.fires)
    return doc


def _building_to_dict(building: Building) -> dict:
    """An axis-aligned rectangle as {id, center, size} (shorter to read), a simple polygon as
    {id, polygon}, one with holes or several parts as {id, parts: [{polygon, holes}]}."""
    footprint = building.footprint
    if geometry.is_axis_aligned_rectangle(footprint):
        lo, hi = np.array(footprint.bounds[:2]), np.array(footprint.bounds[2:])
        return {"id": building.id, "center": np.round((lo + hi) / 2, 3).tolist(),
                "size": np.round(hi - lo, 3).tolist()}
    parts = [_part_to_dict(part) for part in geometry.parts(footprint)]
    if len(parts) == 1 and "holes" not in parts[0]:
        return {"id": building.id, "polygon": parts[0]["polygon"]}
    return {"id": building.id, "parts": parts}


def _part_to_dict(part: Polygon) -> dict:
    doc: dict = {"polygon": np.round(np.asarray(part.exterior.coords)[:-1], 3).tolist()}
    if part.interiors:
        doc["holes"] = [np.round(np.asarray(h.coords)[:-1], 3).tolist() for h in part.interiors]
    return doc


def save_world(world: World, path: str | Path) -> None:
    atomic_write_text(path, yaml.safe_dump(world_to_dict(world), sort_keys=False, default_flow_style=None))


def load_world(path: str | Path) -> World:
    """Load a world file, validating every field: the YAML form of DESIGN §3.3, or a GeoJSON
    FeatureCollection of building footprints (.geojson, as OpenStreetMap exports them)."""
    from firesim.geojson import is_geojson, load_geojson

    if is_geojson(path):
        return load_geojson(path)
    return world_from_dict(read_yaml(path), path)


def _point(value) -> np.ndarray:
    point = np.array([finite_number(v) for v in value], dtype=float)
    if point.shape != (2,):
        raise ValueError("not a point")
    return point


def world_from_dict(doc, path: str | Path) -> World:
    top = Fields(doc, path)
    top.expect_header(WORLD_VERSION)
    width, height = top.get("size", lambda v: [positive_number(x) for x in _pair(v)],
                            "[width, height] in metres, both positive")
    raw = top.get("buildings", as_list, "a list of buildings")
    if not raw:
        raise top.error("buildings", "expected at least one building, got an empty list")
    buildings, seen = [], set()
    for i, entry in enumerate(raw):
        item = Fields(entry, path, top.child("buildings", i))
        bid = item.get("id", _identifier, "an id (string or integer)")
        if bid in seen:
            raise item.error("id", f"expected a unique id, {bid!r} is used twice")
        seen.add(bid)
        footprint = _footprint(item, width, height)
        buildings.append(Building(bid, footprint))
    agents = None
    if top.has("agents"):
        agents = top.get("agents", lambda v: np.array([_point(p) for p in as_list(v)]), "a list of [x, y] points")
        if len(agents) == 0:
            raise top.error("agents", "expected at least one start position, or leave the field out")
        if (agents < 0).any() or (agents[:, 0] > width).any() or (agents[:, 1] > height).any():
            raise top.error("agents", "expected start positions inside the world")
    station = None
    if top.has("station"):
        station = tuple(top.get("station", _point, "[x, y] inside the world"))
    fires = tuple(top.get("fires", lambda v: [_identifier(x) for x in as_list(v)], "a list of building ids", []))
    unknown = [f for f in fires if f not in seen]
    if unknown:
        raise top.error("fires", f"expected ids of buildings, {unknown[0]!r} is not one")
    return World(size=(width, height), buildings=tuple(buildings), agent_starts=agents, station=station,
                 fires=fires)



def _footprint(item: Fields, width: float, height: float) -> geometry.Footprint:
    """A building's footprint from `polygon` (and `holes`), `parts`, or `center` and `size`."""
    if item.has("parts"):
        entries = item.get("parts", as_list, "a list of {polygon, holes} parts")
        if not entries:
            raise item.error("parts", "expected at least one part")
        pieces = []
        for j, entry in enumerate(entries):
            part = Fields(entry, item.path, item.child("parts", j))
            pieces.append(_polygon_with_holes(part))
        shape = geometry.repaired(MultiPolygon(pieces) if len(pieces) > 1 else pieces[0])
    elif item.has("polygon"):
        shape = geometry.repaired(_polygon_with_holes(item))
    else:
        center = item.get("center", _point, "[x, y] (or give a polygon)")
        size = item.get("size", lambda v: np.array([positive_number(x) for x in _pair(v)]),
                        "[width, height], both positive")
        shape = geometry.rectangle(center, size)
    if shape is None or shape.area < 1e-6:
        raise item.error("polygon", "expected a polygon with non-zero area")
    x0, y0, x1, y1 = shape.bounds
    if x0 < 0 or y0 < 0 or x1 > width or y1 > height:
        raise item.error("polygon", f"expected vertices inside the world [0, {width:g}] x [0, {height:g}]")
    return shape


def _polygon_with_holes(item: Fields) -> Polygon:
    shell = item.get("polygon", _polygon, "a list of at least 3 [x, y] vertices")
    holes = item.get("holes", lambda v: [_polygon(h) for h in as_list(v)], "a list of rings of [x, y] vertices", [])
    return geometry.polygon(shell, holes)


def _pair(value) -> list:
    if not isinstance(value, list) or len(value) != 2:
        raise ValueError("not a pair")
    return value


def _identifier(value) -> str:
    if isinstance(value, bool) or not isinstance(value, (str, int)):
        raise TypeError("not an id")
    return str(value)


def _polygon(value) -> np.ndarray:
    points = np.array([_point(p) for p in as_list(value)])
    if len(points) >= 2 and np.allclose(points[0], points[-1]):
        points = points[:-1]  # a closed ring, as GeoJSON writes it
    if len(points) < 3:
        raise ValueError("fewer than 3 vertices")
    return points


__all__ = ["Building", "World", "TownLayout", "generate_world", "load_world", "save_world",
           "world_from_dict", "world_to_dict"]
