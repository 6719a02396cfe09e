"""The world rasterised on a square grid: which building owns each cell, where agents may go.

Cell (row, col) covers x in [col*c, (col+1)*c), y in [row*c, (row+1)*c): rows grow with y.
A building owns the cells whose centres its polygon covers (at least one, so that a tiny
building still burns). A cell is free for an agent when its centre is at least the agent's
radius away from every building, so paths through free cells keep the body clear of walls.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from numba import njit
from scipy import sparse
from scipy.sparse.csgraph import connected_components

from firesim.world.town import World, WorldError

FREE = -1
DEFAULT_CELL = 2.0  # metres per grid cell
MAX_WORLD_BYTES = 4 * 2**30  # grid, heat kernel and navigation fields of one world
_GRID_BYTES_PER_CELL = 200  # owner, passability, moves, nearest passable cell, the fields' work space
_KERNEL_BYTES_PER_BURNABLE_CELL = 113 * 12  # ~113 neighbours within 12 m at 2 m cells, CSR float + index
_LAZY_FIELDS = 64  # fields a large (lazily priced) world typically computes
EAGER_LIMIT = 300  # buildings; up to this every navigation field is computed


def world_bytes(size: tuple[float, float], cell: float, n_buildings: int, built_area: float) -> float:
    """The memory a world's grid, heat kernel and navigation fields need, estimated before any allocation."""
    cells = (size[0] / cell + 1.0) * (size[1] / cell + 1.0)  # float: a size near 1e308 must not overflow
    fields = n_buildings if n_buildings <= EAGER_LIMIT else _LAZY_FIELDS
    return cells * (_GRID_BYTES_PER_CELL + 4.0 * fields) + built_area / cell**2 * _KERNEL_BYTES_PER_BURNABLE_CELL


def check_world_fits(size: tuple[float, float], cell: float, n_buildings: int, built_area: float,
                     source: str = "") -> None:
    """Refuse, with the figure, a world that would not fit in memory (`source` names its file)."""
    need = world_bytes(size, cell, n_buildings, built_area)
    if need > MAX_WORLD_BYTES:
        width, height = size
        prefix = f"{source}: " if source else ""
        raise WorldError(f"{prefix}a world of {width:,.5g} x {height:,.5g} m with {n_buildings:,} buildings needs "
                         f"about {need / 2**30:,.5g} GiB of grid and navigation fields at {cell:g} m cells; at most "
                         f"{MAX_WORLD_BYTES / 2**30:g} GiB fits (about {_fitting_side(cell, n_buildings):,.0f} m "
                         "square)")


def _fitting_side(cell: float, n_buildings: int) -> float:
    fields = n_buildings if n_buildings <= EAGER_LIMIT else _LAZY_FIELDS
    return math.sqrt(MAX_WORLD_BYTES / (_GRID_BYTES_PER_CELL + 4.0 * fields)) * cell


@dataclass(frozen=True)
class Grid:
    cell: float  # metres per cell side
    shape: tuple[int, int]  # (rows, cols)
    owner: np.ndarray  # (rows, cols) int32: building index owning the cell, or FREE
    passable: np.ndarray  # (rows, cols) bool: an agent's centre may be here
    reach: tuple[np.ndarray, ...]  # per building: flat indices of passable cells within reach of it

    @property
    def n_cells(self) -> int:
        return self.shape[0] * self.shape[1]

    def centres(self, flat: np.ndarray) -> np.ndarray:
        rows, cols = np.divmod(flat, self.shape[1])
        return np.column_stack([(cols + 0.5) * self.cell, (rows + 0.5) * self.cell])

    def __post_init__(self) -> None:
        object.__setattr__(self, "_last_cell", np.array([self.shape[1] - 1, self.shape[0] - 1]))
        object.__setattr__(self, "_row_stride", np.array([1, self.shape[1]]))

    def flat_index(self, points: np.ndarray) -> np.ndarray:
        """The cell under each (n, 2) point; points outside the grid map to its edge cells."""
        index = (points * (1.0 / self.cell)).astype(np.int64)
        np.clip(index, 0, self._last_cell, out=index)
        return index @ self._row_stride


