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
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.sparse.csgraph import connected_components

from firesim.control.market import MarketController
from firesim.control.tasks import TaskMarket
from firesim.core import fire as firemodel
from firesim.core import streams, threads
from firesim.core.environment import BatchState, Layout, WorldModel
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


@dataclass(frozen=True)
class Situation:
    """What the expert reads of one episode of a batch: its world and its current state."""

    model: WorldModel
    tick: int
    fuel: np.ndarray
    intensity: np.ndarray
    burning: np.ndarray
    positions: np.ndarray  # (A, 2)
    market: TaskMarket  # the default market's pricing of this state

    @staticmethod
    def of(layout: Layout, state: BatchState, episode: int) -> Situation:
        pricer = MarketController()
        pricer.decide(layout, state, [episode])
        return Situation(layout.model(episode), state.tick, state.fuel[layout.cells(episode)],
                         state.intensity[layout.cells(episode)], state.burning[layout.buildings(episode)],
                         state.positions[episode], pricer.market_of(layout, episode))


class Expert:
    """A controller: state in, every responder's target out (one Expert per episode it plans for)."""

    name = "expert"

    def __init__(self, settings: ExpertSettings = ExpertSettings()) -> None:
        self.settings = settings
        self._rng = np.random.default_rng(settings.seed)
        self._plan: np.ndarray | None = None
        self._planned_at = -10**9
        self._fires_at_plan: np.ndarray | None = None
        self._between: np.ndarray | None = None  # building-to-building travel times, seconds
        self._between_of: WorldModel | None = None
        self._clusters: np.ndarray | None = None  # per building, its fire cluster
        self._clusters_of: WorldModel | None = None
        self._kernel_cells: np.ndarray | None = None  # the cells in play of the kept kernel
        self._kernel: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._kernel_of = None  # the fire grid it belongs to
        self._draw_buffer = np.empty(0)
        self.decisions = 0
        self.replanned = False  # did the last decision plan afresh?
        self.last_default: np.ndarray | None = None  # the market's allocation at the last plan

    # ------------------------------------------------------------------ deciding

    def decide(self, layout: Layout, state: BatchState, episodes: Sequence[int] | np.ndarray) -> np.ndarray:
        """(len(episodes), agents) targets; an Expert keeps the plan of one episode, so `episodes` is one."""
        if len(episodes) != 1:
            raise ValueError("an Expert plans for one episode; give each episode its own")
        episode = int(episodes[0])
        fires = np.flatnonzero(state.burning[layout.buildings(episode)])
        stale = (self._plan is None or state.tick - self._planned_at >= self.settings.replan_every
                 or not np.array_equal(fires, self._fires_at_plan))
        self.replanned = stale
        if stale:
            self._plan = self.plan(Situation.of(layout, state, episode))
            self._planned_at, self._fires_at_plan = state.tick, fires
        return self._plan[None, :].copy()

    def plan(self, now: Situation) -> np.ndarray:
        """The best allocation of the current state, found by rollouts."""
        market = now.market
        default = self._market_allocation(market)
        self.last_default = default
        fires = np.flatnonzero(now.burning)
        if fires.size == 0:
            return default
        self.decisions += 1
        candidates = self._candidates(market, fires)
        rows = [default[None, :]] + ([candidates] if len(candidates) else [])
        candidates = np.unique(np.concatenate(rows), axis=0)
        # Screen every candidate with a few rollouts, then confirm the leaders against the market's
        # own allocation with many fresh ones, so a deviation is never rollout noise.
        values = self._evaluate(now, candidates, self.settings.samples)
        leaders = candidates[np.argsort(-values, kind="stable")[: self.settings.finalists]]
        finalists = np.unique(np.concatenate([default[None, :], leaders]), axis=0)
        values = self._evaluate(now, finalists, self.settings.confirm_samples)
        best = finalists[int(np.argmax(values))]
        at_default = np.flatnonzero((finalists == default).all(axis=1))[0]
        if values.max() - values[at_default] < self.settings.min_gain:
            best = default
        return self._complete(market, best)

    def _evaluate(self, now: Situation, candidates: np.ndarray, samples: int) -> np.ndarray:
        """Mean value kept by each candidate over `samples` rollouts (common random numbers)."""
        values = self.rollout(now, np.tile(candidates, (samples, 1)), samples)
        return values.reshape(samples, -1).mean(axis=0)

    @staticmethod
    def _market_allocation(market: TaskMarket) -> np.ndarray:
        assignment = sequential_auction(market.base)
        return np.where(assignment.task_of_agent >= 0, market.tasks[assignment.task_of_agent], UNASSIGNED)

    def _candidates(self, market: TaskMarket, fires: np.ndarray) -> np.ndarray:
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

    @staticmethod
    def _complete(market: TaskMarket, targets: np.ndarray) -> np.ndarray:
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

    def _between_buildings(self, model: WorldModel) -> np.ndarray:
        if self._between_of is not model:
            n = model.world.n_buildings
            between = np.full((n, n), np.inf)
            for k in range(n):
                field = model.navigation.distance(k)
                for j in range(n):
                    ring = model.grid.reach[j]
                    if ring.size:
                        between[j, k] = float(field[ring].min())
            self._between, self._between_of = between / model.config.agent_speed, model
        return self._between

    def _in_play(self, now: Situation) -> np.ndarray:
        """(B,) buildings in the same fire cluster as a burning one (gaps within the kernel's radius)."""
        if self._clusters_of is not now.model:
            near = now.model.geometry.gap <= now.model.config.fire.kernel_radius
            self._clusters, self._clusters_of = connected_components(near, directed=False)[1], now.model
        return np.isin(self._clusters, self._clusters[now.burning])

    def _draws_for(self, shape: tuple[int, int, int]) -> np.ndarray:
        """The rollouts' next uniform numbers, into a buffer kept between plans (fresh memory is
        slow to touch, and a plan needs megabytes)."""
        size = int(np.prod(shape))
        if self._draw_buffer.size < size:
            self._draw_buffer = np.empty(size)
        draws = self._draw_buffer[:size].reshape(shape)
        streams.uniform_on_cores(self._rng, draws)
        return draws

    def _kernel_among(self, fire_grid, in_play: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The heat kernel restricted to the cells in play (CSR pointers, indices, weights), kept
        while the cells in play stay the same (they change only when a new cluster ignites)."""
        if (self._kernel_of is not fire_grid or self._kernel_cells is None
                or not np.array_equal(self._kernel_cells, in_play)):
            kernel = fire_grid.kernel[in_play][:, in_play]  # the environment's own, restricted
            kernel.sort_indices()
            self._kernel = (kernel.indptr.astype(np.int64), kernel.indices.astype(np.int64), kernel.data)
            self._kernel_cells, self._kernel_of = in_play, fire_grid
        return self._kernel

    def rollout(self, now: Situation, candidates: np.ndarray, samples: int = 1) -> np.ndarray:
        """Value kept at the horizon by each row of `candidates` (C,).

        The rows come in `samples` equal blocks; each block draws its own ignition numbers and
        every row of a block shares them (common random numbers). The fire is the environment's
        own update (`firesim.core.fire.advance_cells`) on the cells fire can reach.
        """
        settings, model = self.settings, now.model
        config, fire_grid = model.config, model.fire_grid
        n_candidates, n_agents = candidates.shape
        between = self._between_buildings(model)
        cells = model.grid.flat_index(now.positions)
        eta = np.zeros((n_candidates, n_agents))
        for agent in range(n_agents):
            chosen = candidates[:, agent]
            ok = chosen != UNASSIGNED
            distance = model.navigation.travel_distance(chosen[ok], cells[agent:agent + 1])[0]
            eta[ok, agent] = distance / config.agent_speed
        # Only the cells fire can reach matter: those of buildings linked to a burning one by
        # gaps the heat kernel spans. Elsewhere every candidate keeps the same value.
        in_play = np.flatnonzero(self._in_play(now)[fire_grid.building_of_cell])
        indptr, indices, weights = self._kernel_among(fire_grid, in_play)
        draws = self._draws_for((settings.horizon, samples, in_play.size))
        sample_of = np.arange(n_candidates) // (n_candidates // samples)
        arguments = (now.fuel[in_play], now.intensity[in_play], indptr, indices, weights,
                     fire_grid.building_of_cell[in_play])
        constants = (config.fire.suppression, firemodel.update_constants(config.fire, config.dt), config.dt,
                     model.sizes, settings.burning_penalty)
        # Futures are independent columns: split them over the cores (the kernel releases the GIL),
        # each column computed exactly as it would be with all the others. Dealt out in turn, so
        # that every core gets futures of every sample (a sample's fire may outlast another's).
        cores = min(threads.THREADS, max(1, n_candidates // 6))
        parts = [np.arange(k, n_candidates, cores) for k in range(cores)]
        work = [(*arguments, np.ascontiguousarray(candidates[part], dtype=np.int64), eta[part], between, draws,
                 sample_of[part], *constants) for part in parts]
        values = np.empty(n_candidates)
        for part, part_values in zip(parts, threads.run_all(_rollouts, work), strict=True):
            values[part] = part_values
        return values


@njit(cache=True, nogil=True)
def _rollouts(fuel0, intensity0, indptr, indices, weights, building_of_cell, candidates, eta0, between, draws,
              sample_of, suppression_per_crew, constants, dt, sizes, penalty):  # pragma: no cover
    """Each candidate's future: responders travel for their real travel time, work until their
    building is out, then go to the nearest building still burning; the fire advances with the
    environment's update (all futures in lockstep, `advance_futures`) and draws[step, sample_of[c]].
    Returns the value kept at the horizon by each candidate (a building still
    burning counts `penalty` of its value as lost).

    A future whose fire is out never changes again (no aftershocks in a rollout): its value is
    taken then and the lockstep goes on over the live futures only."""
    n_candidates, n_agents = candidates.shape
    horizon, n = draws.shape[0], fuel0.size
    n_buildings = sizes.size
    fuel, intensity = np.empty((n, n_candidates)), np.empty((n, n_candidates))
    for i in range(n):
        fuel[i, :] = fuel0[i]
        intensity[i, :] = intensity0[i]
    new_fuel, new_intensity, heat = np.empty_like(fuel), np.empty_like(fuel), np.empty_like(fuel)
    targets, eta, sample = candidates.copy(), eta0.copy(), sample_of.copy()
    origin = np.arange(n_candidates)  # which candidate each column plays
    lit = _burning_buildings(intensity, building_of_cell, n_buildings)
    hottest, next_hottest = firemodel.hottest_of(intensity), np.empty(n)
    values = np.empty(n_candidates)
    crews = np.zeros((n_buildings, n_candidates))
    live = n_candidates
    for step in range(horizon + 1):
        retired = 0
        for c in range(live):  # retire the futures whose fire is out
            if not lit[c].any():
                values[origin[c]] = _value(fuel[:, c], intensity[:, c], building_of_cell, sizes, penalty)
                retired += 1
        if retired:  # the live futures, in order, in arrays of their own size
            keep = np.empty(live - retired, dtype=np.int64)
            k = 0
            for c in range(live):
                if lit[c].any():
                    keep[k] = c
                    k += 1
            live = keep.size
            fuel, intensity = np.ascontiguousarray(fuel[:, keep]), np.ascontiguousarray(intensity[:, keep])
            new_fuel, new_intensity, heat = np.empty_like(fuel), np.empty_like(fuel), np.empty_like(fuel)
            targets, eta, lit = targets[keep], eta[keep], lit[keep]
            sample, origin = sample[keep], origin[keep]
            crews = np.zeros((n_buildings, live))
            hottest = firemodel.hottest_of(intensity)
        if live == 0 or step == horizon:
            break
        _dispatch(targets, eta, lit, between, crews)
        firemodel.advance_futures(fuel, intensity, indptr, indices, weights, draws[step], sample, crews,
                                  building_of_cell, suppression_per_crew, constants, new_fuel, new_intensity, heat, lit,
                                  hottest, next_hottest)
        fuel, new_fuel = new_fuel, fuel
        hottest, next_hottest = next_hottest, hottest
        intensity, new_intensity = new_intensity, intensity
        for c in range(live):
            for a in range(n_agents):
                eta[c, a] -= dt
    for c in range(live):  # the futures still burning at the horizon
        values[origin[c]] = _value(fuel[:, c], intensity[:, c], building_of_cell, sizes, penalty)
    return values


@njit(cache=True, nogil=True, inline="always")
def _burning_buildings(intensity, building_of_cell, n_buildings):  # pragma: no cover - compiled
    """(futures, buildings) which buildings burn in each future (columns of `intensity`)."""
    lit = np.zeros((intensity.shape[1], n_buildings), dtype=np.bool_)
    for i in range(intensity.shape[0]):
        for c in range(intensity.shape[1]):
            if intensity[i, c] > 0.0:
                lit[c, building_of_cell[i]] = True
    return lit


@njit(cache=True, nogil=True, inline="always")
def _dispatch(targets, eta, lit, between, crews):  # pragma: no cover - compiled
    """Each future's crews at work this step (crews[building, future]); a responder whose
    building is out goes on to the nearest building still burning."""
    crews[:, :] = 0.0
    n_buildings = lit.shape[1]
    for c in range(targets.shape[0]):
        for a in range(targets.shape[1]):
            target = targets[c, a]
            if target != UNASSIGNED and eta[c, a] <= 0.0 and not lit[c, target]:
                best, best_time = -1, np.inf
                for b in range(n_buildings):
                    if lit[c, b] and between[target, b] < best_time:
                        best, best_time = b, between[target, b]
                if best >= 0:
                    targets[c, a], eta[c, a] = best, best_time
                else:
                    targets[c, a], eta[c, a] = UNASSIGNED, 0.0
            if targets[c, a] != UNASSIGNED and eta[c, a] <= 0.0:
                crews[targets[c, a], c] += 1.0


@njit(cache=True, nogil=True)
def _value(fuel, intensity, building_of_cell, sizes, penalty):  # pragma: no cover - compiled
    """Footprint kept by one future: each building's mean fuel times its size, a building still
    burning counting `penalty` of it as lost."""
    n_buildings = sizes.size
    health = np.zeros(n_buildings)
    count = np.zeros(n_buildings)
    still = np.zeros(n_buildings, dtype=np.bool_)
    for i in range(fuel.size):
        b = building_of_cell[i]
        health[b] += fuel[i]
        count[b] += 1.0
        still[b] = still[b] or intensity[i] > 0.0
    total = 0.0
    for b in range(n_buildings):
        kept = health[b] / max(count[b], 1.0) * sizes[b]
        total += kept * (1.0 - penalty) if still[b] else kept
    return total
