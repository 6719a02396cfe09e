"""Policy improvement by rollouts: a planner whose futures are played by a base policy.

At a decision, the planner weighs the base policy's own allocation against alternatives (the
same set of served tasks with one swapped for another attractive task), each by futures on the
environment core itself: the candidate is held for `commit` ticks, then the base policy (a
learned market) takes over to the horizon. Every candidate meets the same futures (common
random numbers: each sample has its own fresh fire and aftershock streams, drawn by the
planner, never the episode's), and it deviates from the base allocation only when the mean
gain clears `min_gain`. By the policy improvement theorem it does at least about as well as
its base policy, and is the teacher of expert iteration (`firesim.learning.iteration`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from firesim.control.market import MarketController
from firesim.control.protocols import Policy
from firesim.core import environment
from firesim.core.environment import BatchState, Layout, WorldModel
from firesim.core.physics import ResponderPhysics
from market import UNASSIGNED, sequential_auction


@dataclass(frozen=True)
class PlannerSettings:
    horizon: int = 150  # ticks of each future
    commit: int = 10  # ticks a candidate is held before the base policy takes over; also the replanning period
    samples: int = 32  # futures per candidate
    swaps: int = 2  # attractive tasks outside the base allocation tried in place of each served one
    burning_penalty: float = 1.0  # share of a building still burning at the horizon counted as lost
    min_gain: float = 5.0  # m² of footprint the best candidate must save over the base allocation
    seed: int = 2024  # of the futures' own streams


class RolloutPlanner:
    """A controller (state in, targets out) for one episode at a time, like the expert."""

    def __init__(self, base: Policy, settings: PlannerSettings = PlannerSettings(), name: str = "planner") -> None:
        self.base, self.settings, self.name = base, settings, name
        self._controller = MarketController(base)
        self._seeds = np.random.SeedSequence(settings.seed)
        self._futures: dict[tuple[int, int], _Futures] = {}
        self._plan: np.ndarray | None = None
        self._planned_at = -10**9
        self._fires_at_plan: np.ndarray | None = None
        self.last_base: np.ndarray | None = None  # the base policy's allocation at the last plan
        self.last_candidates: np.ndarray | None = None  # what the last plan weighed, and their values (m²)
        self.last_values: np.ndarray | None = None

    def decide(self, layout: Layout, state: BatchState, episodes: Sequence[int] | np.ndarray) -> np.ndarray:
        if len(episodes) != 1:
            raise ValueError("a RolloutPlanner plans for one episode; give each episode its own")
        episode = int(episodes[0])
        fires = np.flatnonzero(state.burning[layout.buildings(episode)])
        if (self._plan is None or state.tick - self._planned_at >= self.settings.commit
                or not np.array_equal(fires, self._fires_at_plan)):
            self._plan = self.plan(layout, state, episode)
            self._planned_at, self._fires_at_plan = state.tick, fires
            self._deviating = not np.array_equal(self._plan, self.last_base)
        if not self._deviating:  # the base policy's choice: it re-decides every tick, as it would alone
            return self._controller.decide(layout, state, [episode])
        return self._plan[None, :].copy()

    def plan(self, layout: Layout, state: BatchState, episode: int) -> np.ndarray:
        """The best allocation of the episode's current state."""
        base = self._controller.decide(layout, state, [episode])[0]
        self.last_base, self.last_candidates, self.last_values = base, None, None
        if not state.burning[layout.buildings(episode)].any():
            return base
        candidates = self.candidates(layout, episode, base)
        if len(candidates) == 1:
            return base
        values = self.evaluate(layout, state, episode, candidates)
        self.last_candidates, self.last_values = candidates, values
        gains = values - values[0]
        best = int(np.argmax(gains))
        return candidates[best] if gains[best] >= self.settings.min_gain else base

    def candidates(self, layout: Layout, episode: int, base: np.ndarray) -> np.ndarray:
        """The base allocation first, then one per swap of a served task for another attractive
        one, responders matched to each set by the base market."""
        market = self._controller.market_of(layout, episode)
        profits = market.base + self._controller.bias_of(layout, episode)[None, :]
        column = {int(t): j for j, t in enumerate(market.tasks)}
        served = [column[int(t)] for t in base if t != UNASSIGNED]
        attractive = [int(j) for j in np.argsort(-profits.max(axis=0), kind="stable") if j not in served]
        rows, seen = [base], {tuple(base.tolist())}
        for out in range(len(served)):
            for j in attractive[: self.settings.swaps]:
                chosen = served[:out] + [j] + served[out + 1:]
                won = sequential_auction(profits[:, chosen]).task_of_agent
                row = np.where(won >= 0, market.tasks[np.array(chosen)][np.maximum(won, 0)], UNASSIGNED)
                if tuple(row.tolist()) not in seen:
                    seen.add(tuple(row.tolist()))
                    rows.append(row)
        return np.array(rows, dtype=np.int64)

    def evaluate(self, layout: Layout, state: BatchState, episode: int, candidates: np.ndarray) -> np.ndarray:
        """Mean value (m² of footprint kept) of each candidate over the planner's futures."""
        settings, model = self.settings, layout.model(episode)
        n_candidates, samples = len(candidates), settings.samples
        key = (id(model), n_candidates * samples)
        if key not in self._futures:
            self._futures[key] = _Futures(model, n_candidates * samples)
        futures = self._futures[key]
        seeds = [s.generate_state(2) for s in self._seeds.spawn(samples)]
        branch = futures.branch(layout, state, episode, [seeds[k // n_candidates] for k in range(futures.size)])
        held = np.tile(candidates, (samples, 1))
        deviating = np.tile(np.arange(n_candidates) > 0, samples)  # row 0 of each sample follows the base policy
        everyone = np.arange(futures.size)
        for t in range(settings.horizon):
            holding = held if t < settings.commit else None
            branch = self._step_futures(futures.layout, branch, everyone, deviating, holding)
            if t >= settings.commit and t % 10 == 0 and not branch.burning.any():
                break
        health = branch.health.reshape(futures.size, -1)
        still = branch.burning.reshape(futures.size, -1)
        kept = (health * model.sizes * np.where(still, 1.0 - settings.burning_penalty, 1.0)).sum(axis=1)
        return kept.reshape(samples, n_candidates).mean(axis=0)

    def _step_futures(self, layout: Layout, branch: BatchState, everyone: np.ndarray, deviating: np.ndarray,
                      held: np.ndarray | None) -> BatchState:
        """One tick of the futures: the base market decides, the deviating futures' candidates
        held instead while `held` is given; once every future follows the base policy, it
        decides inside the compiled tick where it can (the same state, on the cores)."""
        if held is None:
            stepped = self._controller.decide_and_step(layout, branch)
            if stepped is not None:
                return stepped
        targets = self._controller.decide(layout, branch, everyone)
        if held is not None:
            targets[deviating] = held[deviating]
        return environment.step(layout, branch, targets)


class _Futures:
    """A batch of futures of one world, reused from decision to decision: their pymunk spaces
    and their random generators too (reseeded for each branch, so the tick's compiled context,
    which holds the generators' addresses, is made once, not for every decision)."""

    def __init__(self, model: WorldModel, size: int) -> None:
        self.model, self.size = model, size
        self.layout = Layout([model], np.zeros(size, dtype=np.int64))
        config = model.config
        starts = model.starts(config.n_agents)
        self.bodies = tuple(ResponderPhysics(model.world, starts, config.agent_radius, model.pieces)
                            for _ in range(size))
        self.fire_rngs = tuple(np.random.default_rng(0) for _ in range(size))
        self.aftershock_rngs = tuple(np.random.default_rng(0) for _ in range(size))

    def _reseed(self, seeds: list) -> None:
        """Future k's streams as `np.random.default_rng(seeds[k][0])` and `(seeds[k][1])` would
        begin them, set in place (each distinct seed pair's states made once)."""
        made: dict[int, tuple[dict, dict]] = {}
        for fire, after, pair in zip(self.fire_rngs, self.aftershock_rngs, seeds, strict=True):
            if id(pair) not in made:
                made[id(pair)] = (np.random.PCG64(pair[0]).state, np.random.PCG64(pair[1]).state)
            fire.bit_generator.state, after.bit_generator.state = made[id(pair)]

    def branch(self, layout: Layout, state: BatchState, episode: int, seeds: list) -> BatchState:
        """Every future starts from the episode's state, with the given streams' seeds."""
        self._reseed(seeds)
        cells, buildings = layout.cells(episode), layout.buildings(episode)
        positions = np.repeat(state.positions[episode][None], self.size, axis=0)
        for body, where in zip(self.bodies, positions, strict=True):
            body.place(where)

        def tile(per_episode: np.ndarray) -> np.ndarray:  # the episode's slice, once per future
            return np.tile(per_episode, self.size)

        def rows(per_batch: np.ndarray) -> np.ndarray:  # the episode's row, once per future
            return np.repeat(per_batch[episode][None], self.size, axis=0)

        none = np.empty(0, dtype=np.int64)
        return BatchState(
            tick=state.tick, fuel=tile(state.fuel[cells]), intensity=tile(state.intensity[cells]),
            health=tile(state.health[buildings]), burning=tile(state.burning[buildings]), positions=positions,
            targets=rows(state.targets), working=rows(state.working), resting=np.zeros(self.size, dtype=bool),
            asked=tile(state.asked[buildings]), previous_burning=tile(state.previous_burning[buildings]),
            previous_health=tile(state.previous_health[buildings]), previous_targets=rows(state.previous_targets),
            struck=(none,) * self.size, fire_rngs=self.fire_rngs, aftershock_rngs=self.aftershock_rngs,
            bodies=self.bodies)
