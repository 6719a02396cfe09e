"""Cellular fire model (DESIGN §4).

Only cells that belong to buildings burn. Each holds fuel (1 when intact) and a burning
intensity (0 when not burning). Every tick, from the previous state at once:

- a burning cell's intensity grows by `growth` per second (up to 1) and is lowered by the
  suppression of the responders working on its building; it consumes `burn_rate * intensity`
  fuel per second, and goes out when its fuel is gone or its intensity reaches zero;
- heat reaches every cell from the burning cells around it through the kernel
  exp(-r / kernel_length) for r <= kernel_radius, so fire jumps the narrow gaps inside a
  block and rarely a wide street;
- an unburnt cell with fuel ignites with probability 1 - exp(-ignition * heat * dt);
- aftershocks (a Poisson process) ignite a random cell of a random building.

A building's health is the mean fuel of its cells.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numba import njit

from firesim.world.grid import FREE, Grid


@dataclass(frozen=True)
class FireParams:
    growth: float = 0.04  # intensity per second while burning (intensity is 0..1)
    burn_rate: float = 0.02  # fuel per second at intensity 1 (a cell holds fuel 1)
    ignition: float = 0.1  # ignition hazard per unit of received heat, per second
    kernel_length: float = 4.0  # metres: heat falls off as exp(-r / kernel_length)
    kernel_radius: float = 12.0  # metres: no heat beyond this distance
    ignition_intensity: float = 0.1  # intensity of a freshly ignited cell
    suppression: float = 0.07  # intensity per second removed by one responder at the building
    aftershock_rate: float = 0.03  # aftershocks per second over the whole world


@dataclass(frozen=True)
class FireGrid:
    """What never changes: the burnable cells, their buildings and the heat kernel."""

    cell_index: np.ndarray  # (n,) flat grid index of each burnable cell, grouped by building
    building_of_cell: np.ndarray  # (n,) building index
    first_cell: np.ndarray  # (n_buildings,) offset of each building's first cell
    cell_count: np.ndarray  # (n_buildings,) cells per building
    kernel: object  # scipy.sparse CSR (n, n): heat weight from cell j to cell i, zero diagonal, symmetric
    grid_shape: tuple[int, int]

    @property
    def n_cells(self) -> int:
        return len(self.cell_index)

    @property
    def n_buildings(self) -> int:
        return len(self.cell_count)


@dataclass(frozen=True)
class FireState:
    fuel: np.ndarray  # (n,) 0..1
    intensity: np.ndarray  # (n,) 0..1, 0 = not burning

    @property
    def burning(self) -> np.ndarray:
        return self.intensity > 0.0


def build_fire_grid(grid: Grid, params: FireParams) -> FireGrid:
    from scipy import sparse

    owner = grid.owner.ravel()
    burnable = np.flatnonzero(owner != FREE)
    order = np.argsort(owner[burnable], kind="stable")
    cell_index = burnable[order]
    building_of_cell = owner[cell_index].astype(np.int64)
    n_buildings = len(grid.reach)
    cell_count = np.bincount(building_of_cell, minlength=n_buildings)
    first_cell = np.concatenate([[0], np.cumsum(cell_count)[:-1]])
    local = np.full(owner.size, -1, dtype=np.int64)  # flat grid index -> burnable cell, or -1
    local[cell_index] = np.arange(cell_index.size)
    # The cells are on a grid: a cell's neighbours within the radius lie at a few fixed offsets.
    reach = int(math.ceil(params.kernel_radius / grid.cell)) + 1
    span = np.arange(-reach, reach + 1)
    d_row, d_col = (a.ravel() for a in np.meshgrid(span, span, indexing="ij"))
    gap = np.maximum(np.abs(d_row) - 1, 0) ** 2 + np.maximum(np.abs(d_col) - 1, 0) ** 2
    close = gap * grid.cell ** 2 <= params.kernel_radius ** 2  # a superset: the centres' distance decides
    indptr, indices, distance = _kernel_pairs(cell_index, local, grid.shape[1], grid.centres(cell_index),
                                              float(params.kernel_radius), d_row[close], d_col[close])
    kernel = sparse.csr_matrix((np.exp(-distance / params.kernel_length), indices, indptr),
                               shape=(cell_index.size,) * 2)
    return FireGrid(cell_index, building_of_cell, first_cell, cell_count, kernel, grid.shape)


@njit(cache=True, nogil=True)
def _kernel_pairs(cell_index, local, cols, centres, radius, d_row, d_col):  # pragma: no cover - compiled
    """The heat kernel's pattern in CSR: for each burnable cell, the other burnable cells whose
    centres lie within `radius` (at the given grid offsets), in increasing index, with the
    centres' distance (sqrt(dx² + dy²), as scipy's KD-tree measures it). One pass, into arrays
    that grow by doubling (a row takes at most one entry per offset), so memory follows the
    kernel, not the offsets."""
    n = cell_index.size
    indptr = np.zeros(n + 1, dtype=np.int64)
    capacity = max(2 * d_row.size, 16 * n)
    indices, distance = np.empty(capacity, dtype=np.int64), np.empty(capacity)
    for i in range(n):
        start = indptr[i]
        if start + d_row.size > indices.size:
            indices, distance = _grown(indices, start), _grown(distance, start)
        indptr[i + 1] = start + _neighbours(i, cell_index, local, cols, centres, radius, d_row, d_col,
                                            indices[start:start + d_row.size], distance[start:start + d_row.size])
    return indptr, indices[:indptr[n]].copy(), distance[:indptr[n]].copy()


@njit(cache=True, nogil=True)
def _grown(values, used):  # pragma: no cover - compiled
    """values with twice the room, its first `used` entries kept."""
    grown = np.empty(2 * values.size, dtype=values.dtype)
    grown[:used] = values[:used]
    return grown


@njit(cache=True, nogil=True)
def _neighbours(i, cell_index, local, cols, centres, radius, d_row, d_col, indices, distance):  # pragma: no cover
    """How many other burnable cells lie within `radius` of cell i, written in increasing index
    into indices and distance."""
    rows = local.size // cols
    row, col = cell_index[i] // cols, cell_index[i] % cols
    count = 0
    for k in range(d_row.size):
        r, c = row + d_row[k], col + d_col[k]
        if 0 <= r < rows and 0 <= c < cols:
            j = local[r * cols + c]
            if j >= 0 and j != i:
                dx, dy = centres[i, 0] - centres[j, 0], centres[i, 1] - centres[j, 1]
                d = np.sqrt(dx ** 2 + dy ** 2)
                if d <= radius:
                    q = count  # insertion sort: the row's cells in increasing index
                    while q > 0 and indices[q - 1] > j:
                        indices[q], distance[q] = indices[q - 1], distance[q - 1]
                        q -= 1
                    indices[q], distance[q] = j, d
                    count += 1
    return count


def initial_state(fire_grid: FireGrid, burning_buildings: np.ndarray, params: FireParams) -> FireState:
    fuel = np.ones(fire_grid.n_cells)
    intensity = np.zeros(fire_grid.n_cells)
    for b in np.asarray(burning_buildings, dtype=np.int64):
        intensity[fire_grid.first_cell[b]] = params.ignition_intensity
    return FireState(fuel, intensity)


def fire_step(state: FireState, fire_grid: FireGrid, params: FireParams, rng: np.random.Generator,
              suppression: np.ndarray | None = None, dt: float = 1.0) -> FireState:
    """Advance one episode's fire by dt seconds. suppression: (n_cells,) intensity per second removed.

    One draw per cell every tick, whatever burns, keeps paired runs aligned.
    """
    draws = rng.random(fire_grid.n_cells)
    fuel, intensity = advance(state.fuel, state.intensity, fire_grid, params, draws, suppression, dt)
    return FireState(fuel, intensity)


def advance(fuel: np.ndarray, intensity: np.ndarray, fire_grid: FireGrid, params: FireParams, draws: np.ndarray,
            suppression: np.ndarray | None = None, dt: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The fire's update on arrays, from the previous state at once: (n,) cells of one episode, or
    (batch, n) rows of many futures. draws: uniform numbers of the ignition test, the shape of
    `fuel`; suppression the same shape (or None): intensity per second removed.

    This is `advance_cells`, the environment's own update, row by row.
    """
    rows_fuel, rows_intensity = np.atleast_2d(fuel), np.atleast_2d(intensity)
    rows_draws = np.atleast_2d(draws)
    rows_suppression = (np.zeros_like(rows_fuel) if suppression is None
                        else np.broadcast_to(suppression, rows_fuel.shape))
    new_fuel, new_intensity = np.empty_like(rows_fuel), np.empty_like(rows_fuel)
    heat = np.empty(rows_fuel.shape[1])
    constants = update_constants(params, dt)
    kernel = fire_grid.kernel
    for r in range(rows_fuel.shape[0]):
        advance_cells(rows_fuel[r], rows_intensity[r], kernel.indptr, kernel.indices, kernel.data, rows_draws[r],
                      rows_suppression[r], constants, new_fuel[r], new_intensity[r], heat, fire_grid.building_of_cell)
    return new_fuel.reshape(np.shape(fuel)), new_intensity.reshape(np.shape(fuel))


