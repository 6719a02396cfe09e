"""The fire domain's environment core (DESIGN §2): a state value and `step(layout, state, targets)
-> state`, for a batch of episodes in lockstep.

One tick, for every episode of the batch at once, from top to bottom of `step`:
targets -> bodies move down their navigation fields (pymunk, `substeps` steps) -> crews at
work -> fire update (suppression, heat, ignition) -> aftershocks -> health and burning.

The core knows nothing of policies: controllers (`firesim.control.market`, `firesim.control.expert`)
map a state to targets. A batch may mix worlds and seeds; each of its episodes is, bit for
bit, the episode run alone (a batch of one): every episode has its own random streams and
its own pymunk space, and the compiled kernels treat each episode's slice of the arrays on
its own.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numba import njit

from firesim.core import chipmunk, streams, threads
from firesim.core import fire as firemodel
from firesim.core.features import WorldGeometry, world_geometry
from firesim.core.navigation import NavigationFields, centre_of, next_waypoint
from firesim.core.physics import ResponderPhysics, handles, static_pieces
from firesim.core.tick_context import DecisionContext, TickContext, make_tick_context
from firesim.world.grid import DEFAULT_CELL, Grid, cell_of, rasterise
from firesim.world.town import World, WorldError, measure
from market import UNASSIGNED
from market.sums import numpy_sum


@dataclass(frozen=True)
class SimConfig:
    n_agents: int = 3
    ticks: int = 500
    dt: float = 1.0  # seconds per tick
    substeps: int = 2  # physics steps per tick (0.5 s each moves an agent at most 2 m, half a thin wall)
    cell: float = DEFAULT_CELL  # metres per grid cell
    agent_speed: float = 4.0  # metres per second
    agent_radius: float = 0.6  # metres
    reach: float = 3.0  # metres from a wall within which a responder works on the building
    fire_reward: float = 1000.0  # seconds of travel that putting out any fire is worth
    fire: firemodel.FireParams = field(default_factory=firemodel.FireParams)


@dataclass(frozen=True)
class EpisodeSeeds:
    """Independent streams for the world, the aftershocks and the fire's per-cell draws."""

    world: np.random.Generator
    aftershocks: np.random.Generator
    fire: np.random.Generator

    @staticmethod
    def from_seed(seed: int | np.random.SeedSequence) -> EpisodeSeeds:
        sequence = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
        world, after, fire = (np.random.default_rng(s) for s in sequence.spawn(3))
        return EpisodeSeeds(world, after, fire)


class WorldModel:
    """What never changes in a world: its grid, heat kernel, navigation fields, geometry and walls.

    Built once per world and shared by every episode in it (both policies of a paired trial,
    every scene of a demonstration file).
    """

    def __init__(self, world: World, config: SimConfig) -> None:
        self.world, self.config = world, config
        measure(world.buildings)  # their areas, centroids and radii at once
        self.grid: Grid = rasterise(world, config.cell, config.agent_radius, config.reach)
        centroids = np.array([b.centroid for b in world.buildings])
        radii = np.array([b.radius for b in world.buildings])
        # The fields (the most work) are computed on the pool while this thread builds the rest.
        self.navigation = NavigationFields(self.grid, centroids, radii, wait=False)
        self.fire_grid = firemodel.build_fire_grid(self.grid, config.fire)
        self.geometry: WorldGeometry = world_geometry(world)
        self.sizes = np.array([b.area for b in world.buildings])
        self.pieces = static_pieces(world)
        index = world.building_index()
        self.first_fires = np.array([index[f] for f in world.fires], dtype=np.int64)
        self._starts: dict[int, np.ndarray] = {}
        self.navigation.wait()

    def starts(self, n_agents: int) -> np.ndarray:
        """Where n responders start: the world's own starts, else abreast at the station, each
        snapped to a distinct passable cell (agents must not start in walls)."""
        if n_agents not in self._starts:
            world = self.world
            if world.agent_starts is not None and len(world.agent_starts) >= n_agents:
                wanted = world.agent_starts[:n_agents]
            else:
                spread = (np.arange(n_agents) - (n_agents - 1) / 2.0) * 2.5 * self.config.agent_radius * 2
                wanted = world.station_point() + np.column_stack([spread, np.zeros(n_agents)])
            self._starts[n_agents] = self._nearest_free(np.asarray(wanted, dtype=float))
        return self._starts[n_agents]

    def _nearest_free(self, points: np.ndarray) -> np.ndarray:
        passable = self.grid.passable.ravel()
        free_count = int(passable.sum())
        if free_count < len(points):
            raise WorldError(f"the world has room for {free_count} responders (free cells clear of every wall), "
                             f"not {len(points)}")
        open_cells = passable.copy()
        rows, cols = self.grid.shape
        snapped = []
        for p in points:
            choice = _nearest_open_cell(float(p[0]), float(p[1]), open_cells, rows, cols, float(self.grid.cell))
            if choice < 0:
                raise WorldError("the world has no free cell left for a responder")
            open_cells[choice] = False
            centre = self.grid.centres(np.array([choice]))[0]
            inside_cell = np.abs(p - centre).max() < self.grid.cell / 2
            snapped.append(p if inside_cell else centre)
        return np.array(snapped, dtype=float)


