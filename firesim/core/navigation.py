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
from numba import njit
from scipy.ndimage import distance_transform_edt

from firesim.core import threads
from firesim.world.grid import EAGER_LIMIT, Grid

# Neighbour offsets (d_row, d_col); the first four are orthogonal, the last four diagonal.
_OFFSETS = np.array([(0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (1, -1), (-1, -1), (-1, 1)])
_CELLS_PER_THREAD = 50_000  # field cells worth handing to a thread of their own
_CELLS_PER_PIECE = 20_000  # the same while the caller does other work: smaller pieces, for the two ends to meet


class NavigationFields:
    def __init__(self, grid: Grid, centroids: np.ndarray | None = None, radii: np.ndarray | None = None,
                 wait: bool = True) -> None:
        """centroids, radii: (B, 2) and (B,) of the buildings, for straight-line estimates in large worlds.
        With wait=False a small world's fields are computed on the pool while the caller goes
        on (the world model's other parts); `wait` then helps finish them. Every method waits."""
        self.grid = grid
        self.eager = len(grid.reach) <= EAGER_LIMIT or centroids is None
        self.centroids, self.radii = centroids, radii
        rows, cols = grid.shape
        passable = grid.passable
        # Bit k of move_mask[cell]: may an agent step from `cell` to its k-th neighbour (at
        # `_OFFSETS[k]`: the flat index cell + d_row * cols + d_col)?
        self.move_mask = _moves(passable, _OFFSETS)
        self.step_length = np.where(np.arange(8) < 4, grid.cell, grid.cell * math.sqrt(2.0))
        self._step_offset = (_OFFSETS[:, 0] * cols + _OFFSETS[:, 1]).astype(np.int64)  # flat index of each move
        ring_cells = [np.asarray(r, dtype=np.int64) for r in grid.reach]
        self._ring_start = np.concatenate([[0], np.cumsum([r.size for r in ring_cells])]).astype(np.int64)
        self._ring_cells = np.concatenate(ring_cells) if ring_cells else np.empty(0, np.int64)
        # Computed fields lie end to end in one growing float32 array: building k's field starts
        # at field_start[k] (-1 until computed), so a look-up is a single index.
        self.fields = np.empty(0, dtype=np.float32)
        self.field_start = np.full(len(grid.reach), -1, dtype=np.int64)
        self._pending: tuple[threads.Started, np.ndarray, np.ndarray] | None = None
        if self.eager and wait:
            self.ensure(np.arange(len(grid.reach)))
        elif self.eager:
            jobs, missing, starts = self._jobs(np.arange(len(grid.reach)), _CELLS_PER_PIECE, len(grid.reach))
            self._pending = (threads.Started(fill_fields, jobs), missing, starts)
        # An agent pushed onto a blocked cell heads for the nearest passable one.
        _, (near_r, near_c) = distance_transform_edt(~passable, return_indices=True)
        self.nearest_passable = (near_r * cols + near_c).ravel()

    @property
    def moves(self) -> np.ndarray:
        """(cells, 8) bool: whether each move is open (`move_mask`, unpacked)."""
        return np.unpackbits(self.move_mask[:, None], axis=1, bitorder="little").astype(bool)

    @property
    def known(self) -> int:
        """How many fields are computed."""
        self.wait()
        return int((self.field_start >= 0).sum())

    def ensure(self, buildings: np.ndarray) -> np.ndarray:
        """Compute the fields of these buildings not known yet; returns those it computed."""
        self.wait()
        jobs, missing, starts = self._jobs(np.asarray(buildings, dtype=np.int64), _CELLS_PER_THREAD, threads.THREADS)
        if jobs:  # most calls ask for fields known already
            threads.run_all(fill_fields, jobs)
            self.field_start[missing] = starts
        return missing

    def wait(self) -> None:
        """Finish the fields begun on the pool (`wait=False`), the calling thread taking the pieces not begun."""
        if self._pending is not None:
            started, missing, starts = self._pending
            self._pending = None
            started.join()
            self.field_start[missing] = starts

    def _jobs(self, buildings: np.ndarray, cells_per_piece: int,
              most_pieces: int) -> tuple[list[tuple], np.ndarray, np.ndarray]:
        """`fill_fields` jobs for the fields of these buildings not known yet, in at most
        `most_pieces` pieces of about `cells_per_piece` field cells; the buildings, and where
        their fields will start."""
        missing = np.unique(buildings[self.field_start[buildings] < 0])
        if not missing.size:
            return [], missing, missing
        n, used = self.grid.n_cells, self.known * self.grid.n_cells
        if used + missing.size * n > self.fields.size:  # grow by doubling: appends stay cheap
            capacity = min(max(2 * self.fields.size, used + missing.size * n, 16 * n), len(self.field_start) * n)
            grown = np.empty(capacity, np.float32)
            grown[:used] = self.fields[:used]
            self.fields = grown
        starts = used + n * np.arange(missing.size)
        pieces = min(most_pieces, missing.size, max(1, missing.size * n // cells_per_piece))
        jobs = [(self.fields, starts[part], missing[part], self._ring_start, self._ring_cells, self.move_mask,
                 self._step_offset, self.step_length) for part in np.array_split(np.arange(missing.size), pieces)]
        return jobs, missing, starts

    def distance(self, building: int) -> np.ndarray:
        """(n_cells,) float32 metres to the building's ring; inf where unreachable or blocked."""
        self.ensure(np.array([building]))
        start = self.field_start[building]
        return self.fields[start:start + self.grid.n_cells]

    def travel_distance(self, buildings: np.ndarray, cells: np.ndarray, exact: np.ndarray | None = None) -> np.ndarray:
        """(len(cells), len(buildings)) metres from each agent cell to each building's ring.

        An agent standing on a blocked cell (pushed against a wall) is priced from the
        nearest passable cell, plus the step to it. In a large world only the buildings in
        `exact` (and those already known) are priced by their fields; the others by a
        straight-line estimate.
        """
        buildings, cells = np.asarray(buildings, dtype=np.int64), np.asarray(cells, dtype=np.int64)
        self.ensure(buildings if self.eager or exact is None else buildings[exact])
        out = np.empty((len(cells), len(buildings)))
        centroids = self.centroids if self.centroids is not None else np.zeros((len(self.field_start), 2))
        radii = self.radii if self.radii is not None else np.zeros(len(self.field_start))
        known = self.field_start >= 0
        for a, cell in enumerate(cells):
            travel_row(self.fields, self.field_start, known, buildings, int(cell), self.nearest_passable,
                       self.grid.shape[1], centroids, radii, self.grid.cell, out[a])
        return out


@njit(cache=True, nogil=True)
def _moves(passable, offsets):  # pragma: no cover - compiled
    """(cells,) uint8: bit k says whether the k-th move is open (its neighbour passable, and a
    diagonal's two orthogonal neighbours too)."""
    rows, cols = passable.shape
    mask = np.empty(rows * cols, dtype=np.uint8)
    open_ = np.empty(8, dtype=np.bool_)
    for r in range(rows):
        for c in range(cols):
            cell = r * cols + c
            for k in range(8):
                nr, nc = r + offsets[k, 0], c + offsets[k, 1]
                open_[k] = 0 <= nr < rows and 0 <= nc < cols and passable[nr, nc]
            for k in range(4, 8):  # a diagonal needs the two orthogonal moves it passes between: 4 needs 0 and 1, ...
                open_[k] = open_[k] and open_[k - 4] and open_[(k - 3) % 4]
            bits = 0
            for k in range(8):
                if open_[k]:
                    bits |= 1 << k
            mask[cell] = bits
    return mask


@njit(cache=True, nogil=True)
def fill_fields(fields, starts, buildings, ring_start, ring_cells, move_mask, step_offset,
                step_length):  # pragma: no cover - compiled
    """Each building's geodesic field from its ring cells, into fields[starts[i]:starts[i] + n_cells]."""
    n = move_mask.size
    dist = np.empty(n)
    queue = np.empty((2, 4 * n + ring_cells.size), dtype=np.int64)  # pages are touched only as used
    key = np.empty((2, 4 * n + ring_cells.size))
    for i in range(buildings.size):
        b = buildings[i]
        ring = ring_cells[ring_start[b]:ring_start[b + 1]]
        _geodesic(ring, move_mask, step_offset, step_length, dist, queue, key)
        out = fields[starts[i]:starts[i] + n]
        for c in range(n):
            out[c] = dist[c]


@njit(cache=True, nogil=True, inline="always")
def _relax(v, candidate, dist, queue, key, tail):  # pragma: no cover - compiled
    """Lower v's distance to `candidate` if shorter, queueing it; returns the queue's new tail."""
    if candidate < dist[v]:
        dist[v] = candidate
        queue[tail] = v
        key[tail] = candidate
        return tail + 1
    return tail


@njit(cache=True, nogil=True)
def _geodesic(sources, move_mask, step_offset, step_length, dist, queue, key):  # pragma: no cover - compiled
    """Exact 8-connected shortest distances from any source cell (Dijkstra, multi-source) into `dist`
    (inf where unreachable); queue and key are (2, >= 4 n + sources) work space.

    With only two edge lengths, two first-in first-out queues replace the heap: a queue filled
    in the order nodes are settled stays sorted, so taking the smaller head settles nodes in
    increasing distance, as Dijkstra does, in linear time. Every node's distance is the same
    float sum a heap-based Dijkstra computes (the minimum over its settled neighbours). An
    entry whose key is no longer its node's distance is stale and skipped.
    """
    dist[:] = np.inf
    ortho_queue, diagonal_queue, ortho_key, diagonal_key = queue[0], queue[1], key[0], key[1]
    ortho_head = diagonal_head = ortho_tail = diagonal_tail = 0
    ortho, diagonal = step_length[0], step_length[4]
    for s in sources:
        if dist[s] > 0.0:
            dist[s] = 0.0
            ortho_queue[ortho_tail] = s
            ortho_key[ortho_tail] = 0.0
            ortho_tail += 1
    while True:
        if ortho_head < ortho_tail and (diagonal_head >= diagonal_tail
                                        or ortho_key[ortho_head] <= diagonal_key[diagonal_head]):
            u, here = ortho_queue[ortho_head], ortho_key[ortho_head]
            ortho_head += 1
        elif diagonal_head < diagonal_tail:
            u, here = diagonal_queue[diagonal_head], diagonal_key[diagonal_head]
            diagonal_head += 1
        else:
            break
        mask = move_mask[u]
        if here != dist[u] or mask == 0:
            continue
        # Bit k of the mask says the k-th neighbour is open (loops of constant length: the compiler unrolls them).
        for k in range(4):
            if mask & (1 << k):
                ortho_tail = _relax(u + step_offset[k], here + ortho, dist, ortho_queue, ortho_key, ortho_tail)
        for k in range(4, 8):
            if mask & (1 << k):
                diagonal_tail = _relax(u + step_offset[k], here + diagonal, dist, diagonal_queue, diagonal_key,
                                       diagonal_tail)


@njit(cache=True, nogil=True)
def travel_row(fields, field_start, known, buildings, cell, nearest_passable, cols, centroids, radii, cell_size,
               out):  # pragma: no cover - compiled
    """Metres from one agent cell to each of `buildings`: by its field where `known` (per building),
    else the straight line to the building's centroid less its radius (large worlds only). An
    agent on a blocked cell is priced from the nearest passable one, plus one cell. `cols`: the
    grid's columns."""
    start = nearest_passable[cell]
    extra = 0.0 if start == cell else cell_size
    x, y = centre_of(start, cols, cell_size)
    for t in range(buildings.size):
        b = buildings[t]
        if known[b]:
            out[t] = fields[field_start[b] + start] + extra
        else:
            dx = x - centroids[b, 0]
            dy = y - centroids[b, 1]
            out[t] = max(math.sqrt(dx * dx + dy * dy) - radii[b], 0.0) + extra


@njit(cache=True, nogil=True, inline="always")
def centre_of(cell, cols, cell_size):  # pragma: no cover - compiled
    """The centre (x, y) of a grid cell, as `Grid.centres` computes it."""
    return (cell % cols + 0.5) * cell_size, (cell // cols + 0.5) * cell_size


@njit(cache=True, nogil=True)
def next_waypoint(fields, start, cell, move_mask, cols, step_length, nearest_passable,
                  cell_size):  # pragma: no cover - compiled
    """The next cell centre (x, y) down the field at fields[start:] from `cell`, and whether the
    agent has arrived (its cell is on the ring). Off the field or boxed in: the nearest passable
    cell. `move_mask` as `NavigationFields.move_mask`; `cols`, the grid's columns."""
    arrived = fields[start + cell] == 0.0
    best, best_cost = -1, np.inf
    mask = move_mask[cell]
    for k in range(8):
        if mask & (1 << k):
            cost = fields[start + cell + _OFFSETS[k, 0] * cols + _OFFSETS[k, 1]] + step_length[k]
            if cost < best_cost:
                best, best_cost = k, cost
    if best >= 0 and best_cost < np.inf:
        nxt = cell + _OFFSETS[best, 0] * cols + _OFFSETS[best, 1]
    else:
        nxt = nearest_passable[cell]
    x, y = centre_of(nxt, cols, cell_size)
    return x, y, arrived
