"""One disaster-response episode: the data's whole path through a tick (DESIGN §2).

world state -> task features -> profits = reward - cost + bias -> market assignment ->
agent targets -> pymunk steps -> suppression -> fire step -> aftershocks -> metrics.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from firesim import fire as firemodel
from firesim.features import TaskFeatures, TaskFeaturizer, WorldGeometry, world_geometry
from firesim.grid import DEFAULT_CELL, Grid, rasterise
from firesim.navigation import NavigationFields
from firesim.physics import ResponderPhysics
from firesim.policy import DefaultPolicy, Policy
from firesim.tasks import TaskMarket, price_tasks
from firesim.world import World, WorldError, generate_world
from firesim.world_files import load_world
from market import UNASSIGNED, sequential_auction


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
class TickEvents:
    ignited: np.ndarray  # buildings that caught fire this tick
    aftershocks: np.ndarray  # buildings struck by an aftershock
    extinguished: np.ndarray  # buildings whose fire was put out
    burnt_out: np.ndarray  # buildings with nothing left
    reassigned: np.ndarray  # agents whose target changed


class WorldModel:
    """What never changes in a world: its grid, heat kernel, navigation fields and geometry.

    Built once per world and shared by every run in it (both policies of a paired trial,
    every scene of a demonstration file); navigation fields fill in lazily.
    """

    def __init__(self, world: World, config: SimConfig) -> None:
        self.world = world
        self.grid: Grid = rasterise(world, config.cell, config.agent_radius, config.reach)
        self.fire_grid = firemodel.build_fire_grid(self.grid, config.fire)
        centroids = np.array([b.centroid for b in world.buildings])
        radii = np.array([b.radius for b in world.buildings])
        self.navigation = NavigationFields(self.grid, centroids, radii)
        self.geometry: WorldGeometry = world_geometry(world)
        self.sizes = np.array([b.area for b in world.buildings])


class Simulation:
    """The stateful world: wraps the pure fire step, the physics and the market."""

    def __init__(self, world: World, config: SimConfig, fire_rng: np.random.Generator,
                 aftershock_rng: np.random.Generator, policy: Policy | None = None, profile: bool = False,
                 model: WorldModel | None = None) -> None:
        self.world, self.config = world, config
        self.policy = policy if policy is not None else DefaultPolicy()
        self.fire_rng, self.aftershock_rng = fire_rng, aftershock_rng
        self.model = model if model is not None and model.world is world else WorldModel(world, config)
        self.grid, self.fire_grid = self.model.grid, self.model.fire_grid
        self.navigation, self.geometry, self.sizes = self.model.navigation, self.model.geometry, self.model.sizes
        self.featurizer = TaskFeaturizer(self.geometry)
        index = world.building_index()
        self.fire_state = firemodel.initial_state(self.fire_grid, np.array([index[f] for f in world.fires], int),
                                                  config.fire)
        self.physics = ResponderPhysics(world, self._start_positions(), config.agent_radius)
        self.positions = self.physics.positions()
        self.targets = np.full(config.n_agents, UNASSIGNED, dtype=np.int64)
        self.working = np.zeros(config.n_agents, dtype=bool)
        self.tick = 0
        self.health = firemodel.building_health(self.fire_state, self.fire_grid)
        self.burning = firemodel.building_burning(self.fire_state, self.fire_grid)
        self.tasks = np.flatnonzero(self.health > 0.0)  # buildings that still have value
        none = np.empty(0, dtype=np.int64)
        self._last = (np.zeros_like(self.burning), self.health, none, none)  # for the events of the last tick
        self.features: TaskFeatures | None = None
        self.market: TaskMarket | None = None  # the last market the policy steered, and its bias
        self.bias: np.ndarray | None = None
        self.timings = {"features": 0.0, "market": 0.0, "physics": 0.0, "fire": 0.0} if profile else None

    # ------------------------------------------------------------------ set-up

    def _start_positions(self) -> np.ndarray:
        n = self.config.n_agents
        if self.world.agent_starts is not None and len(self.world.agent_starts) >= n:
            wanted = self.world.agent_starts[:n]
        else:
            station = self.world.station_point()
            spread = (np.arange(n) - (n - 1) / 2.0) * 2.5 * self.config.agent_radius * 2
            wanted = station + np.column_stack([spread, np.zeros(n)])
        return self._nearest_free(wanted)

    def _nearest_free(self, points: np.ndarray) -> np.ndarray:
        """Snap start points to distinct passable cell centres (agents must not start in walls)."""
        free = np.flatnonzero(self.grid.passable.ravel())
        if free.size < len(points):
            raise WorldError(f"the world has room for {free.size} responders (free cells clear of every wall), "
                             f"not {len(points)}")
        centres = self.grid.centres(free)
        taken: set[int] = set()
        snapped = []
        for p in points:
            order = np.argsort(((centres - p) ** 2).sum(axis=1), kind="stable")
            choice = next(int(i) for i in order if int(i) not in taken)
            taken.add(choice)
            cell_centre = centres[choice]
            inside_cell = np.abs(p - cell_centre).max() < self.grid.cell / 2
            snapped.append(p if inside_cell else cell_centre)
        return np.array(snapped, dtype=float)

    # ------------------------------------------------------------------ one tick

    @property
    def value_remaining(self) -> float:
        return float((self.sizes * self.health).sum() / self.sizes.sum())

    def price(self) -> TaskMarket:
        """The tasks of this tick, their features and the fixed part of every profit."""
        exact = None if self.navigation.eager else self.burning[self.tasks]
        return price_tasks(self.grid, self.navigation, self.featurizer, self.tasks, self.burning, self.health,
                           self.positions, self.config.agent_speed, self.config.fire_reward, exact)

    def allocate(self) -> np.ndarray:
        """Run the market on the current state; returns each agent's target building (or -1)."""
        clock = time.perf_counter() if self.timings is not None else 0.0
        market = self.price()
        self.features = market.features
        bias = self.policy.bias(market.features)
        self.market, self.bias = market, bias  # what this tick's choice was made on, for explanations
        if self.timings is not None:
            now = time.perf_counter()
            self.timings["features"] += now - clock
            clock = now
        assignment = sequential_auction(market.base + bias[None, :])
        targets = np.where(assignment.task_of_agent >= 0, market.tasks[assignment.task_of_agent], UNASSIGNED)
        if self.timings is not None:
            self.timings["market"] += time.perf_counter() - clock
        return targets

    def step(self, targets: np.ndarray | None = None) -> None:
        """Advance one tick. The targets are, in order: those given; those of a policy that
        allocates by itself (the expert, with `allocate(sim)`); the market's, steered by the policy."""
        if targets is None:
            allocate = getattr(self.policy, "allocate", None)
            targets = allocate(self) if allocate is not None else self.allocate()
        clock = time.perf_counter() if self.timings is not None else 0.0
        reassigned = np.flatnonzero(targets != self.targets)
        self.targets = np.asarray(targets, dtype=np.int64)
        self._move_agents()
        if self.timings is not None:
            now = time.perf_counter()
            self.timings["physics"] += now - clock
            clock = now
        self._burn(reassigned)
        if self.timings is not None:
            self.timings["fire"] += time.perf_counter() - clock
        self.tick += 1

    def _move_agents(self) -> None:
        config, navigation = self.config, self.navigation
        sub_dt = config.dt / config.substeps
        # In a large world a responder with no fire to fight waits where it is: walking it to
        # the nearest intact building would cost a navigation field over the whole town.
        heading = self.targets != UNASSIGNED
        if not self.navigation.eager:
            heading &= self.burning[np.maximum(self.targets, 0)]
        moving = np.flatnonzero(heading)
        targets = self.targets[moving]
        navigation.ensure(targets)
        velocities = np.zeros((config.n_agents, 2))
        arrived = np.zeros(moving.size, dtype=bool)
        for _ in range(config.substeps):
            if moving.size:
                here = self.positions[moving]
                waypoints, arrived = navigation.waypoints(self.grid.flat_index(here), targets)
                heading = waypoints - here
                scale = config.agent_speed / np.maximum(np.sqrt((heading * heading).sum(axis=1)), 1e-9)
                scale[arrived] = 0.0
                velocities[moving] = heading * scale[:, None]
            self.physics.step(velocities, sub_dt)
            self.positions = self.physics.positions()
        self.working = np.zeros(config.n_agents, dtype=bool)
        self.working[moving] = arrived

    def _burn(self, reassigned: np.ndarray) -> None:
        config, fire_grid = self.config, self.fire_grid
        crews = np.bincount(self.targets[self.working], minlength=fire_grid.n_buildings)
        suppression = (crews * config.fire.suppression)[fire_grid.building_of_cell] if crews.any() else None
        was_burning, old_health = self.burning, self.health
        state = firemodel.fire_step(self.fire_state, fire_grid, config.fire, self.fire_rng, suppression, config.dt)
        state, struck = firemodel.aftershocks(state, fire_grid, config.fire, self.aftershock_rng, config.dt)
        self.fire_state = state
        self.health = firemodel.building_health(state, fire_grid)
        self.burning = firemodel.building_burning(state, fire_grid)
        if self.tasks.size and (self.health[self.tasks] <= 0.0).any():
            self.tasks = np.flatnonzero(self.health > 0.0)
        self._last = (was_burning, old_health, struck, reassigned)

    @property
    def events(self) -> TickEvents:
        """What happened in the last tick (computed on demand: only recordings ask)."""
        was_burning, old_health, struck, reassigned = self._last
        return TickEvents(
            ignited=np.flatnonzero(self.burning & ~was_burning),
            aftershocks=struck,
            extinguished=np.flatnonzero(was_burning & ~self.burning & (self.health > 0)),
            burnt_out=np.flatnonzero((self.health <= 0) & (old_health > 0)),
            reassigned=reassigned,
        )

    def fire_image(self) -> np.ndarray:
        """(rows, cols) float32 intensity of every grid cell, for pictures."""
        image = np.zeros(self.grid.n_cells, dtype=np.float32)
        image[self.fire_grid.cell_index] = self.fire_state.intensity
        return image.reshape(self.grid.shape)


# ------------------------------------------------------------------ episodes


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


def make_world(spec: str | World, n_buildings: int, rng: np.random.Generator) -> World:
    if isinstance(spec, World):
        return spec
    return generate_world(n_buildings, rng) if spec == "random" else load_world(spec)


def make_simulation(seed: int | np.random.SeedSequence, config: SimConfig, world: str | World = "random",
                    n_buildings: int = 18, policy: Policy | None = None, profile: bool = False,
                    model: WorldModel | None = None) -> Simulation:
    seeds = EpisodeSeeds.from_seed(seed)
    built = model.world if model is not None else make_world(world, n_buildings, seeds.world)
    return Simulation(built, config, seeds.fire, seeds.aftershocks, policy, profile, model)


def run_episode(sim: Simulation, ticks: int, on_tick=None) -> float:
    """Run `ticks` ticks; `on_tick(sim)` is called after each (the recorder). Returns value remaining."""
    for _ in range(ticks):
        sim.step()
        if on_tick is not None:
            on_tick(sim)
    return sim.value_remaining