@njit(cache=True, nogil=True)
def _nearest_open_cell(x, y, open_cells, rows, cols, cell):  # pragma: no cover - compiled
    """The open cell whose centre (as `Grid.centres` places it) is nearest the point (x, y), the
    lowest index among equals, or -1 if none is open: searched in growing windows, as a best
    distance within the window's reach is the global best."""
    row, col = divmod(cell_of(x, y, 1.0 / cell, cols, rows), cols)
    reach = 4
    while True:
        r0, r1 = max(row - reach, 0), min(row + reach + 1, rows)
        c0, c1 = max(col - reach, 0), min(col + reach + 1, cols)
        best, best_d2 = -1, np.inf
        for r in range(r0, r1):  # in increasing index: the first of equals is kept
            for c in range(c0, c1):
                if open_cells[r * cols + c]:
                    cx, cy = centre_of(r * cols + c, cols, cell)
                    dx, dy = cx - x, cy - y
                    d2 = dx * dx + dy * dy
                    if d2 < best_d2:
                        best, best_d2 = r * cols + c, d2
        whole = r0 == 0 and c0 == 0 and r1 == rows and c1 == cols
        margin = (reach - 1) * cell
        if best >= 0 and (whole or best_d2 <= margin * margin):
            return best
        if whole:
            return -1
        reach *= 2


class Arrays(NamedTuple):
    """A batch's static arrays, end to end over its worlds, as the compiled kernels take them.

    Per world w: its buildings are [b_start[w], b_start[w+1]) of the per-building arrays, its
    fire cells [c_start[w], ...) of the per-cell ones, its grid cells [g_start[w], ...); indices
    stored in the arrays (cells, neighbours, buildings) are the world's own, from 0.
    """

    b_start: np.ndarray  # (W+1,) int64
    c_start: np.ndarray  # (W+1,)
    g_start: np.ndarray  # (W+1,)
    k_start: np.ndarray  # (W,) offset of the world's heat-kernel row pointers in k_indptr
    geo_start: np.ndarray  # (W,) offset of the world's row pointers in near_ptr and around_ptr
    cols: np.ndarray  # (W,) grid columns
    cell: np.ndarray  # (W,) metres per cell
    eager: np.ndarray  # (W,) bool: every navigation field computed
    relative_size: np.ndarray  # per building
    first_cell: np.ndarray
    cell_count: np.ndarray
    centroid: np.ndarray  # (B, 2)
    radius: np.ndarray
    field_start: np.ndarray  # offset of the building's navigation field in `fields`, -1 if not computed
    building_of_cell: np.ndarray  # per fire cell
    k_indptr: np.ndarray  # heat kernels (symmetric CSR), row pointers relative to the world's own
    k_indices: np.ndarray
    k_weights: np.ndarray
    k_data_start: np.ndarray  # (W,) offset of the world's indices and weights
    move_mask: np.ndarray  # (G,) uint8 per grid cell: bit k, the k-th move is open (`navigation`)
    nearest_passable: np.ndarray  # (G,)
    step_length: np.ndarray  # (W, 8)
    near_ptr: np.ndarray  # finite gaps between buildings (features.Neighbours), pointers relative to the world's own
    near: np.ndarray
    gap: np.ndarray
    near_start: np.ndarray  # (W,) offset of the world's entries in near and gap
    around_ptr: np.ndarray  # nonzero blur weights, the same way
    around: np.ndarray
    blur: np.ndarray
    around_start: np.ndarray
    fields: np.ndarray  # float32, navigation fields end to end


