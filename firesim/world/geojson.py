"""OpenStreetMap building footprints as worlds: a GeoJSON FeatureCollection of WGS84 polygons.

Coordinates (longitude, latitude) are projected to local metres by an equirectangular
projection about the collection's centre (accurate to well under a metre across a town;
a map that straddles the antimeridian is unwrapped first), then shifted so the footprints
sit `MARGIN` metres inside the world. A feature is a building when its `building` property
is set to anything but "no". Footprints go through shapely: holes (courtyards) stay open
ground, every part of a MultiPolygon belongs to its building, and a ring that crosses
itself is repaired (`make_valid`). Features that are not buildings, geometries that are
not polygons, and footprints with no area left are skipped and counted; a file with no
usable building is an error. Responders start at the station: the middle of the bottom
edge, in the margin.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from shapely.geometry import MultiPolygon

from firesim.world import geometry
from firesim.world.grid import DEFAULT_CELL, check_world_fits
from firesim.world.town import Building, World
from plumbing.inputs import InputError, read_json, short_repr

EARTH_RADIUS = 6_371_008.8  # metres (mean)
MARGIN = 20.0  # metres of open ground around the footprints
MIN_AREA = 0.1  # m²: anything smaller is a drawing artefact, not a shed

Rings = list[np.ndarray]  # a polygon: outer ring, then holes, each (k, 2) lon/lat


def is_geojson(path: str | Path, text_start: str = "") -> bool:
    return Path(path).suffix.lower() in (".geojson", ".json") or '"FeatureCollection"' in text_start[:200]


def load_geojson(path: str | Path) -> World:
    path = Path(path)
    shapes, ids, skipped = _building_features(read_json(path), path)
    rings = [ring for polygons in shapes for rings in polygons for ring in rings if len(ring) >= 3]
    if not rings:
        raise InputError(f"{path}: expected at least one usable building polygon, all were degenerate")
    vertices = sum(len(ring) for ring in rings)
    if vertices > geometry.MAX_WORLD_VERTICES:
        raise InputError(f"{path}: the footprints have {vertices:,} vertices; a world holds at most "
                         f"{geometry.MAX_WORLD_VERTICES:,} (take a smaller area, or simplify them)")
    project = _projection(rings)
    footprints, kept_ids = [], []
    for index, (polygons, bid) in enumerate(zip(shapes, ids, strict=True)):
        pieces = [geometry.polygon(project(rings[0]), [project(h) for h in rings[1:]])
                  for rings in polygons if len(rings[0]) >= 3]
        try:
            footprint = geometry.repaired(MultiPolygon(pieces)) if pieces else None
        except geometry.FootprintError as error:
            raise InputError(f"{path}: building {index} ({short_repr(bid)}): {error}") from None
        if footprint is None or footprint.area < MIN_AREA:
            skipped["degenerate"] += 1
            continue
        footprints.append(footprint)
        kept_ids.append(bid)
    if not footprints:
        raise InputError(f"{path}: expected at least one usable building polygon, all were degenerate")
    low = np.min([f.bounds[:2] for f in footprints], axis=0)
    buildings, seen = [], set()
    for footprint, bid in zip(footprints, kept_ids, strict=True):
        while bid in seen:
            bid += "b"
        seen.add(bid)
        buildings.append(Building(bid, geometry.translated(footprint, MARGIN - low)))
    high = np.max([b.footprint.bounds[2:] for b in buildings], axis=0)
    size = (float(high[0] + MARGIN), float(high[1] + MARGIN))
    check_world_fits(size, DEFAULT_CELL, len(buildings), sum(b.area for b in buildings), source=str(path))
    return World(size=size, buildings=tuple(buildings), skipped={k: v for k, v in skipped.items() if v})


def _building_features(doc: object, path: Path) -> tuple[list[list[Rings]], list[str], dict[str, int]]:
    """The polygons and ids of a FeatureCollection's buildings, and counts of what was skipped."""
    if not isinstance(doc, dict) or doc.get("type") != "FeatureCollection":
        raise InputError(f"{path}: expected a GeoJSON FeatureCollection (type: FeatureCollection)")
    features = doc.get("features")
    if not isinstance(features, list):
        raise InputError(f"{path}: features: expected a list of GeoJSON features")
    shapes: list[list[Rings]] = []
    ids: list[str] = []
    skipped = {"not_buildings": 0, "not_polygons": 0, "degenerate": 0}
    for index, feature in enumerate(features):
        where = f"{path}: features[{index}]"
        if not isinstance(feature, dict) or not isinstance(feature.get("geometry"), dict):
            raise InputError(f"{where}: expected a feature with a geometry")
        properties = feature.get("properties")
        if properties is None:
            properties = {}
        if not isinstance(properties, dict):
            raise InputError(f"{where}.properties: expected a mapping or null, got {type(properties).__name__}")
        if properties.get("building") in (None, "no"):
            skipped["not_buildings"] += 1
            continue
        polygons = _polygons(feature["geometry"], where)
        if polygons is None:
            skipped["not_polygons"] += 1
            continue
        shapes.append(polygons)
        osm_id = properties.get("osm_id", properties.get("@id", feature.get("id")))
        ids.append(f"osm{osm_id}"[:64] if isinstance(osm_id, (str, int)) and not isinstance(osm_id, bool)
                   else f"f{index}")
    if not shapes:
        counts = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in skipped.items() if v)
        raise InputError(f"{path}: expected at least one building polygon, found none ({counts or 'no features'})")
    return shapes, ids, skipped


