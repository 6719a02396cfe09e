"""World files: the YAML form of DESIGN §3.3 (read and written) and, for reading, OpenStreetMap
GeoJSON and the bundled maps by name."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import shapely
import yaml
from shapely.geometry import MultiPolygon, Polygon

from firesim.world import geometry
from firesim.world.geojson import is_geojson, load_geojson
from firesim.world.grid import DEFAULT_CELL, check_world_fits
from firesim.world.maps import BUNDLED, LICENCE, resolve_world_path
from firesim.world.town import Building, World
from plumbing.inputs import (
    Fields,
    as_list,
    atomic_write_text,
    expect_kind,
    finite_number,
    positive_number,
    read_yaml,
    short_repr,
)

WORLD_VERSION = 1
BUILDING_FIELDS = ("id", "polygon", "holes", "parts", "center", "size")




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


def load_world(spec: str | Path) -> World:
    """Load a world, validating every field: a bundled map by name (`firesim maps`), the YAML
    form of DESIGN §3.3, or a GeoJSON FeatureCollection of building footprints (.geojson, as
    OpenStreetMap exports them)."""
    path = resolve_world_path(spec)
    if is_geojson(path):
        return load_geojson(path)
    return world_from_dict(read_yaml(path), path)


def _point(value) -> np.ndarray:
    point = np.array([finite_number(v) for v in value], dtype=float)
    if point.shape != (2,):
        raise ValueError("not a point")
    return point


def world_from_dict(doc, path: str | Path) -> World:
    expect_kind(doc, path, "world file")
    top = Fields(doc, path, known=("version", "size", "buildings", "agents", "station", "fires"))
    top.expect_header(WORLD_VERSION)
    width, height = top.get("size", lambda v: [positive_number(x) for x in _pair(v)],
                            "[width, height] in metres, both positive")
    raw = top.get("buildings", as_list, "a list of buildings")
    if not raw:
        raise top.error("buildings", "expected at least one building, got an empty list")
    check_world_fits((width, height), DEFAULT_CELL, len(raw), 0.0, source=str(path))
    buildings, seen, vertices = [], set(), 0
    for i, entry in enumerate(raw):
        item = Fields(entry, path, top.child("buildings", i), known=BUILDING_FIELDS)
        bid = item.get("id", _identifier, "an id (string or integer)")
        if bid in seen:
            raise item.error("id", f"expected a unique id, {short_repr(bid)} is used twice")
        seen.add(bid)
        footprint = _footprint(item, width, height)
        vertices += int(shapely.get_num_coordinates(footprint))
        if vertices > geometry.MAX_WORLD_VERTICES:
            raise item.error("polygon", f"the footprints so far have {vertices:,} vertices; a world holds at most "
                                        f"{geometry.MAX_WORLD_VERTICES:,}")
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
        if not (0 <= station[0] <= width and 0 <= station[1] <= height):
            raise top.error("station", f"expected a point inside the world [0, {width:g}] x [0, {height:g}]")
    fires = tuple(top.get("fires", lambda v: [_identifier(x) for x in as_list(v)], "a list of building ids", []))
    unknown = [f for f in fires if f not in seen]
    if unknown:
        raise top.error("fires", f"expected ids of buildings, {short_repr(unknown[0])} is not one")
    return World(size=(width, height), buildings=tuple(buildings), agent_starts=agents, station=station,
                 fires=fires)



def _footprint(item: Fields, width: float, height: float) -> geometry.Footprint:
    """A building's footprint from `polygon` (and `holes`), `parts`, or `center` and `size`."""
    try:
        shape = _shape(item)
    except geometry.FootprintError as error:
        raise item.error("parts" if item.has("parts") else "polygon", str(error)) from None
    if shape is None or shape.area < 1e-6:
        raise item.error("polygon", "expected a polygon with non-zero area")
    x0, y0, x1, y1 = shape.bounds
    if x0 < 0 or y0 < 0 or x1 > width or y1 > height:
        raise item.error("polygon", f"expected vertices inside the world [0, {width:g}] x [0, {height:g}]")
    return shape


def _shape(item: Fields) -> geometry.Footprint | None:
    if item.has("parts"):
        entries = item.get("parts", as_list, "a list of {polygon, holes} parts")
        if not entries:
            raise item.error("parts", "expected at least one part")
        pieces = []
        for j, entry in enumerate(entries):
            part = Fields(entry, item.path, item.child("parts", j), known=("polygon", "holes"))
            pieces.append(_polygon_with_holes(part))
        shape = geometry.repaired(MultiPolygon(pieces) if len(pieces) > 1 else pieces[0])
    elif item.has("polygon"):
        shape = geometry.repaired(_polygon_with_holes(item))
    else:
        center = item.get("center", _point, "[x, y] (or give a polygon)")
        size = item.get("size", lambda v: np.array([positive_number(x) for x in _pair(v)]),
                        "[width, height], both positive")
        shape = geometry.rectangle(center, size)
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


def bundled_catalogue() -> list[dict]:
    """name, place, buildings (as loaded), skipped features, size and licence of every bundled map."""
    rows = []
    for bundled in BUNDLED:
        world = load_world(bundled.path)
        rows.append({"name": bundled.name, "place": bundled.place, "buildings": world.n_buildings,
                     "skipped": world.skipped, "size_m": [round(world.size[0]), round(world.size[1])],
                     "licence": LICENCE})
    return rows


__all__ = ["WORLD_VERSION", "bundled_catalogue", "load_world", "save_world", "world_from_dict", "world_to_dict"]