class Layout:
    """What never changes in a batch: its worlds' static arrays and which world each episode plays.

    Navigation fields of a large (lazily priced) world are added as its episodes need them;
    which fields an episode may use is the episode's own record (`BatchState.asked`), so
    sharing a world never changes an episode.
    """

    def __init__(self, models: Sequence[WorldModel], world_of: Sequence[int] | None = None,
                 arrays: Arrays | None = None) -> None:
        """arrays: the worlds' static arrays already joined (`batch.replaced`), else built here."""
        self.models = list(models)
        if not self.models:
            raise ValueError("a batch needs at least one world")
        self.config = self.models[0].config
        if any(m.config is not self.config and m.config != self.config for m in self.models):
            raise ValueError("every world of a batch must be built with the same settings")
        self.world_of = np.arange(len(self.models)) if world_of is None else np.asarray(world_of, dtype=np.int64)
        self.n_episodes = len(self.world_of)
        # A batch of one world (one episode, a paired trial, a vector env on one town) uses its
        # world's fields in place; a batch of several keeps them end to end in one array.
        self._shares_fields = len(self.models) == 1
        self.arrays = batch_arrays(self.models) if arrays is None else arrays
        self.growth = None  # the buffers `batch.replaced` appends to, when it made this layout
        self._fields_used = self.arrays.fields.size
        # Each episode's rows in the per-building and per-cell state: its world's buildings and cells.
        self.episode_b_start = _starts(np.diff(self.arrays.b_start)[self.world_of])
        self.episode_c_start = _starts(np.diff(self.arrays.c_start)[self.world_of])
        self.all_eager = bool(self.arrays.eager.all())
        self.episodes = np.arange(self.n_episodes)
        # Episodes ticked on each core (`threads`): a thread's start costs more than a small batch's tick.
        self.episode_parts = np.array_split(self.episodes, max(1, min(threads.THREADS, self.n_episodes // 16)))
        self.fire_constants = firemodel.update_constants(self.config.fire, self.config.dt)  # as the kernels take them
        self.aftershock_lambda = self.config.fire.aftershock_rate * self.config.dt  # strikes per episode-tick
        self.poisson_compiled = streams.compiled_poisson(self.aftershock_lambda)  # counted inside the tick
        self._context_key: tuple | None = None
        self._context: TickContext | None = None

    def __getstate__(self) -> dict:
        """A copied or pickled layout makes its own tick context (compiled objects do not pickle)."""
        return dict(self.__dict__, _context_key=None, _context=None)

    def tick_context(self, state: BatchState) -> TickContext | None:
        """What `_tick_job` reads that stays the same from tick to tick (`firesim.core.tick_context`):
        the batch's arrays, its starts, the settings, the addresses of the state's pymunk spaces
        and random generators (which move on with it, the same objects every tick). Made again
        when the arrays change or for another state's streams; None if its spaces cannot be
        stepped from compiled code (`chipmunk`)."""
        key = self._context_key
        if key is None or key[0] is not self.arrays or key[1] is not state.bodies or key[2] is not state.fire_rngs \
                or key[3] is not state.aftershock_rngs:
            config, where = self.config, handles(state.bodies)
            fire, after = streams.streams(state.fire_rngs), streams.streams(state.aftershock_rngs)
            self._context = None if where.spaces is None else make_tick_context(self.arrays, (
                self.world_of, self.episode_c_start, self.episode_b_start, config.agent_speed, config.substeps,
                config.dt / config.substeps, where.spaces, where.bodies, *chipmunk.LAYOUT, config.fire.suppression,
                self.fire_constants, fire.uniform, fire.states, after.next_double, after.states,
                self.poisson_compiled, math.exp(-self.aftershock_lambda), after.next_uint32))
            self._context_key = (self.arrays, state.bodies, state.fire_rngs, state.aftershock_rngs)  # held: ids kept
        return self._context

    def model(self, episode: int) -> WorldModel:
        return self.models[self.world_of[episode]]

    def buildings(self, episode: int) -> slice:
        """The episode's buildings in the per-building state arrays."""
        return slice(int(self.episode_b_start[episode]), int(self.episode_b_start[episode + 1]))

    def cells(self, episode: int) -> slice:
        """The episode's fire cells in the per-cell state arrays."""
        return slice(int(self.episode_c_start[episode]), int(self.episode_c_start[episode + 1]))

    def ask(self, state: BatchState, episode: int, buildings: np.ndarray) -> None:
        """Let the episode use the exact fields of these buildings from now on (large worlds),
        computing those its world does not know yet."""
        asked = state.asked[self.buildings(episode)]
        buildings = np.asarray(buildings, dtype=np.int64)
        new = buildings[~asked[buildings]]
        if not new.size:
            return
        w = int(self.world_of[episode])
        model = self.models[w]
        model.navigation.ensure(new)
        if self._shares_fields:  # the world's array may have grown; fields already in use stay where they were
            self.arrays = self.arrays._replace(fields=model.navigation.fields)
            self.arrays.field_start[new] = model.navigation.field_start[new]
            asked[new] = True
            return
        global_ids = self.arrays.b_start[w] + new
        missing = np.unique(global_ids[self.arrays.field_start[global_ids] < 0])
        n = model.grid.n_cells
        if missing.size:
            fields = self.arrays.fields
            need = self._fields_used + missing.size * n
            if need > fields.size:
                grown = np.empty(max(need, 2 * fields.size), np.float32)
                grown[: self._fields_used] = fields[: self._fields_used]
                self.arrays = self.arrays._replace(fields=grown)
            for g in missing:
                source = model.navigation.field_start[g - self.arrays.b_start[w]]
                self.arrays.fields[self._fields_used:self._fields_used + n] = model.navigation.fields[source:source + n]
                self.arrays.field_start[g] = self._fields_used
                self._fields_used += n
        asked[new] = True


def batch_arrays(models: list[WorldModel], into: dict[str, np.ndarray] | None = None) -> Arrays | None:
    """The static arrays of a batch's worlds, end to end. With `into` (buffers by name, as
    `batch.Growth` keeps them), the arrays of each world's elements are written into the first
    elements of those buffers (their pages already touched: fresh memory is slow to fault in),
    or None where they do not fit. A batch of one world uses its world's fields in place."""
    field_parts = [m.navigation.fields[: m.navigation.known * m.grid.n_cells] for m in models]
    elements = _element_parts(models, field_parts)
    if into is not None and any(sum(len(p) for p in parts) > len(into[name]) for name, parts in elements.items()):
        return None
    joined = {name: _joined(parts, None if into is None else into[name]) for name, parts in elements.items()}
    for name in _INDEX_ARRAYS:
        joined[name] = joined[name].astype(np.int64, copy=False)
    if len(models) == 1 and into is None:
        joined["fields"] = models[0].navigation.fields
    sizes = [m.world.n_buildings for m in models]
    cells = [m.fire_grid.n_cells for m in models]
    kernels = [m.fire_grid.kernel for m in models]
    navs = [m.navigation for m in models]
    return Arrays(
        b_start=_starts(sizes), c_start=_starts(cells), g_start=_starts([m.grid.n_cells for m in models]),
        k_start=_starts([n + 1 for n in cells])[:-1],
        geo_start=_starts([n + 1 for n in sizes])[:-1],
        cols=np.array([m.grid.shape[1] for m in models], dtype=np.int64),
        cell=np.array([m.grid.cell for m in models], dtype=np.float64),
        eager=np.array([nav.eager for nav in navs], dtype=np.bool_),
        k_data_start=_starts([k.nnz for k in kernels])[:-1],
        step_length=np.stack([nav.step_length for nav in navs]),
        near_start=_starts([m.geometry.near.indices.size for m in models])[:-1],
        around_start=_starts([m.geometry.around.indices.size for m in models])[:-1],
        **joined,
    )


# Arrays per element kept as int64, whatever integer type their worlds' parts come in.
_INDEX_ARRAYS = ("first_cell", "cell_count", "field_start", "building_of_cell", "k_indptr", "k_indices",
                 "nearest_passable")


def _element_parts(models: list[WorldModel], field_parts: list[np.ndarray]) -> dict[str, list[np.ndarray]]:
    """Each world's part of every array per element (building, cell, grid cell, kernel entry...)."""
    field_offset = _starts([p.size for p in field_parts])[:-1]
    navs = [m.navigation for m in models]
    kernels = [m.fire_grid.kernel for m in models]
    return {
        "relative_size": [m.geometry.relative_size for m in models],
        "first_cell": [m.fire_grid.first_cell for m in models],
        "cell_count": [m.fire_grid.cell_count for m in models],
        "centroid": [nav.centroids.reshape(-1, 2) for nav in navs],
        "radius": [nav.radii for nav in navs],
        "field_start": [np.where(nav.field_start >= 0, nav.field_start + offset, -1)
                        for nav, offset in zip(navs, field_offset, strict=True)],
        "building_of_cell": [m.fire_grid.building_of_cell for m in models],
        "k_indptr": [k.indptr for k in kernels],
        "k_indices": [k.indices for k in kernels],
        "k_weights": [k.data for k in kernels],
        "move_mask": [nav.move_mask for nav in navs],
        "nearest_passable": [nav.nearest_passable for nav in navs],
        "near_ptr": [m.geometry.near.indptr for m in models],
        "near": [m.geometry.near.indices for m in models],
        "gap": [m.geometry.near.values for m in models],
        "around_ptr": [m.geometry.around.indptr for m in models],
        "around": [m.geometry.around.indices for m in models],
        "blur": [m.geometry.around.values for m in models],
        "fields": field_parts,
    }


@dataclass(frozen=True)
class BatchState:
    """The state of every episode of a batch after `tick` ticks.

    Arrays of the fire are per cell and of the buildings per building, each episode's slice
    given by `Layout.cells` and `Layout.buildings`; those of the responders are (episodes,
    agents). A state is a value except for its streams (random generators and pymunk spaces),
    which move on with it: step a state once, or `copy()` it first to branch.
    """

    tick: int
    fuel: np.ndarray
    intensity: np.ndarray
    health: np.ndarray
    burning: np.ndarray
    positions: np.ndarray  # (E, A, 2) metres
    targets: np.ndarray  # (E, A) building each responder heads for, or -1
    working: np.ndarray  # (E, A) on the working ring of its (burning) target
    resting: np.ndarray  # (E,) the episode's pymunk space is at a fixed point (bodies stood still, did not move)
    asked: np.ndarray  # per building: the episode prices it by its exact field (always, in small worlds)
    previous_burning: np.ndarray  # before the last tick, for its events
    previous_health: np.ndarray
    previous_targets: np.ndarray
    struck: tuple[np.ndarray, ...]  # per episode, buildings struck by the last tick's aftershocks
    fire_rngs: tuple[np.random.Generator, ...]
    aftershock_rngs: tuple[np.random.Generator, ...]
    bodies: tuple[ResponderPhysics, ...]

    def ticked(self, fuel: np.ndarray, intensity: np.ndarray, health: np.ndarray, burning: np.ndarray,
               positions: np.ndarray, targets: np.ndarray, working: np.ndarray, resting: np.ndarray,
               struck: tuple[np.ndarray, ...]) -> BatchState:
        """The next tick's state from this one, made every tick (without `dataclasses.replace`'s checks)."""
        state = object.__new__(BatchState)
        object.__setattr__(state, "__dict__", {
            "tick": self.tick + 1, "fuel": fuel, "intensity": intensity, "health": health, "burning": burning,
            "positions": positions, "targets": targets, "working": working, "resting": resting, "asked": self.asked,
            "previous_burning": self.burning, "previous_health": self.health, "previous_targets": self.targets,
            "struck": struck, "fire_rngs": self.fire_rngs, "aftershock_rngs": self.aftershock_rngs,
            "bodies": self.bodies})
        return state

    def copy(self) -> BatchState:
        """An independent state to branch from (generators and pymunk spaces copied)."""
        import copy

        return copy.deepcopy(self)


def reset(layout: Layout, seeds: Sequence[int | np.random.SeedSequence]) -> BatchState:
    """The first state of every episode: episode e plays world `layout.world_of[e]` with the
    fire and aftershock streams of `seeds[e]` (the streams `firesim run --seed` uses)."""
    if len(seeds) != layout.n_episodes:
        raise ValueError(f"expected {layout.n_episodes} seeds, one per episode, got {len(seeds)}")
    config = layout.config
    streams = [EpisodeSeeds.from_seed(s) for s in seeds]
    fuel, intensity, asked, bodies, positions = [], [], [], [], []
    for e in range(layout.n_episodes):
        model = layout.model(e)
        first = firemodel.initial_state(model.fire_grid, model.first_fires, config.fire)
        fuel.append(first.fuel)
        intensity.append(first.intensity)
        asked.append(np.full(model.world.n_buildings, model.navigation.eager))
        starts = model.starts(config.n_agents)
        body = ResponderPhysics(model.world, starts, config.agent_radius, model.pieces)
        bodies.append(body)
        positions.append(body.positions())
    fuel_all, intensity_all = _joined(fuel), _joined(intensity)
    health, burning = _buildings_of(layout, fuel_all, intensity_all)
    none = np.empty(0, dtype=np.int64)
    targets = np.full((layout.n_episodes, config.n_agents), UNASSIGNED, dtype=np.int64)
    return BatchState(0, fuel_all, intensity_all, health, burning, np.stack(positions).reshape(-1, config.n_agents, 2),
                      targets, np.zeros(targets.shape, dtype=bool), np.zeros(layout.n_episodes, dtype=bool),
                      _joined(asked), np.zeros_like(burning),
                      health, targets, (none,) * layout.n_episodes, tuple(s.fire for s in streams),
                      tuple(s.aftershocks for s in streams), tuple(bodies))


def step(layout: Layout, state: BatchState, targets: np.ndarray) -> BatchState:
    """Advance every episode one tick with these targets ((episodes, agents) building indices, -1 for none)."""
    arrays = layout.arrays
    targets = np.asarray(targets, dtype=np.int64).reshape(state.targets.shape)
    # In a large world a responder with no fire to fight waits where it is: walking it to the
    # nearest intact building would cost a navigation field over the whole town.
    heading = targets != UNASSIGNED
    if not layout.all_eager:
        for e in np.flatnonzero(~arrays.eager[layout.world_of]):
            heading[e] &= state.burning[layout.buildings(e)][np.maximum(targets[e], 0)]
            layout.ask(state, e, targets[e][heading[e]])
    if layout.tick_context(state) is None:
        return _step_through_pymunk(layout, state, targets, heading)
    return step_compiled(layout, state, _tick_job, (), targets, heading)


def step_compiled(layout: Layout, state: BatchState, kernel, leading: tuple, targets: np.ndarray,
                  heading: np.ndarray, context: TickContext | DecisionContext | None = None) -> BatchState:
    """The tick compiled: kernel(*leading, *job) for each part of the episodes, on the cores
    (`threads`), where a job is `_tick_job`'s arguments (`tick_jobs`). The kernel is `_tick_job`
    or a compiled caller of it that fills `targets` and `heading` first (the market's decision)
    and returns `_tick_job`'s count. `context`: what the job holds in the tick context's place,
    the layout's `tick_context(state)` by default (the market's `DecisionContext` holds it)."""
    jobs, outputs = tick_jobs(layout, state, targets, heading, leading, context)
    strikes = threads.run_all(kernel, jobs)
    if layout.poisson_compiled:
        return next_state(layout, state, targets, outputs, any(strikes), False)
    outputs.counts[:] = streams.poisson_counts(state.aftershock_rngs, layout.aftershock_lambda)
    return next_state(layout, state, targets, outputs, False, True)


class TickOutputs(NamedTuple):
    """What the compiled tick writes: the next state's arrays, each episode's aftershock count
    left for Python to strike (none where the tick counted them: it strikes them itself) and
    the buildings its strikes set burning."""

    fuel: np.ndarray
    intensity: np.ndarray
    health: np.ndarray
    burning: np.ndarray
    positions: np.ndarray
    working: np.ndarray
    resting: np.ndarray
    counts: np.ndarray
    struck: np.ndarray


def tick_jobs(layout: Layout, state: BatchState, targets: np.ndarray, heading: np.ndarray, leading: tuple = (),
              context: TickContext | DecisionContext | None = None) -> tuple[list[tuple], TickOutputs]:
    """The arguments of `_tick_job` for each part of the episodes (`Layout.episode_parts`),
    after `leading` (a caller's own), and the arrays it writes. `targets` and `heading` are
    read when the tick runs, so a compiled caller may fill them first (the market's
    `_decide_and_tick`).

    A job is the layout's `tick_context` (what stays the same from tick to tick, typed by numba
    as one object; or `context`, which holds it) and a plain tuple of what the tick reads and
    writes (numba types a tuple's items in a third of the time of as many arguments)."""
    n_cells, n_buildings = state.fuel.size, state.health.size
    fuel, intensity, health, burning = (np.empty(n_cells), np.empty(n_cells), np.empty(n_buildings),
                                        np.empty(n_buildings, dtype=np.bool_))
    positions, working, resting = state.positions.copy(), np.empty(targets.shape, dtype=np.bool_), state.resting.copy()
    counts, struck = np.zeros(layout.n_episodes, dtype=np.int64), np.zeros(n_buildings, dtype=np.bool_)
    outputs = TickOutputs(fuel, intensity, health, burning, positions, working, resting, counts, struck)
    changing = (positions, targets, heading, resting, state.fuel, state.intensity, working, fuel, intensity, health,
                burning, counts, struck)
    if context is None:
        context = layout.tick_context(state)
    return [(*leading, context, (part, *changing)) for part in layout.episode_parts], outputs


@njit(cache=True, nogil=True)
def decision_inputs(context, changing):  # pragma: no cover - compiled
    """What a compiled decision inside the tick reads from a job (`tick_jobs`): the arrays,
    world_of, episode_b_start, the episodes, the responders' positions (before they move) and
    speed, and the targets and heading it is to write."""
    statics = context.statics
    return (context.arrays, statics[0], statics[2], changing[0], changing[1], statics[3], changing[2], changing[3])


@njit(cache=True, nogil=True)
def _tick_job(context, changing):  # pragma: no cover - compiled
    """`_tick` on a job of `tick_jobs`; returns how many aftershocks it struck (none: `struck`
    is untouched, and Python need not look at it), `counts` left saying how many each episode drew."""
    (world_of, episode_c_start, episode_b_start, speed, substeps, sub_dt, spaces, bodies, position_at, velocity_at,
     space_step, suppression, constants, fire_next, fire_states, after_next, after_states, draw_counts,
     limit, after_next32) = context.statics
    (episodes, positions, targets, heading, resting, fuel, intensity, working, new_fuel, new_intensity, health, burning,
     counts, struck) = changing
    velocities, arrived = np.empty(positions.shape), np.zeros(targets.shape, dtype=np.bool_)  # work space
    draws = np.empty(fuel.size)  # the episodes' slices are drawn into
    _tick(context.arrays, world_of, positions, targets, heading, speed, velocities, arrived, resting, substeps,
          sub_dt, spaces, bodies, position_at, velocity_at, space_step, episode_c_start, episode_b_start, episodes,
          fuel, intensity, draws, working, suppression, constants, new_fuel, new_intensity, health, burning,
          fire_next, fire_states, after_next, after_states, draw_counts, limit, counts)
    strikes = 0
    if draw_counts:
        for e in episodes:
            if counts[e]:
                _strike(context.arrays, world_of, episode_c_start, episode_b_start, e, counts[e], after_next32[e],
                        after_next[e], after_states[e], constants[4], new_fuel, new_intensity, burning, struck)
                strikes += counts[e]
    return strikes


@njit(cache=True, nogil=True)
def _strike(arrays, world_of, episode_c_start, episode_b_start, e, count, next_uint32, next_double, state, ignition,
            fuel, intensity, burning, struck):  # pragma: no cover - compiled
    """Episode e's `count` aftershocks struck as `_aftershocks` strikes them, number for number
    from its stream: every strike's building (`Generator.integers`), then every strike's cell
    in it, each taking where it finds fuel and no fire (all tested before any ignites)."""
    w, b0, c0 = world_of[e], episode_b_start[e], episode_c_start[e]
    wb0 = arrays.b_start[w]
    buildings, cells = np.empty(count, dtype=np.int64), np.empty(count, dtype=np.int64)
    for k in range(count):
        buildings[k] = streams.bounded_one(next_uint32, state, episode_b_start[e + 1] - b0)
    for k in range(count):
        b = buildings[k]
        offset = np.int64(streams.call_next_double(next_double, state) * arrays.cell_count[wb0 + b])
        cells[k] = c0 + arrays.first_cell[wb0 + b] + offset
    takes = np.empty(count, dtype=np.bool_)
    for k in range(count):
        takes[k] = fuel[cells[k]] > 0.0 and intensity[cells[k]] == 0.0
    for k in range(count):
        if takes[k]:
            intensity[cells[k]] = ignition
            burning[b0 + buildings[k]] = True  # fuel is untouched, so health is too
            struck[b0 + buildings[k]] = True


def next_state(layout: Layout, state: BatchState, targets: np.ndarray, outputs: TickOutputs, struck_in_tick: bool,
               counted: bool) -> BatchState:
    """The state after the tick that wrote `outputs`: its aftershocks struck, the rest carried
    on. `struck_in_tick`: whether the tick struck any itself (marked in `outputs.struck`, the
    episodes that drew strikes in `outputs.counts`); `counted`: whether it left counts for
    Python to strike (`outputs.counts`)."""
    struck = (_NONE,) * layout.n_episodes
    counts = outputs.counts
    if struck_in_tick:  # a strike or two among all the episodes: only theirs are looked at
        hit = list(struck)
        for e in np.flatnonzero(counts).tolist():
            hit[e] = np.flatnonzero(outputs.struck[layout.buildings(e)])
        struck = tuple(hit)
    if counted and np.count_nonzero(counts):  # (a tenth of the time of counts.any() on a small array)
        hit = list(struck)
        for e in np.flatnonzero(counts):
            hit[e] = _aftershocks(layout, e, int(counts[e]), state.aftershock_rngs[e], outputs.fuel,
                                  outputs.intensity, outputs.burning)
        struck = tuple(hit)
    return state.ticked(outputs.fuel, outputs.intensity, outputs.health, outputs.burning, outputs.positions, targets,
                        outputs.working, outputs.resting, struck)


_NONE = np.empty(0, dtype=np.int64)  # no building struck (never written: every struck array is fresh)


def _step_through_pymunk(layout: Layout, state: BatchState, targets: np.ndarray, heading: np.ndarray) -> BatchState:
    """`step` where the spaces cannot be stepped from compiled code: the same tick, the spaces
    stepped through pymunk's API between compiled steering and the compiled fire."""
    config, arrays = layout.config, layout.arrays
    n_cells, n_buildings = state.fuel.size, state.health.size
    draws = np.empty(n_cells)
    streams.uniform_into(state.fire_rngs, layout.episode_c_start, draws)
    positions = state.positions.copy()
    velocities, arrived = np.empty(positions.shape), np.zeros(targets.shape, dtype=bool)
    resting = _move_through_pymunk(layout, arrays, state.bodies, positions, targets, heading, velocities, arrived,
                                   state.resting.copy())
    outputs = TickOutputs(np.empty(n_cells), np.empty(n_cells), np.empty(n_buildings),
                          np.empty(n_buildings, dtype=np.bool_), positions, heading & arrived, resting,
                          np.zeros(layout.n_episodes, dtype=np.int64), np.zeros(n_buildings, dtype=np.bool_))
    _burn(arrays, layout.world_of, layout.episode_c_start, layout.episode_b_start, layout.episodes, state.fuel,
          state.intensity, draws, targets, outputs.working, config.fire.suppression, layout.fire_constants,
          outputs.fuel, outputs.intensity, outputs.health, outputs.burning)
    outputs.counts[:] = streams.poisson_counts(state.aftershock_rngs, layout.aftershock_lambda)
    return next_state(layout, state, targets, outputs, False, True)


def _move_through_pymunk(layout: Layout, arrays: Arrays, bodies: tuple[ResponderPhysics, ...], positions: np.ndarray,
                         targets: np.ndarray, heading: np.ndarray, velocities: np.ndarray, arrived: np.ndarray,
                         resting: np.ndarray) -> np.ndarray:
    """`_move`, stepping each space through pymunk's API (where `chipmunk` cannot); returns `resting`."""
    config = layout.config
    for _ in range(config.substeps):
        _steer(arrays, layout.world_of, layout.episodes, positions, targets, heading, config.agent_speed, velocities,
               arrived)
        still = ~velocities.any(axis=(1, 2))
        before = positions.copy()
        for e in np.flatnonzero(~(still & resting)):
            positions[e] = bodies[e].step(velocities[e], config.dt / config.substeps)
        resting = still & (resting | (positions == before).all(axis=(1, 2)))
    return resting


@njit(cache=True, nogil=True)
def _tick(arrays, world_of, positions, targets, heading, speed, velocities, arrived, resting, substeps, sub_dt,
          spaces, bodies, position_at, velocity_at, space_step, episode_c_start, episode_b_start, episodes, fuel,
          intensity, draws, working, suppression_per_crew, constants, new_fuel, new_intensity, health,
          burning, fire_next, fire_states, after_next, after_states, draw_counts, limit,
          counts):  # pragma: no cover - compiled
    """The tick of the episodes listed: each episode's fire draws (and its aftershock count, if
    `draw_counts`; limit = exp(-rate)) from its own streams (`streams`), the responders'
    substeps (`_move`), then the fire (`_burn`) with the crews at work. Writes only those
    episodes' entries and streams, so disjoint lists may run at once."""
    for e in episodes:
        streams.uniform_one(fire_next[e], fire_states[e], draws, episode_c_start[e], episode_c_start[e + 1])
        if draw_counts:
            counts[e] = streams.poisson_one(after_next[e], after_states[e], limit)
    _move(arrays, world_of, episodes, positions, targets, heading, speed, velocities, arrived, resting, substeps,
          sub_dt, spaces, bodies, position_at, velocity_at, space_step)
    for e in episodes:
        for a in range(targets.shape[1]):
            working[e, a] = heading[e, a] and arrived[e, a]
    _burn(arrays, world_of, episode_c_start, episode_b_start, episodes, fuel, intensity, draws, targets, working,
          suppression_per_crew, constants, new_fuel, new_intensity, health, burning)


@njit(cache=True, nogil=True)
def _move(arrays, world_of, episodes, positions, targets, heading, speed, velocities, arrived, resting, substeps,
          sub_dt, spaces, bodies, position_at, velocity_at, space_step):  # pragma: no cover - compiled
    """The responders' substeps: steered down their fields, moved by pymunk (every space stepped
    through `chipmunk.step_spaces`); `positions` and `resting` updated in place, `arrived` set
    for the responders on their target's ring. For the episodes listed.

    A space whose bodies were all told to stand and did not move in its last step is at a
    fixed point (no contact pushes anything): it is not stepped again while they stand, so
    responders at work cost nothing. The rule reads only the episode, never its batch.
    """
    n_agents = targets.shape[1]
    before = np.empty((n_agents, 2))
    moving = np.empty(episodes.size, dtype=np.int64)
    still = np.empty(targets.shape[0], dtype=np.bool_)
    for _ in range(substeps):
        _steer(arrays, world_of, episodes, positions, targets, heading, speed, velocities, arrived)
        count = 0
        for e in episodes:
            still[e] = True
            for a in range(n_agents):
                still[e] = still[e] and velocities[e, a, 0] == 0.0 and velocities[e, a, 1] == 0.0
            if not (still[e] and resting[e]):
                moving[count] = e
                count += 1
        for k in range(count):  # resting: still, and at rest already or not moved by this step
            e = moving[k]
            before[:] = positions[e]
            chipmunk.step_spaces(moving[k:k + 1], spaces, bodies, velocities, positions, sub_dt, position_at,
                                 velocity_at, space_step)
            if still[e]:
                unmoved = True
                for a in range(n_agents):
                    unmoved = unmoved and positions[e, a, 0] == before[a, 0] and positions[e, a, 1] == before[a, 1]
                resting[e] = unmoved
        for e in episodes:
            resting[e] = resting[e] and still[e]


def value_remaining(layout: Layout, state: BatchState, episode: int) -> float:
    """The episode's score: what is left of its buildings' value, as a fraction (0..1)."""
    sizes = layout.model(episode).sizes
    return float((sizes * state.health[layout.buildings(episode)]).sum() / sizes.sum())


def settled(layout: Layout, state: BatchState, episode: int) -> bool:
    """Nothing burns in the episode and nothing can ignite again (no aftershocks, or no fuel
    left): its state no longer changes in any way that counts."""
    if state.burning[layout.buildings(episode)].any():
        return False
    return layout.config.fire.aftershock_rate == 0.0 or not (state.fuel[layout.cells(episode)] > 0.0).any()


def outcomes(layout: Layout, state: BatchState, weights: np.ndarray, values: np.ndarray,
             settled_out: np.ndarray) -> None:
    """Every episode's weighted value (values[e] = the sum of weights * health over its buildings,
    as `np.add.reduceat` sums it, to the bit) and whether it is `settled`, in one compiled pass."""
    _outcomes(weights, state.health, state.burning, state.fuel, layout.episode_b_start, layout.episode_c_start,
              layout.config.fire.aftershock_rate != 0.0, values, settled_out)


@njit(cache=True, nogil=True)
def _outcomes(weights, health, burning, fuel, episode_b_start, episode_c_start, aftershocks, values,
              settled_out):  # pragma: no cover - compiled
    weighted = np.empty(health.size)
    for b in range(health.size):
        weighted[b] = weights[b] * health[b]
    for e in range(values.size):
        b0, b1 = episode_b_start[e], episode_b_start[e + 1]
        values[e] = weighted[b0] + numpy_sum(weighted, b0 + 1, b1 - b0 - 1)  # reduceat: the first, then the rest
        calm = True
        for b in range(b0, b1):
            calm = calm and not burning[b]
        if calm and aftershocks:
            for c in range(episode_c_start[e], episode_c_start[e + 1]):
                if fuel[c] > 0.0:
                    calm = False
                    break
        settled_out[e] = calm


def _aftershocks(layout: Layout, episode: int, count: int, rng: np.random.Generator, fuel: np.ndarray,
                 intensity: np.ndarray, burning: np.ndarray) -> np.ndarray:
    """Ignite where this tick's `count` aftershocks strike (a Poisson process, counted from the
    same stream); returns the struck buildings.

    The strike positions are drawn whatever the state, so two runs sharing the aftershock
    stream meet the same aftershocks; a strike on a burnt or burning cell does nothing.
    """
    params, fire_grid = layout.config.fire, layout.model(episode).fire_grid
    if count == 1:  # nearly always: the same two draws as the arrays', without numpy's overhead for them
        building = int(rng.integers(fire_grid.n_buildings))
        cell = int(layout.episode_c_start[episode] + fire_grid.first_cell[building]
                   + int(rng.random() * fire_grid.cell_count[building]))
        if not (fuel[cell] > 0.0 and intensity[cell] == 0.0):
            return np.empty(0, dtype=np.int64)
        intensity[cell] = params.ignition_intensity
        burning[layout.episode_b_start[episode] + building] = True
        return np.array([building], dtype=np.int64)
    buildings = rng.integers(fire_grid.n_buildings, size=count)
    offsets = (rng.random(count) * fire_grid.cell_count[buildings]).astype(np.int64)
    cells = layout.episode_c_start[episode] + fire_grid.first_cell[buildings] + offsets
    takes = (fuel[cells] > 0.0) & (intensity[cells] == 0.0)
    intensity[cells[takes]] = params.ignition_intensity
    struck = np.unique(buildings[takes])
    burning[layout.episode_b_start[episode] + struck] = True  # fuel is untouched, so health is too
    return struck


def _buildings_of(layout: Layout, fuel: np.ndarray, intensity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    health = np.empty(layout.episode_b_start[-1])
    burning = np.empty(layout.episode_b_start[-1], dtype=bool)
    for e in range(layout.n_episodes):
        fire_grid = layout.model(e).fire_grid
        state = firemodel.FireState(fuel[layout.cells(e)], intensity[layout.cells(e)])
        health[layout.buildings(e)] = firemodel.building_health(state, fire_grid)
        burning[layout.buildings(e)] = firemodel.building_burning(state, fire_grid)
    return health, burning


def _joined(parts, into: np.ndarray | None = None) -> np.ndarray:
    """np.concatenate, without the copy when there is one part (a batch of one world); or into
    the first elements of `into` (cast to its type), which must have room."""
    parts = list(parts)
    if into is not None:
        return np.concatenate(parts, out=into[: sum(len(p) for p in parts)])
    return np.ascontiguousarray(parts[0]) if len(parts) == 1 else np.concatenate(parts)


def _starts(sizes: Sequence[int]) -> np.ndarray:
    return np.concatenate([[0], np.cumsum(np.asarray(sizes, dtype=np.int64))]).astype(np.int64)


@njit(cache=True, nogil=True)
def _steer(arrays, world_of, episodes, positions, targets, heading, speed, velocities, arrived):  # pragma: no cover
    """Each heading responder's velocity toward the next cell down its target's field, at full
    speed (zero once on the ring); the others stand. For the episodes listed."""
    for e in episodes:
        w = world_of[e]
        g0, b0 = arrays.g_start[w], arrays.b_start[w]
        inverse_cell = 1.0 / arrays.cell[w]
        cols, rows = arrays.cols[w], (arrays.g_start[w + 1] - g0) // arrays.cols[w]
        moves, nearest = arrays.move_mask[g0:], arrays.nearest_passable[g0:]
        for a in range(targets.shape[1]):
            velocities[e, a, 0] = 0.0
            velocities[e, a, 1] = 0.0
            if not heading[e, a]:
                continue
            x, y = positions[e, a, 0], positions[e, a, 1]
            cell = cell_of(x, y, inverse_cell, cols, rows)
            start = arrays.field_start[b0 + targets[e, a]]
            wx, wy, here = next_waypoint(arrays.fields, start, cell, moves, cols, arrays.step_length[w], nearest,
                                         arrays.cell[w])
            arrived[e, a] = here
            if not here:
                hx, hy = wx - x, wy - y
                scale = speed / max(np.sqrt(hx * hx + hy * hy), 1e-9)
                velocities[e, a, 0] = hx * scale
                velocities[e, a, 1] = hy * scale


@njit(cache=True, nogil=True)
def _burn(arrays, world_of, episode_c_start, episode_b_start, episodes, fuel, intensity, draws, targets, working,
          suppression_per_crew, constants, new_fuel, new_intensity, health, burning):  # pragma: no cover
    """The fire update of each episode (crews at work suppress their building's cells), then
    every building's health (mean fuel) and whether it burns."""
    for e in episodes:
        w = world_of[e]
        c0, c1 = episode_c_start[e], episode_c_start[e + 1]
        b0, b1 = episode_b_start[e], episode_b_start[e + 1]
        wb0, wc0 = arrays.b_start[w], arrays.c_start[w]
        n_cells, n_buildings = c1 - c0, b1 - b0
        crews = np.zeros(n_buildings)
        for a in range(targets.shape[1]):
            if working[e, a]:
                crews[targets[e, a]] += 1.0
        building_of_cell = arrays.building_of_cell[wc0:wc0 + n_cells]
        suppression = np.empty(n_cells)
        for i in range(n_cells):
            suppression[i] = crews[building_of_cell[i]] * suppression_per_crew
        k0, d0 = arrays.k_start[w], arrays.k_data_start[w]
        firemodel.advance_cells(fuel[c0:c1], intensity[c0:c1], arrays.k_indptr[k0:k0 + n_cells + 1],
                                arrays.k_indices[d0:], arrays.k_weights[d0:], draws[c0:c1], suppression, constants,
                                new_fuel[c0:c1], new_intensity[c0:c1], np.empty(n_cells), building_of_cell)
        for b in range(n_buildings):
            first, count = arrays.first_cell[wb0 + b], arrays.cell_count[wb0 + b]
            total, lit = 0.0, False
            for i in range(first, first + count):
                total += new_fuel[c0 + i]
                lit = lit or new_intensity[c0 + i] > 0.0
            health[b0 + b] = total / count
            burning[b0 + b] = lit
