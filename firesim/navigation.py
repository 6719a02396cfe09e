"""Navigation fields: geodesic distance over free cells to each building's working ring.

For building k, `distance(k)` is the length in metres of the shortest 8-connected path
through passable cells (no cutting of blocked corners) from a cell to any cell within reach
of the building. The market's cost is this distance over the agents' speed, and agents
steer down the same field, so the travel time the market prices is the one the body needs.

Fields are computed on first use and kept, so a large world pays only for the buildings
that are ever asked about. In a world of more than `EAGER_LIMIT` buildings the market prices
a building nobody has needed yet (not burning, nobody heading there) by a straight-line
estimate instead, so set-up stays in seconds and memory bounded; as soon as a building
burns or is chosen, its exact field is computed.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import sparse
from scipy.ndimage import distance_transform_edt
from scipy.sparse.csgraph import dijkstra

from firesim.grid import EAGER_LIMIT, Grid

# Neighbour offsets (d_row, d_col); the first four are orthogonal, the last four diagonal.
_OFFSETS = np.array([(0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (1, -1), (-1, -1), (-1, 1)])
_DIAGONAL_NEEDS = {4: (0, 1), 5: (1, 2), 6: (2, 3), 7: (3, 0)}  # orthogonal moves a diagonal passes


class NavigationFields:
    def __init__(self, grid: Grid, centroids: np.ndarray | None = None, radii: np.ndarray | None = None) -> None:
        """centroids, radii: (B, 2) and (B,) of the buildings, for straight-line estimates in large worlds."""
        self.grid = grid
        self.eager = len(grid.reach) <= EAGER_LIMIT or centroids is None
        self._centroids, self._radii = centroids, radii
        rows, cols = grid.shape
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
        # Computed fields are rows of one growing matrix (row_of[k] for building k, -1 until
        # computed), so per-tick look-ups stay single fancy-indexing gathers.
        self._store = np.empty((min(len(grid.reach), 16), rows * cols), dtype=np.float32)
        self._used = 0
        self.row_of = np.full(len(grid.reach), -1, dtype=np.int64)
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
        unknown = self.row_of[buildings] < 0
        if not unknown.any():
            return
        for building in np.unique(np.asarray(buildings)[unknown]):
            ring = self.grid.reach[building]
            if ring.size:
                field = dijkstra(self._graph, directed=False, indices=ring, min_only=True)
                field[~self.grid.passable.ravel()] = np.inf
            else:
                field = np.inf
            if self._used == len(self._store):
                grown = np.empty((min(2 * len(self._store), len(self.row_of)), self._store.shape[1]), np.float32)
                grown[: self._used] = self._store[: self._used]
                self._store = grown
            self._store[self._used] = field
            self.row_of[building] = self._used
            self._used += 1

    def distance(self, building: int) -> np.ndarray:
        """(n_cells,) float32 metres to the building's ring; inf where unreachable or blocked."""
        self.ensure(np.array([building]))
        return self._store[self.row_of[building]]

    def travel_distance(self, buildings: np.ndarray, cells: np.ndarray, exact: np.ndarray | None = None) -> np.ndarray:
        """(len(cells), len(buildings)) metres from each agent cell to each building's ring.

        An agent standing on a blocked cell (pushed against a wall) is priced from the
        nearest passable cell, plus the step to it. In a large world only the buildings in
        `exact` (and those already known) are priced by their fields; the others by a
        straight-line estimate.
        """
        start = self._nearest_passable[cells]
        extra = np.where(start == cells, 0.0, self.grid.cell)[:, None]
        if self.eager or exact is None:
            self.ensure(buildings)
            return self._store[self.row_of[buildings][None, :], start[:, None]] + extra
        self.ensure(buildings[exact])
        rows = self.row_of[buildings]
        known = rows >= 0
        out = np.empty((len(cells), len(buildings)))
        out[:, known] = self._store[rows[known][None, :], start[:, None]]
        if not known.all():
            away = self._centres[start][:, None, :] - self._centroids[buildings[~known]][None, :, :]
            straight = np.sqrt((away * away).sum(axis=2)) - self._radii[buildings[~known]][None, :]
            out[:, ~known] = np.maximum(straight, 0.0)
        return out + extra

    def waypoints(self, cells: np.ndarray, targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Next cell centre for each agent heading to its target building, and whether it has arrived.

        cells, targets: (n_agents,) agent cells and target building indices (>= 0). An agent
        off the field (on a blocked cell) or boxed in heads for the nearest passable cell.
        """
        self.ensure(targets)
        rows = self.row_of[targets]
        arrived = self._store[rows, cells] == 0.0
        neighbours = self._neighbour[cells]
        cost = np.where(self._moves[cells], self._store[rows[:, None], neighbours] + self._step_length, np.inf)
        best = np.argmin(cost, axis=1)
        agents = np.arange(len(cells))
        nxt = np.where(np.isfinite(cost[agents, best]), neighbours[agents, best], self._nearest_passable[cells])
        return self._centres[nxt], arrived
