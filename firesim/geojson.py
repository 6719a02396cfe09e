"""OpenStreetMap building footprints as worlds: a GeoJSON FeatureCollection of WGS84 polygons.

Coordinates (longitude, latitude) are projected to local metres by an equirectangular
projection about the collection's centre (accurate to well under a metre across a town),
then shifted so the footprints sit `margin` metres inside the world. A feature is a building
when its `building` property is set to anything but "no"; a MultiPolygon contributes its
largest part and a polygon its outer ring. Features that are not buildings, and polygons too
small or degenerate to burn, are skipped and counted; a file with no usable building is an
error. Responders start at the station: the middle of the bottom edge, in the margin.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from firesim import geometry
from firesim.world import Building, World
from learner.inputs import InputError, read_json

EARTH_RADIUS = 6_371_008.8  # metres (mean)
MARGIN = 20.0  # metres of open ground around the footprints
MIN_AREA = 2.0  # m²: anything smaller is a drawing artefact, not a building


def is_geojson(path: str | Path, text_start: str = "") -> bool:
    return Path(path).suffix.lower() in (".geojson", ".json") or '"FeatureCollection"' in text_start[:200]


def load_geojson(path: str | Path) -> World:
    path = Path(path)
    doc = read_json(path)
    if not isinstance(doc, dict) or doc.get("type") != "FeatureCollection":
        raise InputError(f"{path}: expected a GeoJSON FeatureCollection (type: FeatureCollection)")
    features = doc.get("features")
    if not isinstance(features, list):
        raise InputError(f"{path}: features: expected a list of GeoJSON features")
    rings, ids, skipped = [], [], {"not_buildings": 0, "not_polygons": 0, "degenerate": 0}
    for index, feature in enumerate(features):
        if not isinstance(feature, dict) or not isinstance(feature.get("geometry"), dict):
            raise InputError(f"{path}: features[{index}]: expected a feature with a geometry")
        properties = feature.get("properties") or {}
        if properties.get("building") in (None, "no"):
            skipped["not_buildings"] += 1
            continue
        ring = _outer_ring(feature["geometry"], path, index)
        if ring is None:
            skipped["not_polygons"] += 1
            continue
        rings.append(ring)
        osm_id = properties.get("osm_id", properties.get("@id", feature.get("id")))
        ids.append(f"osm{osm_id}" if osm_id is not None else f"f{index}")
    if not rings:
        counts = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in skipped.items() if v)
        raise InputError(f"{path}: expected at least one building polygon, found none ({counts or 'no features'})")
    all_points = np.concatenate(rings)
    lon0, lat0 = all_points[:, 0].mean(), all_points[:, 1].mean()
    scale_x = EARTH_RADIUS * math.cos(math.radians(lat0)) * math.pi / 180.0
    scale_y = EARTH_RADIUS * math.pi / 180.0
    projected = [np.column_stack([(r[:, 0] - lon0) * scale_x, (r[:, 1] - lat0) * scale_y]) for r in rings]
    low = np.concatenate(projected).min(axis=0)
    buildings, seen = [], set()
    for ring, bid in zip(projected, ids, strict=True):
        polygon = _clean(ring - low + MARGIN)
        if polygon is None:
            skipped["degenerate"] += 1
            continue
        while bid in seen:
            bid += "b"
        seen.add(bid)
        buildings.append(Building(bid, geometry.counter_clockwise(polygon)))
    if not buildings:
        raise InputError(f"{path}: expected at least one usable building polygon, all were degenerate")
    high = np.concatenate([b.polygon for b in buildings]).max(axis=0)
    size = (float(high[0] + MARGIN), float(high[1] + MARGIN))
    return World(size=size, buildings=tuple(buildings), skipped={k: v for k, v in skipped.items() if v})


def _outer_ring(geometry_doc: dict, path: Path, index: int) -> np.ndarray | None:
    kind, coordinates = geometry_doc.get("type"), geometry_doc.get("coordinates")
    if kind == "Polygon":
        polygons = [coordinates]
    elif kind == "MultiPolygon":
        polygons = coordinates
    else:
        return None
    try:
        outers = [np.asarray(polygon[0], dtype=float) for polygon in polygons]
    except (TypeError, ValueError, IndexError):
        raise InputError(f"{path}: features[{index}].geometry.coordinates: expected rings of [lon, lat] "
                         "positions") from None
    for ring in outers:
        if ring.ndim != 2 or ring.shape[1] < 2 or not np.isfinite(ring).all():
            raise InputError(f"{path}: features[{index}].geometry.coordinates: expected [lon, lat] positions")
        if (np.abs(ring[:, 0]) > 180).any() or (np.abs(ring[:, 1]) > 90).any():
            raise InputError(f"{path}: features[{index}].geometry.coordinates: expected longitude in -180..180 "
                             "and latitude in -90..90 (WGS84)")
    outers = [ring[:, :2] for ring in outers if len(ring) >= 3]
    if not outers:
        return np.zeros((0, 2))
    return max(outers, key=lambda r: geometry.area(r))


def _clean(polygon: np.ndarray) -> np.ndarray | None:
    """Drop the closing and repeated vertices; None when too small or degenerate to be a building."""
    if len(polygon) and np.allclose(polygon[0], polygon[-1]):
        polygon = polygon[:-1]
    keep = np.ones(len(polygon), dtype=bool)
    if len(polygon) > 1:
        keep[1:] = np.hypot(*np.diff(polygon, axis=0).T) > 1e-6
    polygon = polygon[keep]
    if len(polygon) < 3 or geometry.area(polygon) < MIN_AREA:
        return None
    return polygon
