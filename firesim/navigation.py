"""Navigation fields: geodesic distance over free cells to each building's working ring.

For building k, `distance(k)` is the length in metres of the shortest 8-connected path
through passable cells (no cutting of blocked corners) from a cell to any cell within reach
of the building. The market's cost is this distance over the agents' speed, and agents
steer down the same field, so the travel time the market prices is the one the body needs.

Fields are computed on first use and kept, so a large world pays only for the buildings
that are ever asked about.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import sparse
from scipy.ndimage import distance_transform_edt
from scipy.sparse.csgraph import dijkstra

from firesim.grid import Grid

# Neighbour offsets (d_row, d_col); the first four are orthogonal, the last four diagonal.
_OFFSETS = np.array([(0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (1, -1), (-1, -1), (-1, 1)])
_DIAGONAL_NEEDS = {4: (0, 1), 5: (1, 2), 6: (2, 3), 7: (3, 0)}  # orthogonal moves a diagonal passes


class NavigationFields:
    def __init__(self, grid: Grid) -> None:
        self.grid = grid
        rows, cols = grid.shape
        self._cols = cols
        passable = grid.passable
        padded = np.zeros((rows + 2, cols + 2), dtype=bool)
        padded[1:-1, 1:-1] = passable
        # moves[cell, k]: may an agent step from `cell` to its k-th neighbour?
        moves = np.zeros((rows, cols, 8), dtype=bool)
        for k, (dr, dc) in enumerate(_OFFSETS):
            moves[:, :, k] = padded[1 + dr:rows + 1 + dr, 1 + dc:cols + 1 + dc]
        for k, (a, b) in _DIAGONAL_NEEDS.items():
            moves[:, :, k] &= moves[:, :, a] & moves[:, :, b]
        self._moves = moves.reshape(rows * cols, 8)
        self._neighbour = (np.arange(rows * cols)[:, None] + _OFFSETS[:, 0] * cols + _OFFSETS[:, 1])
        self._neighbour = np.where(self._moves, self._neighbour, 0)
        self._step_length = np.where(np.arange(8) < 4, grid.cell, grid.cell * math.sqrt(2.0))
        self._graph = self._build_graph(passable)
        # An agent pushed onto a blocked cell heads for the nearest passable one.
        _, (near_r, near_c) = distance_transform_edt(~passable, return_indices=True)
        self._nearest_passable = (near_r * cols + near_c).ravel()
        # Row k holds building k's field once computed; fancy indexing over rows keeps
        # per-tick look-ups vectorised over agents.
        self._fields = np.full((len(grid.reach), rows * cols), np.inf, dtype=np.float32)
        self._computed = np.zeros(len(grid.reach), dtype=bool)
        self._centres = grid.centres(np.arange(rows * cols))

    def _build_graph(self, passable: np.ndarray) -> sparse.csr_matrix:
        n = self.grid.n_cells
        flat_passable = passable.ravel()
        rows_idx, cols_idx, weights = [], [], []
        for k in (0, 1, 4, 5):  # each undirected edge once
            source = np.flatnonzero(self._moves[:, k] & flat_passable)
            rows_idx.append(source)
            cols_idx.append(self._neighbour[source, k])
            weights.append(np.full(source.size, self._step_length[k]))
        return sparse.csr_matrix((np.concatenate(weights), (np.concatenate(rows_idx), np.concatenate(cols_idx))),
                                 shape=(n, n))

    def ensure(self, buildings: np.ndarray) -> None:
        """Compute the fields of these buildings if they are not known yet."""
        if self._computed[buildings].all():
            return
        for building in np.unique(buildings[~self._computed[buildings]]):
            ring = self.grid.reach[building]
            if ring.size:
                field = dijkstra(self._graph, directed=False, indices=ring, min_only=True)
                field[~self.grid.passable.ravel()] = np.inf
                self._fields[building] = field
            self._computed[building] = True

    def distance(self, building: int) -> np.ndarray:
        """(n_cells,) float32 metres to the building's ring; inf where unreachable or blocked."""
        self.ensure(np.array([building]))
        return self._fields[building]

    def travel_distance(self, buildings: np.ndarray, cells: np.ndarray) -> np.ndarray:
        """(len(cells), len(buildings)) metres from each agent cell to each building's ring.

        An agent standing on a blocked cell (pushed against a wall) is priced from the
        nearest passable cell, plus the step to it.
        """
        self.ensure(buildings)
        start = self._nearest_passable[cells]
        extra = np.where(start == cells, 0.0, self.grid.cell)
        return self._fields[buildings[None, :], start[:, None]] + extra[:, None]

    def waypoints(self, cells: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Next cell centre for each agent heading to its target building, and whether it has arrived.

        cells, targets: (n_agents,) agent cells and target building indices (>= 0). An agent
        off the field (on a blocked cell) or boxed in heads for the nearest passable cell.
        """
        self.ensure(targets)
        arrived = self._fields[targets, cells] == 0.0
        neighbours = self._neighbour[cells]
        cost = np.where(self._moves[cells], self._fields[targets[:, None], neighbours] + self._step_length, np.inf)
        best = np.argmin(cost, axis=1)
        rows = np.arange(len(cells))
        nxt = np.where(np.isfinite(cost[rows, best]), neighbours[rows, best], self._nearest_passable[cells])
        return self._centres[nxt], arrived
