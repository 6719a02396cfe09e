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

from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial import cKDTree

from firesim.grid import FREE, Grid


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
    kernel: object  # scipy.sparse CSR (n, n): heat weight from cell j to cell i, zero diagonal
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
    centres = grid.centres(cell_index)
    tree = cKDTree(centres)
    pairs = tree.sparse_distance_matrix(tree, params.kernel_radius, output_type="coo_matrix")
    keep = pairs.row != pairs.col
    weights = np.exp(-pairs.data[keep] / params.kernel_length)
    kernel = sparse.csr_matrix((weights, (pairs.row[keep], pairs.col[keep])), shape=(len(cell_index),) * 2)
    return FireGrid(cell_index, building_of_cell, first_cell, cell_count, kernel, grid.shape)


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
    fuel, intensity = advance(state.fuel, state.intensity, fire_grid.kernel, params, draws, suppression, dt)
    return FireState(fuel, intensity)


def advance(fuel: np.ndarray, intensity: np.ndarray, kernel, params: FireParams, draws: np.ndarray,
            suppression: np.ndarray | None = None, dt: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The fire's update on arrays, from the previous state at once: (n,) cells of one episode, or
    (batch, n) for many futures or episodes in lockstep (the expert's rollouts). kernel: (n, n)
    sparse heat weights; draws: uniform numbers of the ignition test, the shape of `fuel`.

    Each row of a batch is computed exactly as that row alone would be (the sparse product
    accumulates every column in the same order), so a rollout and the environment agree draw
    for draw.
    """
    burning = intensity > 0.0
    heat = kernel @ intensity if intensity.ndim == 1 else (kernel @ intensity.T).T
    grown = np.minimum(intensity + params.growth * dt, 1.0)
    if suppression is not None:
        grown -= suppression * dt
    new_intensity = np.where(burning, grown, 0.0)
    new_fuel = fuel - params.burn_rate * intensity * dt
    spent = new_fuel <= 0.0
    new_fuel[spent] = 0.0
    new_intensity[spent | (new_intensity < 0.0)] = 0.0
    hazard = params.ignition * heat * dt
    ignites = ~burning & (fuel > 0.0) & (draws < -np.expm1(-hazard))
    new_intensity[ignites] = params.ignition_intensity
    return new_fuel, new_intensity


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
