"""One episode and its controller, for the code that follows a single run tick by tick
(the command line's `run`, recordings, demonstrations, tests).

It is a batch of one of the environment core (`firesim.core.environment`) and a controller (the
market steered by a policy, or the expert): each tick the controller maps the state to
targets and the core steps the state. Batches of many episodes drive the same two parts
(`firesim.core.batch`), so this episode is the one a batch plays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from firesim.control.market import MarketController
from firesim.control.protocols import Controller, Policy
from firesim.control.tasks import TaskMarket
from firesim.core import environment
from firesim.core.environment import EpisodeSeeds, Layout, SimConfig, WorldModel
from firesim.core.fire import FireState
from firesim.world.files import load_world
from firesim.world.town import World, generate_world

__all__ = ["EpisodeSeeds", "SimConfig", "Simulation", "TickEvents", "WorldModel", "controller_for", "make_simulation",
           "make_world", "run_episode"]


@dataclass(frozen=True)
class TickEvents:
    ignited: np.ndarray  # buildings that caught fire this tick
    aftershocks: np.ndarray  # buildings struck by an aftershock
    extinguished: np.ndarray  # buildings whose fire was put out
    burnt_out: np.ndarray  # buildings with nothing left
    reassigned: np.ndarray  # agents whose target changed


def controller_for(policy: Policy | Controller | None) -> Controller:
    """A controller (the expert, a rollout planner: anything that decides) controls by itself; a
    policy steers the market with its bias (none: the default market)."""
    if policy is None or isinstance(policy, Policy):
        return MarketController(policy)
    if isinstance(policy, Controller):
        return policy
    raise TypeError(f"policy: expected a Policy (bias) or a Controller (decide), got {type(policy).__name__}")


class Simulation:
    """One episode of the core stepped by its controller's targets."""

    def __init__(self, model: WorldModel, seed: int | np.random.SeedSequence,
                 policy: Policy | Controller | None = None) -> None:
        self.model, self.world, self.config = model, model.world, model.config
        self.controller = controller_for(policy)
        self.policy = self.controller.policy if isinstance(self.controller, MarketController) else self.controller
        self.layout = Layout([model])
        self.state = environment.reset(self.layout, [seed])
        self.grid, self.fire_grid, self.navigation = model.grid, model.fire_grid, model.navigation
        self.geometry, self.sizes = model.geometry, model.sizes
        self.outside = False  # were the last targets given from outside (an env's actions), not decided?

    # ------------------------------------------------------------------ the state, as one episode's arrays

    @property
    def tick(self) -> int:
        return self.state.tick

    @property
    def positions(self) -> np.ndarray:
        return self.state.positions[0]

    @property
    def targets(self) -> np.ndarray:
        return self.state.targets[0]

    @property
    def working(self) -> np.ndarray:
        return self.state.working[0]

    @property
    def health(self) -> np.ndarray:
        return self.state.health

    @property
    def burning(self) -> np.ndarray:
        return self.state.burning

    @property
    def tasks(self) -> np.ndarray:
        """Buildings that still have value."""
        return np.flatnonzero(self.state.health > 0.0)

    @property
    def fire_state(self) -> FireState:
        return FireState(self.state.fuel, self.state.intensity)

    @property
    def value_remaining(self) -> float:
        return environment.value_remaining(self.layout, self.state, 0)

    # ------------------------------------------------------------------ one tick

    def decide(self) -> np.ndarray:
        """The controller's targets for the current state."""
        return self.controller.decide(self.layout, self.state, [0])[0]

    def step(self, targets: np.ndarray | None = None) -> None:
        """Advance one tick with these targets, or the controller's."""
        self.outside = targets is not None
        if targets is None and isinstance(self.controller, MarketController):
            stepped = self.controller.decide_and_step(self.layout, self.state)  # one compiled call
            if stepped is not None:
                self.state = stepped
                return
        chosen = self.decide() if targets is None else np.asarray(targets, dtype=np.int64)
        self.state = environment.step(self.layout, self.state, chosen[None, :])

    def price(self) -> TaskMarket:
        """The tasks of the current state priced as the default market prices them."""
        pricer = MarketController()
        pricer.decide(self.layout, self.state, [0])
        return pricer.market_of(self.layout, 0)

    @property
    def _market_decided(self) -> bool:
        """Whether the last targets were the market's decision (not the expert's, nor given from outside)."""
        return isinstance(self.controller, MarketController) and self.state.tick > 0 and not self.outside

    @property
    def market(self) -> TaskMarket | None:
        """What the market's last decision was made on (None for the expert and outside targets)."""
        if not self._market_decided:
            return None
        return self.controller.market_of(self.layout, 0)

    @property
    def market_tasks(self) -> np.ndarray | None:
        """The tasks of `market`, without pricing the rest of it again (recordings ask every tick)."""
        if not self._market_decided:
            return None
        return self.controller.tasks_of(self.layout, 0)

    @property
    def bias(self) -> np.ndarray | None:
        if not self._market_decided:
            return None
        return self.controller.bias_of(self.layout, 0)

    @property
    def features(self):
        market = self.market
        return market.features if market is not None else None

    @property
    def events(self) -> TickEvents:
        """What happened in the last tick (computed on demand: only recordings ask)."""
        state = self.state
        ignited, extinguished, burnt_out, reassigned = _events(state.burning, state.previous_burning, state.health,
                                                               state.previous_health, state.targets[0],
                                                               state.previous_targets[0])
        return TickEvents(ignited=ignited, aftershocks=state.struck[0], extinguished=extinguished,
                          burnt_out=burnt_out, reassigned=reassigned)

    def fire_image(self) -> np.ndarray:
        """(rows, cols) float32 intensity of every grid cell, for pictures."""
        image = np.zeros(self.grid.n_cells, dtype=np.float32)
        image[self.fire_grid.cell_index] = self.state.intensity
        return image.reshape(self.grid.shape)


@njit(cache=True)
def _events(burning, was_burning, health, old_health, targets, old_targets):  # pragma: no cover - compiled
    """`Simulation.events`' buildings that caught fire, were put out (value left) and burnt out
    in the last tick, and the responders whose target changed: one call, not a dozen of numpy's."""
    ignited = np.flatnonzero(burning & ~was_burning)
    extinguished = np.flatnonzero(was_burning & ~burning & (health > 0.0))
    burnt_out = np.flatnonzero((health <= 0.0) & (old_health > 0.0))
    return ignited, extinguished, burnt_out, np.flatnonzero(targets != old_targets)


# ------------------------------------------------------------------ episodes


def make_world(spec: str | World, n_buildings: int, rng: np.random.Generator) -> World:
    if isinstance(spec, World):
        return spec
    return generate_world(n_buildings, rng) if spec == "random" else load_world(spec)


def make_simulation(seed: int | np.random.SeedSequence, config: SimConfig, world: str | World = "random",
                    n_buildings: int = 18, policy: Policy | Controller | None = None,
                    model: WorldModel | None = None) -> Simulation:
    """The episode `firesim run --seed` plays: a generated world is drawn from the seed's world stream."""
    if model is None:
        model = WorldModel(make_world(world, n_buildings, EpisodeSeeds.from_seed(seed).world), config)
    return Simulation(model, seed, policy)


def run_episode(sim: Simulation, ticks: int, on_tick=None) -> float:
    """Run `ticks` ticks; `on_tick(sim)` is called after each (the recorder). Returns value remaining."""
    for _ in range(ticks):
        sim.step()
        if on_tick is not None:
            on_tick(sim)
    return sim.value_remaining