def update_constants(params: FireParams, dt: float) -> np.ndarray:
    """The fire's parameters as the compiled update takes them."""
    return np.array([params.growth * dt, params.burn_rate, params.ignition, dt, params.ignition_intensity])


@njit(cache=True, nogil=True)
def advance_cells(fuel, intensity, indptr, indices, weights, draws, suppression, constants, new_fuel,
                  new_intensity, heat, building_of_cell):  # pragma: no cover - compiled
    """One fire update of n cells, from the previous state at once, into new_fuel and new_intensity.

    Heat is gathered from the burning cells only (the kernel is symmetric, so row j holds what
    cell j sends), in increasing j for every receiving cell: the same sum, term by term, as the
    full sparse product, at a cost that follows the fire rather than the town.

    Heat is read only where a cell may ignite (unburnt, with fuel), so a burning cell sends
    none when no cell of its row may: its row's cells lie in a run of buildings (cells come
    grouped by building, `building_of_cell` never decreasing, and a row is in increasing cell
    order), and a run holding no such cell is seen at once from running counts per building.
    Most of a big fire's cells are inside it; skipping them leaves every heat that is read the
    same sum, term by term (the heat elsewhere is left partial: `heat` is work space). A small
    fire (under an eighth of the cells) is not searched: finding its inside costs more than it saves.
    """
    n = fuel.size
    heat[:n] = 0.0
    lit = 0
    for i in range(n):  # a reduction alone, so that it vectorises
        lit += intensity[i] > 0.0
    if lit * _SKIP_FROM < n:  # a small fire: too few cells inside it to pay for finding them
        for j in range(n):
            level = intensity[j]
            if level > 0.0:
                for k in range(indptr[j], indptr[j + 1]):
                    heat[indices[k]] += weights[k] * level
    else:
        _send_heat_from_the_edges(fuel, intensity, indptr, indices, weights, heat, building_of_cell)
    maybe = 0
    for i in range(n):
        new_fuel[i], new_intensity[i], ignitable = _burn_cell(fuel[i], intensity[i], heat[i], draws[i],
                                                              suppression[i], constants)
        maybe += np.int64(ignitable)
    if maybe:
        for i in range(n):
            if _ignites(fuel[i], intensity[i], heat[i], draws[i], constants):
                new_intensity[i] = constants[4]


