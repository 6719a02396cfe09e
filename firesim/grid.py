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

from firesim import geometry
from firesim.world import World

FREE = -1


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
    """
    cols = max(1, math.ceil(world.size[0] / cell))
    rows = max(1, math.ceil(world.size[1] / cell))
    owner = np.full((rows, cols), FREE, dtype=np.int32)
    passable = np.ones((rows, cols), dtype=bool)
    near: list[tuple[np.ndarray, np.ndarray]] = []
    margin = max(agent_radius, reach) + cell
    for index, building in enumerate(world.buildings):
        polygon = building.polygon
        lo = np.floor((polygon.min(axis=0) - margin) / cell).astype(int)
        hi = np.ceil((polygon.max(axis=0) + margin) / cell).astype(int)
        c0, r0 = max(lo[0], 0), max(lo[1], 0)
        c1, r1 = min(hi[0], cols), min(hi[1], rows)
        rr, cc = np.mgrid[r0:r1, c0:c1]
        rr, cc = rr.ravel(), cc.ravel()
        points = np.column_stack([(cc + 0.5) * cell, (rr + 0.5) * cell])
        inside = geometry.contains(polygon, points)
        distance = np.where(inside, 0.0, geometry.boundary_distance(polygon, points))
        claim = inside & (owner[rr, cc] == FREE)
        if not claim.any():  # smaller than a cell: it still owns the cell under its centroid
            centre = np.clip((building.centroid / cell).astype(int), 0, [cols - 1, rows - 1])
            if owner[centre[1], centre[0]] == FREE:
                owner[centre[1], centre[0]] = index
        owner[rr[claim], cc[claim]] = index
        passable[rr[distance < agent_radius], cc[distance < agent_radius]] = False
        near.append((rr * cols + cc, distance))
    passable &= owner == FREE
    flat_passable = passable.ravel()
    rings = tuple(flat[(distance <= reach) & flat_passable[flat]] for flat, distance in near)
    return Grid(cell=cell, shape=(rows, cols), owner=owner, passable=passable, reach=rings)