def rasterise(world: World, cell: float, agent_radius: float, reach: float) -> Grid:
    """Rasterise `world` on cells of side `cell`.

    reach: how close (metres, wall to agent centre) an agent must be to work on a building.

    Ownership, for footprints that overlap or nest as real maps draw them: a cell covered by
    several footprints belongs to the smallest, so a building drawn inside another keeps its
    own cells and the outer one owns the rest. A building left with no cell (smaller than a
    cell, or covered by smaller ones) takes the free cell nearest its centroid. Holes are open
    ground. A building with no free cell within reach (drawn inside another) is worked on from
    the ring of the group of footprints it touches.
    """
    check_world_fits(world.size, cell, world.n_buildings, sum(b.area for b in world.buildings))
    cols = max(1, math.ceil(world.size[0] / cell))
    rows = max(1, math.ceil(world.size[1] / cell))
    owner = np.full((rows, cols), FREE, dtype=np.int32)
    passable = np.ones((rows, cols), dtype=bool)
    margin = max(agent_radius, reach) + cell
    # Every building's cells within the margin of its bounds, measured in one vectorised call.
    footprints = np.array([b.footprint for b in world.buildings], dtype=object)
    bounds = shapely.bounds(footprints)
    c0 = np.maximum(np.floor((bounds[:, 0] - margin) / cell), 0).astype(np.int64)
    r0 = np.maximum(np.floor((bounds[:, 1] - margin) / cell), 0).astype(np.int64)
    c1 = np.minimum(np.ceil((bounds[:, 2] + margin) / cell), cols).astype(np.int64)
    r1 = np.minimum(np.ceil((bounds[:, 3] + margin) / cell), rows).astype(np.int64)
    counts = np.maximum(r1 - r0, 0) * np.maximum(c1 - c0, 0)  # none for a footprint off the grid
    starts = np.concatenate([[0], np.cumsum(counts)])
    of = np.repeat(np.arange(world.n_buildings), counts)
    local = np.arange(starts[-1]) - starts[of]
    width = np.maximum(c1 - c0, 1)[of]
    rr, cc = r0[of] + local // width, c0[of] + local % width
    x, y = (cc + 0.5) * cell, (rr + 0.5) * cell
    shapely.prepare(footprints)
    distance = wall_distance(footprints, of, x, y)  # 0 inside, metres to the wall outside
    # A centre on an edge counts for the footprint to its upper right, as the cells are
    # half-open: the tiny nudge makes containment of edge centres [x0, x1) x [y0, y1).
    nudge = cell * 1e-7
    inside = shapely.contains_xy(footprints[of], x + nudge, y + nudge)
    near: list[tuple[np.ndarray, np.ndarray]] = []
    areas = np.array([b.area for b in world.buildings])
    for index in range(world.n_buildings):
        part = slice(starts[index], starts[index + 1])
        near.append((rr[part] * cols + cc[part], distance[part]))
    for index in np.argsort(areas, kind="stable"):
        part = slice(starts[index], starts[index + 1])
        br, bc = rr[part], cc[part]
        claim = inside[part] & (owner[br, bc] == FREE)
        if claim.any():
            owner[br[claim], bc[claim]] = index
        else:
            _claim_nearest_free(owner, world.buildings[index].centroid, cell, index)
        blocked = distance[part] < agent_radius
        passable[br[blocked], bc[blocked]] = False
    passable &= owner == FREE
    flat_passable = passable.ravel()
    rings = [flat[(distance <= reach) & flat_passable[flat]] for flat, distance in near]
    _share_rings_of_enclosed(world, rings)
    return Grid(cell=cell, shape=(rows, cols), owner=owner, passable=passable, reach=tuple(rings))