_SKIP_FROM = 8  # burning cells, as a share of all (1/8), from which a fire's inside is skipped


@njit(cache=True, nogil=True)
def _send_heat_from_the_edges(fuel, intensity, indptr, indices, weights, heat,
                              building_of_cell):  # pragma: no cover - compiled
    """The heat of `advance_cells` from the burning cells with a cell that may ignite in the run
    of buildings their kernel row spans (the others' heat is never read)."""
    n = fuel.size
    n_buildings = building_of_cell[n - 1] + 1 if n else 0
    open_before = np.zeros(n_buildings + 1, dtype=np.int64)  # cells that may ignite in buildings < b
    for i in range(n):
        if not intensity[i] > 0.0 and fuel[i] > 0.0:
            open_before[building_of_cell[i] + 1] += 1
    for b in range(n_buildings):
        open_before[b + 1] += open_before[b]
    for j in range(n):
        level = intensity[j]
        if level > 0.0 and indptr[j + 1] > indptr[j]:
            first, last = building_of_cell[indices[indptr[j]]], building_of_cell[indices[indptr[j + 1] - 1]]
            if open_before[last + 1] > open_before[first]:
                for k in range(indptr[j], indptr[j + 1]):
                    heat[indices[k]] += weights[k] * level


@njit(cache=True, nogil=True)
def advance_futures(fuel, intensity, indptr, indices, weights, draws, sample_of, crews, building_of_cell, per_crew,
                    constants, new_fuel, new_intensity, heat, lit, hottest, next_hottest):  # pragma: no cover
    """`advance_cells` for R futures in lockstep: fuel, intensity, new_fuel, new_intensity and the
    work space heat are (n, R), a future per column.

    Future r takes its ignition numbers from draws[sample_of[r]] ((S, n): the futures of one
    sample share them) and cell i loses crews[building_of_cell[i], r] * per_crew intensity per
    second. lit (R, B) is set to whether each building burns in each future after the step;
    returns whether anything burns in any. hottest (n,) is each cell's highest intensity over
    the futures (`hottest_of(intensity)`); next_hottest receives the same of the new intensity,
    for the next step (one pass fewer over the futures).

    Heat matters only to a cell that may ignite, so it is gathered only there: first an upper
    bound per cell, the heat every cell burning in some future sends at its highest intensity
    over the futures (one pass, not one per future); a cell whose draw fails the ignition test
    even at that bound cannot ignite (rounding is monotone, so the exact heat is never above it).
    The others gather their exact heat from their kernel row, in increasing cells, the terms
    from cells not burning being exact zeros: each column is, bit for bit, what
    `advance_cells` computes for it alone.
    """
    n, rows = fuel.shape
    most = _heat_bound(hottest, indptr, indices, weights)
    lit[:, :] = False
    burns = np.zeros(rows, dtype=np.bool_)  # the current building's cells burn in future r
    current, any_lit = -1, False
    for i in range(n):
        b = building_of_cell[i]
        if b != current:  # cells come grouped by building: lit is written (or-ed) once a building
            _flush(lit, current, burns)
            current = b
        if hottest[i] == 0.0 and most[i] == 0.0:  # burns nowhere and no heat reaches it: nothing changes
            new_fuel[i] = fuel[i]
            new_intensity[i] = 0.0
            next_hottest[i] = 0.0
            continue
        crew, before, level, after = crews[b], fuel[i], intensity[i], new_intensity[i]
        for r in range(rows):  # branch-free, so it vectorises
            new_fuel[i, r], after[r], _ = _burn_cell(before[r], level[r], 0.0, 0.0, crew[r] * per_crew, constants)
        bound = constants[2] * most[i] * constants[3]  # the hazard at the bound, as _burn_cell computes it
        gathered = False
        for r in range(rows):
            draw = draws[sample_of[r], i]
            if draw < bound and not level[r] > 0.0 and before[r] > 0.0:
                if not gathered:  # the kernel is symmetric: row i is what i receives
                    _gather(heat, i, intensity, indptr, indices, weights)
                    gathered = True
                if _ignites(before[r], level[r], heat[i, r], draw, constants):
                    after[r] = constants[4]
        top = 0.0
        for r in range(rows):
            top = max(top, after[r])
            burns[r] = burns[r] or after[r] > 0.0
        next_hottest[i] = top
        any_lit = any_lit or top > 0.0
    _flush(lit, current, burns)
    return any_lit