def _polygons(geometry_doc: dict, where: str) -> list[Rings] | None:
    """The rings of a Polygon or MultiPolygon geometry; None for any other kind."""
    kind, coordinates = geometry_doc.get("type"), geometry_doc.get("coordinates")
    if kind == "Polygon":
        polygons = [coordinates]
    elif kind == "MultiPolygon":
        polygons = coordinates
    else:
        return None
    where = f"{where}.geometry.coordinates"
    if not isinstance(polygons, list):
        raise InputError(f"{where}: expected a list of rings of [lon, lat] positions")
    result = []
    for polygon in polygons:
        if not isinstance(polygon, list) or not polygon:
            raise InputError(f"{where}: expected a list of rings of [lon, lat] positions")
        rings = [_ring(ring, where) for ring in polygon]
        result.append([_unclosed(ring) for ring in rings])
    return result


def _ring(ring, where: str) -> np.ndarray:
    if not isinstance(ring, list) or not all(isinstance(p, list) and 2 <= len(p) <= 3 for p in ring):
        raise InputError(f"{where}: expected rings of [lon, lat] positions")
    try:
        points = np.array([[float(p[0]), float(p[1])] for p in ring], dtype=float).reshape(-1, 2)
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{where}: expected [lon, lat] positions of numbers") from None
    if not np.isfinite(points).all() or (np.abs(points[:, 0]) > 180).any() or (np.abs(points[:, 1]) > 90).any():
        raise InputError(f"{where}: expected longitude in -180..180 and latitude in -90..90 (WGS84)")
    return points


def _unclosed(ring: np.ndarray) -> np.ndarray:
    """Drop the closing and repeated vertices of a ring."""
    if len(ring) > 1 and np.allclose(ring[0], ring[-1]):
        ring = ring[:-1]
    if len(ring) > 1:
        ring = ring[np.r_[True, np.hypot(*np.diff(ring, axis=0).T) > 1e-12]]
    return ring


def _projection(rings: list[np.ndarray]):
    """Equirectangular projection about the rings' centre, in metres; longitudes are unwrapped
    when the rings straddle the antimeridian."""
    points = np.concatenate(rings)
    wrap = points[:, 0].max() - points[:, 0].min() > 180.0
    lon = np.where(points[:, 0] < 0, points[:, 0] + 360.0, points[:, 0]) if wrap else points[:, 0]
    lon0, lat0 = float(lon.mean()), float(points[:, 1].mean())
    scale_x = EARTH_RADIUS * math.cos(math.radians(lat0)) * math.pi / 180.0
    scale_y = EARTH_RADIUS * math.pi / 180.0

    def project(ring: np.ndarray) -> np.ndarray:
        x = np.where(ring[:, 0] < 0, ring[:, 0] + 360.0, ring[:, 0]) if wrap else ring[:, 0]
        return np.column_stack([(x - lon0) * scale_x, (ring[:, 1] - lat0) * scale_y])

    return project