def wall_distance(footprints: np.ndarray, of: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Metres from each point (x[i], y[i]) to footprints[of[i]]: 0 on or inside it, else to its
    nearest wall; `shapely.distance` to the bit (GEOS's point-to-segment formula), without
    making a geometry per point, which costs more than the distances."""
    covered = shapely.intersects_xy(footprints[of], x, y)
    walls = shapely.get_parts(shapely.boundary(footprints), return_index=True)  # every ring, with its footprint
    coords, line = shapely.get_coordinates(walls[0], return_index=True)
    follows = line[1:] == line[:-1]  # consecutive vertices of one ring: a segment
    segments = np.column_stack([coords[:-1][follows], coords[1:][follows]])
    segment_of = walls[1][line[:-1][follows]]  # footprint of each segment, in order
    segment_start = np.searchsorted(segment_of, np.arange(len(footprints) + 1)).astype(np.int64)
    return _wall_distance(segments, segment_start, of.astype(np.int64), x, y, covered)


@njit(cache=True, nogil=True)
def _wall_distance(segments, segment_start, of, x, y, covered):  # pragma: no cover - compiled
    out = np.zeros(x.size)
    for i in range(x.size):
        if covered[i]:
            continue
        px, py, best = x[i], y[i], np.inf
        for s in range(segment_start[of[i]], segment_start[of[i] + 1]):
            ax, ay, bx, by = segments[s, 0], segments[s, 1], segments[s, 2], segments[s, 3]
            if ax == bx and ay == by:
                d = _apart(px, py, ax, ay)
            else:  # GEOS's Distance::pointToSegment
                length2 = (bx - ax) * (bx - ax) + (by - ay) * (by - ay)
                r = ((px - ax) * (bx - ax) + (py - ay) * (by - ay)) / length2
                if r <= 0.0:
                    d = _apart(px, py, ax, ay)
                elif r >= 1.0:
                    d = _apart(px, py, bx, by)
                else:
                    d = abs(((ay - py) * (bx - ax) - (ax - px) * (by - ay)) / length2) * math.sqrt(length2)
            best = min(best, d)
        out[i] = best
    return out


@njit(cache=True, nogil=True, inline="always")
def _apart(px, py, qx, qy):  # pragma: no cover - compiled
    """The distance between two points, as GEOS's Coordinate::distance computes it."""
    return math.sqrt((px - qx) * (px - qx) + (py - qy) * (py - qy))


@njit(cache=True, nogil=True, inline="always")
def cell_of(x: float, y: float, inverse_cell: float, cols: int, rows: int) -> int:  # pragma: no cover - compiled
    """The flat index of the grid cell under a point (x, y metres, y up); points outside the grid
    map to its edge cells. The one lookup of a cell, for the compiled kernels and Python alike."""
    col = min(max(int(x * inverse_cell), 0), cols - 1)
    row = min(max(int(y * inverse_cell), 0), rows - 1)
    return row * cols + col


def _claim_nearest_free(owner: np.ndarray, point: np.ndarray, cell: float, index: int) -> None:
    """Give building `index` the unowned cell whose centre is nearest `point`."""
    rows, cols = owner.shape
    row, col = divmod(cell_of(float(point[0]), float(point[1]), 1.0 / cell, cols, rows), cols)
    radius = 1
    while True:
        r0, r1, c0, c1 = max(row - radius, 0), min(row + radius + 1, rows), max(col - radius, 0), min(col + radius + 1,
                                                                                                        cols)
        free_r, free_c = np.nonzero(owner[r0:r1, c0:c1] == FREE)
        if free_r.size:
            d2 = ((free_c + c0 + 0.5) * cell - point[0]) ** 2 + ((free_r + r0 + 0.5) * cell - point[1]) ** 2
            best = int(np.argmin(d2))
            owner[free_r[best] + r0, free_c[best] + c0] = index
            return
        if r0 == 0 and c0 == 0 and r1 == rows and c1 == cols:
            raise ValueError("the world has no free cell left for a building")
        radius *= 2


def _share_rings_of_enclosed(world: World, rings: list[np.ndarray]) -> None:
    """A building with no working ring of its own (drawn inside another) takes the ring of the
    group of footprints it touches: responders reach it through the building around it."""
    empty = [k for k, ring in enumerate(rings) if ring.size == 0]
    if not empty:
        return
    footprints = np.array([b.footprint for b in world.buildings], dtype=object)
    left, right = shapely.STRtree(footprints).query(footprints, predicate="intersects")
    n = len(footprints)
    touching = sparse.coo_matrix((np.ones(left.size), (left, right)), shape=(n, n))
    _, group = connected_components(touching, directed=False)
    for k in empty:
        members = np.flatnonzero(group == group[k])
        rings[k] = np.unique(np.concatenate([rings[m] for m in members]))