@njit(cache=True, nogil=True, inline="always")
def _heat_bound(hottest, indptr, indices, weights):  # pragma: no cover - compiled
    """(n,) the heat each cell would receive were every cell at its hottest over the futures."""
    most = np.zeros(hottest.size)
    for j in range(hottest.size):
        level = hottest[j]
        if level > 0.0:
            for k in range(indptr[j], indptr[j + 1]):
                most[indices[k]] += weights[k] * level
    return most


@njit(cache=True, nogil=True, inline="always")
def _gather(heat, i, intensity, indptr, indices, weights):  # pragma: no cover - compiled
    """heat[i, q] = sum over row i of the kernel of weight * intensity[source, q], the terms added
    in order (four at a time: a pass over the futures per four sources, not per source)."""
    received, rows = heat[i], intensity.shape[1]
    for q in range(rows):
        received[q] = 0.0
    k, end = indptr[i], indptr[i + 1]
    while k + 3 < end:
        w0, w1, w2, w3 = weights[k], weights[k + 1], weights[k + 2], weights[k + 3]
        s0, s1, s2, s3 = indices[k], indices[k + 1], indices[k + 2], indices[k + 3]
        for q in range(rows):
            received[q] = (((received[q] + w0 * intensity[s0, q]) + w1 * intensity[s1, q])
                           + w2 * intensity[s2, q]) + w3 * intensity[s3, q]
        k += 4
    while k < end:
        weight, source = weights[k], indices[k]
        for q in range(rows):
            received[q] += weight * intensity[source, q]
        k += 1


