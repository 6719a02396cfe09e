"""The privileged expert: it knows the true fire model and plans with it.

At a decision it lists candidate allocations (every set of as many fires as there are
responders, among the fires nearest to them, matched to the responders by the market) and
rolls the real fire model forward from the current state for each: all candidates at once as
one batch of numpy arrays, with common random numbers (every candidate sees the same per-cell
draws). A few rollouts per candidate screen them; the best few are confirmed against the
market's own allocation with many more, and the expert deviates from the market only for a
clear gain. In the rollouts a responder travels for its real geodesic travel time, works
until its building is out, then goes to the nearest building still burning; a building still
burning at the horizon counts as lost. Aftershocks are left out: they are the same whatever
the allocation. Responders left without a fire go where the market sends them.

It re-plans when the fires change (an ignition, a fire put out, a building gone) and at least
every `replan_every` ticks; in between it keeps its allocation, as a crew commits to a fire.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from firesim import fire as firemodel
from firesim.simulation import Simulation
from market import UNASSIGNED, sequential_auction


@dataclass(frozen=True)
class ExpertSettings:
    horizon: int = 120  # ticks each candidate is rolled forward
    nearest_fires: int = 6  # per responder, the burning buildings it may be sent to
    replan_every: int = 10  # ticks; sooner when the fires change
    burning_penalty: float = 1.0  # share of a still-burning building's value counted as lost at the horizon
    samples: int = 3  # rollouts per candidate, each with its own draws (the same for every candidate)
    pool: int = 8  # fires considered in all (the nearest to any responder)
    min_gain: float = 5.0  # m² of footprint a plan must save over the market's to be chosen instead
    finalists: int = 3  # best candidates of the screening, confirmed with more rollouts
    confirm_samples: int = 16  # rollouts per finalist
    seed: int = 12345  # of the rollouts' own random draws (never the episode's streams)


class Expert:
    """Chooses every responder's target; use `allocate(sim)` each tick, then `sim.step(targets)`."""

    name = "expert"

    def __init__(self, settings: ExpertSettings = ExpertSettings()) -> None:
        self.settings = settings
        self._rng = np.random.default_rng(settings.seed)
        self._plan: np.ndarray | None = None
        self._planned_at = -10**9
        self._fires_at_plan: np.ndarray | None = None
        self._between: np.ndarray | None = None  # building-to-building travel times, seconds
        self.decisions = 0
        self.replanned = False  # did the last allocate() plan afresh?
        self.last_default: np.ndarray | None = None  # the market's allocation at the last plan

    # ------------------------------------------------------------------ deciding

    def allocate(self, sim: Simulation) -> np.ndarray:
        fires = np.flatnonzero(sim.burning)
        stale = (self._plan is None or sim.tick - self._planned_at >= self.settings.replan_every
                 or not np.array_equal(fires, self._fires_at_plan))
        self.replanned = stale
        if stale:
            self._plan = self.plan(sim)
            self._planned_at, self._fires_at_plan = sim.tick, fires
        return self._plan

    def plan(self, sim: Simulation) -> np.ndarray:
        """The best allocation of the current state, found by rollouts."""
        market = sim.price()
        default = self._market_allocation(sim, market)
        self.last_default = default
        fires = np.flatnonzero(sim.burning)
        if fires.size == 0:
            return default
        self.decisions += 1
        candidates = self._candidates(sim, market, fires)
        rows = [default[None, :]] + ([candidates] if len(candidates) else [])
        candidates = np.unique(np.concatenate(rows), axis=0)
        # Screen every candidate with a few rollouts, then confirm the leaders against the market's
        # own allocation with many fresh ones, so a deviation is never rollout noise.
        values = self._evaluate(sim, candidates, self.settings.samples)
        leaders = candidates[np.argsort(-values, kind="stable")[: self.settings.finalists]]
        finalists = np.unique(np.concatenate([default[None, :], leaders]), axis=0)
        values = self._evaluate(sim, finalists, self.settings.confirm_samples)
        best = finalists[int(np.argmax(values))]
        at_default = np.flatnonzero((finalists == default).all(axis=1))[0]
        if values.max() - values[at_default] < self.settings.min_gain:
            best = default
        return self._complete(sim, market, best)

    def _evaluate(self, sim: Simulation, candidates: np.ndarray, samples: int) -> np.ndarray:
        """Mean value kept by each candidate over `samples` rollouts (common random numbers)."""
        values = self._rollout(sim, np.tile(candidates, (samples, 1)), samples)
        return values.reshape(samples, -1).mean(axis=0)

    def _market_allocation(self, sim: Simulation, market) -> np.ndarray:
        assignment = sequential_auction(market.base)
        return np.where(assignment.task_of_agent >= 0, market.tasks[assignment.task_of_agent], UNASSIGNED)

    def _candidates(self, sim: Simulation, market, fires: np.ndarray) -> np.ndarray:
        """One allocation per set of fires to fight, responders matched to the set by the market.

        The sets are drawn from the fires nearest to some responder. Matching by the market (and
        not trying every permutation) keeps the expert's choices to *which* fires, the decision a
        per-task bias can learn; who goes where within the set is the market's job either way.
        """
        column = {int(t): j for j, t in enumerate(market.tasks)}
        travel = market.travel_time[:, [column[int(f)] for f in fires]]  # (agents, fires)
        n_agents = travel.shape[0]
        nearest = np.argsort(travel, axis=1, kind="stable")[:, : self.settings.nearest_fires]
        reachable = np.isfinite(travel.min(axis=0))
        pool = [f for f in np.unique(nearest) if reachable[f]]
        pool = sorted(pool, key=lambda f: travel[:, f].min())[: self.settings.pool]
        busy = min(n_agents, len(pool))
        out = []
        for subset in itertools.combinations(pool, busy):
            columns = [column[int(fires[f])] for f in subset]
            won = sequential_auction(market.base[:, columns]).task_of_agent
            out.append(np.where(won >= 0, fires[np.array(subset)][np.maximum(won, 0)], UNASSIGNED))
        return np.array(out, dtype=np.int64).reshape(-1, n_agents)

    def _complete(self, sim: Simulation, market, targets: np.ndarray) -> np.ndarray:
        """Responders without a fire go where the market would send them among the tasks left."""
        targets = targets.copy()
        idle = np.flatnonzero(targets == UNASSIGNED)
        if idle.size:
            open_tasks = np.flatnonzero(~np.isin(market.tasks, targets))
            if open_tasks.size:
                assignment = sequential_auction(market.base[np.ix_(idle, open_tasks)])
                won = assignment.task_of_agent >= 0
                targets[idle[won]] = market.tasks[open_tasks[assignment.task_of_agent[won]]]
        return targets

    # ------------------------------------------------------------------ rollouts

    def _between_buildings(self, sim: Simulation) -> np.ndarray:
        if self._between is None or self._between.shape[0] != sim.world.n_buildings:
            n = sim.world.n_buildings
            between = np.full((n, n), np.inf)
            for k in range(n):
                field = sim.navigation.distance(k)
                for j in range(n):
                    ring = sim.grid.reach[j]
                    if ring.size:
                        between[j, k] = float(field[ring].min())
            self._between = between / sim.config.agent_speed
        return self._between

    def _in_play(self, sim: Simulation) -> np.ndarray:
        """(B,) buildings in the same fire cluster as a burning one (gaps within the kernel's radius)."""
        from scipy.sparse.csgraph import connected_components

        near = sim.geometry.gap <= sim.config.fire.kernel_radius
        _, label = connected_components(near, directed=False)
        return np.isin(label, label[sim.burning])

    def _rollout(self, sim: Simulation, candidates: np.ndarray, samples: int = 1) -> np.ndarray:
        """Value kept at the horizon by each row of `candidates` (C,).

        The rows come in `samples` equal blocks; each block draws its own ignition numbers and
        every row of a block shares them (common random numbers).
        """
        settings, params, fire_grid = self.settings, sim.config.fire, sim.fire_grid
        dt = sim.config.dt
        n_candidates, n_agents = candidates.shape
        between = self._between_buildings(sim)
        cells = sim.grid.flat_index(sim.positions)
        targets = candidates.copy()
        eta = np.zeros((n_candidates, n_agents))
        for agent in range(n_agents):
            chosen = targets[:, agent]
            ok = chosen != UNASSIGNED
            distance = sim.navigation.travel_distance(chosen[ok], cells[agent:agent + 1])[0]
            eta[ok, agent] = distance / sim.config.agent_speed
        # Only the cells fire can reach matter: those of buildings linked to a burning one by
        # gaps the heat kernel spans. Elsewhere every candidate keeps the same value.
        cells_in_play = np.flatnonzero(self._in_play(sim)[fire_grid.building_of_cell])
        fuel = np.repeat(sim.fire_state.fuel[None, cells_in_play], n_candidates, axis=0)
        intensity = np.repeat(sim.fire_state.intensity[None, cells_in_play], n_candidates, axis=0)
        kernel = fire_grid.kernel[cells_in_play][:, cells_in_play]  # the environment's own, restricted
        building_of_cell = fire_grid.building_of_cell[cells_in_play]
        n_buildings = fire_grid.n_buildings
        offsets = (np.arange(n_candidates) * n_buildings)[:, None]
        rows = np.arange(n_candidates)[:, None]
        for _ in range(settings.horizon):
            burning = intensity > 0.0
            building_burning = np.zeros((n_candidates, n_buildings), dtype=bool)
            flat = (offsets + building_of_cell[None, :])[burning]
            building_burning.ravel()[flat] = True
            # a responder whose fire is out moves on to the nearest building still burning
            assigned = targets != UNASSIGNED
            done = assigned & (eta <= 0) & ~building_burning[rows, np.maximum(targets, 0)]
            if done.any():
                c, a = np.nonzero(done)
                options = np.where(building_burning[c], between[targets[c, a]], np.inf)
                nearest = np.argmin(options, axis=1)
                found = np.isfinite(options[np.arange(len(c)), nearest])
                targets[c, a] = np.where(found, nearest, UNASSIGNED)
                eta[c, a] = np.where(found, options[np.arange(len(c)), nearest], 0.0)
            working = (targets != UNASSIGNED) & (eta <= 0)
            crews = np.zeros(n_candidates * n_buildings)
            np.add.at(crews, (offsets + np.maximum(targets, 0))[working], 1.0)
            suppression = crews.reshape(n_candidates, n_buildings)[:, building_of_cell] * params.suppression
            draws = np.repeat(self._rng.random((samples, cells_in_play.size)), n_candidates // samples, axis=0)
            fuel, intensity = firemodel.advance(fuel, intensity, kernel, params, draws, suppression, dt)
            eta -= dt
        health = np.zeros((n_candidates, n_buildings))
        np.add.at(health, (rows, building_of_cell[None, :]), fuel)
        health /= np.maximum(np.bincount(building_of_cell, minlength=n_buildings), 1)
        still = np.zeros((n_candidates, n_buildings), dtype=bool)
        still.ravel()[(offsets + building_of_cell[None, :])[intensity > 0]] = True
        value = health * sim.sizes
        return (value * np.where(still, 1.0 - settings.burning_penalty, 1.0)).sum(axis=1)
