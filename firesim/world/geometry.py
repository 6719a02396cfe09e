"""Building footprints as shapely 2 geometries: repair, measures, pieces for physics, outlines.

A footprint is a valid shapely `Polygon` or `MultiPolygon` in metres; holes (courtyards)
are open ground and every part of a MultiPolygon belongs to the building.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon

Footprint = Polygon | MultiPolygon

# Budgets on what one footprint may cost. GEOS's make_valid is super-linear in the crossings
# of a ring (100 random vertices, 1,188 crossings: 0.9 s; 400: a minute) and runs in C, where
# no signal reaches it; a footprint's triangles become pymunk shapes, ~1 KiB each.
MAX_VERTICES = 5_000  # per footprint, all its rings (OpenStreetMap's largest buildings have a few thousand)
MAX_CROSSINGS = 200  # self-crossings repaired per footprint (a drawn bow-tie has one or two)
MAX_WORLD_VERTICES = 250_000  # all footprints of a world (a town of 5,000 buildings has ~50,000)


class FootprintError(ValueError):
    """A footprint over a budget; the caller names where it came from."""


def polygon(shell: np.ndarray | Sequence, holes: Sequence = ()) -> Polygon:
    """A polygon from (k, 2) vertices (the closing repeat optional) and optional hole rings."""
    return Polygon(np.asarray(shell, dtype=float), [np.asarray(h, dtype=float) for h in holes])


def rectangle(center: np.ndarray | Sequence, size: np.ndarray | Sequence) -> Polygon:
    cx, cy = center
    hw, hh = size[0] / 2.0, size[1] / 2.0
    return Polygon([(cx - hw, cy - hh), (cx + hw, cy - hh), (cx + hw, cy + hh), (cx - hw, cy + hh)])


def rectangles(centers: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """`rectangle` of each row of (n, 2) centers and sizes, made at once: the same vertices
    (the same arithmetic), in one call into GEOS instead of a polygon's Python each."""
    cx, cy = centers[:, 0], centers[:, 1]
    hw, hh = sizes[:, 0] / 2.0, sizes[:, 1] / 2.0
    corners = np.stack([np.column_stack(c) for c in ((cx - hw, cy - hh), (cx + hw, cy - hh), (cx + hw, cy + hh),
                                                      (cx - hw, cy + hh))], axis=1)
    return shapely.polygons(corners)


def repaired(geometry: shapely.Geometry) -> Footprint | None:
    """The polygonal part of `geometry` made valid (self-crossing rings, overlapping parts
    merged), or None when nothing with an area is left. A footprint over `MAX_VERTICES`, or
    with more than `MAX_CROSSINGS` to repair, is a FootprintError, found in well under a second."""
    count = int(shapely.get_num_coordinates(geometry))
    if count > MAX_VERTICES:
        raise FootprintError(f"a footprint of {count:,} vertices; at most {MAX_VERTICES:,} (simplify it first)")
    if not geometry.is_valid:
        crossings = self_crossings(geometry, MAX_CROSSINGS)
        if crossings > MAX_CROSSINGS:
            raise FootprintError(f"a footprint whose edges cross each other more than {MAX_CROSSINGS} times; at most "
                                 f"{MAX_CROSSINGS} are repaired (is it a footprint?)")
        geometry = shapely.make_valid(geometry)
    parts = [g for g in shapely.get_parts(geometry) if isinstance(g, Polygon) and g.area > 0.0]
    if not parts:
        return None
    if len(parts) == 1:
        return parts[0]
    merged = shapely.union_all(parts)
    return merged if isinstance(merged, (Polygon, MultiPolygon)) and merged.area > 0.0 else None