@njit(cache=True, nogil=True, inline="always")
def _flush(lit, building, burns):  # pragma: no cover - compiled
    """lit[:, building] |= burns, then burns cleared (for the next building's cells)."""
    if building >= 0:
        for r in range(burns.size):
            lit[r, building] = lit[r, building] or burns[r]
            burns[r] = False


@njit(cache=True, nogil=True)
def hottest_of(intensity):  # pragma: no cover - compiled
    """(n,) each cell's highest intensity over the futures (the columns of (n, R) `intensity`)."""
    n, rows = intensity.shape
    out = np.zeros(n)
    for j in range(n):
        level = 0.0
        for r in range(rows):
            level = max(level, intensity[j, r])
        out[j] = level
    return out


@njit(cache=True, nogil=True, inline="always")
def _burn_cell(fuel, level, heat, draw, suppression, constants):  # pragma: no cover - compiled
    """(fuel, intensity) of one cell after dt before ignition (growth less suppression, burning
    fuel), and whether it may ignite: a cell with fuel, not burning, whose draw is below its
    hazard h (1 - exp(-h) < h and expm1 is faithfully rounded, so any other draw fails the
    test). Branch-free, the tests combined bitwise (intensities are never NaN, so not
    burning is level <= 0), so that a loop over cells vectorises: some five times faster."""
    growth_dt, burn_rate, ignition, dt = constants[0], constants[1], constants[2], constants[3]
    burning = level > 0.0
    grown = min(level + growth_dt, 1.0) - suppression * dt
    left = fuel - burn_rate * level * dt
    spent = left <= 0.0
    after = grown if burning else 0.0
    after = 0.0 if spent | (after < 0.0) else after
    ignitable = (level <= 0.0) & (fuel > 0.0) & (draw < ignition * heat * dt)
    return (0.0 if spent else left), after, ignitable


@njit(cache=True, nogil=True, inline="always")
def _ignites(fuel, level, heat, draw, constants):  # pragma: no cover - compiled
    """The ignition test: an unburnt cell with fuel catches with probability 1 - exp(-h). The
    cheap test first, bitwise (one branch, rarely taken, before the expm1)."""
    hazard = constants[2] * heat * constants[3]
    return ((level <= 0.0) & (fuel > 0.0) & (draw < hazard)) and draw < -math.expm1(-hazard)


def aftershocks(state: FireState, fire_grid: FireGrid, params: FireParams, rng: np.random.Generator,
                dt: float = 1.0) -> tuple[FireState, np.ndarray]:
    """Ignite where this tick's aftershocks strike; returns the new state and the struck buildings.

    The strike positions are drawn whatever the state, so two runs sharing the aftershock
    stream meet the same aftershocks; a strike on a burnt or burning cell does nothing.
    """
    count = rng.poisson(params.aftershock_rate * dt)
    if count == 0:
        return state, np.empty(0, dtype=np.int64)
    buildings = rng.integers(fire_grid.n_buildings, size=count)
    offsets = (rng.random(count) * fire_grid.cell_count[buildings]).astype(np.int64)
    cells = fire_grid.first_cell[buildings] + offsets
    takes = (state.fuel[cells] > 0.0) & (state.intensity[cells] == 0.0)
    if not takes.any():
        return state, np.empty(0, dtype=np.int64)
    intensity = state.intensity.copy()
    intensity[cells[takes]] = params.ignition_intensity
    return replace(state, intensity=intensity), np.unique(buildings[takes])


def building_health(state: FireState, fire_grid: FireGrid) -> np.ndarray:
    return np.bincount(fire_grid.building_of_cell, state.fuel, fire_grid.n_buildings) / fire_grid.cell_count


def building_burning(state: FireState, fire_grid: FireGrid) -> np.ndarray:
    return np.bincount(fire_grid.building_of_cell, state.intensity > 0.0, fire_grid.n_buildings) > 0