def self_crossings(geometry: shapely.Geometry, cap: int) -> int:
    """How many pairs of the geometry's edges cross, counted until more than `cap` are found
    (edges meeting at a shared vertex do not cross)."""
    segments = []
    for ring in shapely.get_rings(shapely.get_parts(geometry)):
        xy = np.asarray(ring.coords)
        if len(xy) >= 2:
            segments.append(np.stack([xy[:-1], xy[1:]], axis=1))
    if not segments:
        return 0
    lines = shapely.linestrings(np.concatenate(segments))
    tree = shapely.STRtree(lines)
    found = 0
    for start in range(0, len(lines), 256):  # in chunks: a random scribble stops at the first
        first, second = tree.query(lines[start:start + 256], predicate="crosses")
        found += int(np.count_nonzero(second > first + start))
        if found > cap:
            break
    return found


def parts(footprint: Footprint) -> list[Polygon]:
    return list(footprint.geoms) if isinstance(footprint, MultiPolygon) else [footprint]


def vertices(footprint: Footprint) -> np.ndarray:
    """(n, 2) every vertex of the footprint's outer rings."""
    return np.concatenate([np.asarray(p.exterior.coords)[:-1] for p in parts(footprint)])


def outlines(footprint: Footprint) -> list[np.ndarray]:
    """Closed rings (outer and holes) of every part, as (k, 2) arrays for drawing."""
    rings = []
    for part in parts(footprint):
        rings.append(np.asarray(part.exterior.coords))
        rings.extend(np.asarray(hole.coords) for hole in part.interiors)
    return rings


def convex_pieces(footprint: Footprint) -> list[np.ndarray]:
    """Convex polygons covering the footprint exactly (pymunk shapes must be convex): a convex
    part without holes as it is, any other part as its constrained Delaunay triangles."""
    pieces = []
    for part in parts(footprint):
        if not part.interiors and part.convex_hull.area - part.area <= 1e-9 * max(part.area, 1.0):
            pieces.append(np.asarray(part.exterior.coords)[:-1])
            continue
        triangles = shapely.constrained_delaunay_triangles(part)
        pieces.extend(np.asarray(t.exterior.coords)[:-1] for t in triangles.geoms if t.area > 1e-9)
    return pieces


def convex_pieces_of(footprints: Sequence[Footprint]) -> list[np.ndarray]:
    """Every footprint's `convex_pieces`, in order: the convex polygons without holes (a
    generated town's every building) found and taken in a few calls into GEOS for all of them,
    by the same test; the others one by one."""
    simple = np.array([isinstance(f, Polygon) and not f.interiors for f in footprints], dtype=bool)
    kept = np.array([f for f, s in zip(footprints, simple, strict=True) if s], dtype=object)
    convex = np.zeros(len(footprints), dtype=bool)
    rings: dict[int, np.ndarray] = {}
    if kept.size:
        area = shapely.area(kept)
        whole = shapely.area(shapely.convex_hull(kept)) - area <= 1e-9 * np.maximum(area, 1.0)
        coords, ring = shapely.get_coordinates(shapely.get_exterior_ring(kept), return_index=True)
        bounds = np.searchsorted(ring, np.arange(kept.size + 1))
        at = np.flatnonzero(simple)
        convex[at[whole]] = True
        for k in np.flatnonzero(whole):
            rings[int(at[k])] = coords[bounds[k]:bounds[k + 1] - 1]  # without the closing repeat
    pieces: list[np.ndarray] = []
    for index, footprint in enumerate(footprints):
        pieces.extend([rings[index]] if convex[index] else convex_pieces(footprint))
    return pieces


def is_axis_aligned_rectangle(footprint: Footprint) -> bool:
    if not isinstance(footprint, Polygon) or footprint.interiors:
        return False
    ring = np.asarray(footprint.exterior.coords)[:-1]
    if len(ring) != 4:
        return False
    lo, hi = ring.min(axis=0), ring.max(axis=0)
    return bool(np.allclose(np.sort(ring[:, 0]), [lo[0], lo[0], hi[0], hi[0]])
                and np.allclose(np.sort(ring[:, 1]), [lo[1], lo[1], hi[1], hi[1]]))


def translated(footprint: Footprint, offset: np.ndarray) -> Footprint:
    return shapely.transform(footprint, lambda xy: xy + offset)
