"""The market as a controller: state in, targets out, for any episodes of a batch at once.

Each tick, per episode: the tasks (buildings with value left) are priced for every responder
(reward for a burning building minus the geodesic travel time), their features computed, the
policy's bias added, and the sequential auction awards them (DESIGN §2, "profits"). A linear
policy's bias (the default's is zero) is computed in the same compiled pass; any other policy
is asked for its bias per episode from the features.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from firesim.control.protocols import DefaultPolicy, PairwisePolicy, Policy
from firesim.control.spacing import WAITING_APART, space_awards
from firesim.control.tasks import TaskMarket
from firesim.core import environment
from firesim.core.environment import Arrays, BatchState, Layout
from firesim.core.features import FEATURE_NAMES, TaskFeatures, features_into
from firesim.core.navigation import travel_row
from firesim.core.tick_context import DecisionContext, TickContext, make_decision_context
from firesim.world.grid import cell_of
from learner import LinearPolicy
from market import UNASSIGNED
from market.auction import auction_into


def linear_weights(policy: Policy) -> np.ndarray | None:
    """The policy's bias as weights on FEATURE_NAMES, if it is linear in them (else None)."""
    if isinstance(policy, DefaultPolicy):
        return np.zeros(len(FEATURE_NAMES))
    if isinstance(policy, LinearPolicy) and set(policy.feature_names) <= set(FEATURE_NAMES):
        weights = np.zeros(len(FEATURE_NAMES))
        for name, w in zip(policy.feature_names, policy.weights, strict=True):
            weights[FEATURE_NAMES.index(name)] = w
        return weights
    return None


class MarketTerms:
    """What the market takes from a policy, once: its bias as weights on FEATURE_NAMES when it is
    linear (computed in the compiled pass), else the policy asked per decision; and the weight of
    its waiting_apart interaction. The market controller and the env's MarketPolicy both award
    through `award_one` (or its compiled loop), so they make one market."""

    def __init__(self, policy: Policy) -> None:
        self.policy, self.name = policy, policy.name
        self.weights = linear_weights(policy)
        self.spacing = float(policy.interactions.get(WAITING_APART, 0.0)) if isinstance(policy, PairwisePolicy) else 0.0

    @property
    def compiled(self) -> bool:
        return self.weights is not None

    def bias(self, features: TaskFeatures) -> np.ndarray:
        """The policy's bias of these tasks, checked: one finite number per task."""
        bias = np.asarray(self.policy.bias(features), dtype=np.float64)
        if bias.shape != (len(features.tasks),) or not np.isfinite(bias).all():
            raise ValueError(f"policy {self.name!r} must return one finite bias per task")
        return bias

    def award_one(self, times: np.ndarray, features: TaskFeatures, burning: np.ndarray, fire_reward: float,
                  centroids: np.ndarray | None = None) -> np.ndarray:
        """(agents,) column of the task each responder wins (-1: none) in one decision: times
        (agents, tasks) seconds, the tasks' features, which burn; `centroids` (tasks, 2) for a
        policy that waits apart while nothing burns."""
        bias = np.empty(len(features.tasks)) if self.compiled else self.bias(features)
        won = np.empty(times.shape[0], dtype=np.int64)
        weights = self.weights if self.compiled else np.empty(0)
        award(np.ascontiguousarray(times), np.ascontiguousarray(features.values), burning, weights, self.compiled,
              bias, fire_reward, won)
        if self.spacing and not burning.any() and len(features.tasks):
            if centroids is None:
                raise ValueError(f"policy {self.name!r} spaces its awards (waiting_apart): give the tasks' centroids")
            space_awards(bias[None, :] - times, centroids, self.spacing, won)
        return won


class MarketController:
    """The market steered by `policy` (the default: no bias, every responder to the nearest fire)."""

    def __init__(self, policy: Policy | None = None) -> None:
        self.policy = policy if policy is not None else DefaultPolicy()
        self.name = self.policy.name
        self.terms = MarketTerms(self.policy)
        self._buffers: Pricing | None = None

    def decide(self, layout: Layout, state: BatchState, episodes: Sequence[int] | np.ndarray) -> np.ndarray:
        """(len(episodes), agents) target building of each responder (-1: none)."""
        episodes = np.asarray(episodes, dtype=np.int64)
        buffers = self.price(layout, state, episodes)
        terms = self.terms
        if not terms.compiled:
            for e in episodes:
                buffers.bias[buffers.task_slice(layout, e)] = terms.bias(self.features_of(layout, int(e)))
        targets = np.empty((episodes.size, layout.config.n_agents), dtype=np.int64)
        _allocate(layout.episode_b_start, episodes, buffers.n_tasks, buffers.tasks, state.burning, buffers.travel,
                  buffers.features, terms.weights if terms.compiled else np.empty(0), terms.compiled, buffers.bias,
                  layout.config.fire_reward, targets)
        if terms.spacing:
            self._wait_apart(layout, state, episodes, buffers, targets)
        return targets

    def decide_and_step(self, layout: Layout, state: BatchState) -> BatchState | None:
        """Decide for every episode of the batch and step it, in one compiled call for each part
        of the episodes (`environment.step_compiled`): the state `decide` then `environment.step`
        give, without the Python between them. None where that cannot be: a policy asked for its
        bias per decision, a large world's fields computed as asked, spaces stepped through pymunk."""
        terms = self.terms
        context = layout.tick_context(state) if terms.compiled and layout.all_eager else None
        if context is None:
            return None
        buffers = self.pricing_for(layout)
        if buffers.decision_of is not context:
            buffers.decision = make_decision_context(context, (
                buffers.static, buffers.cached_count, buffers.tasks, buffers.n_tasks, buffers.travel, buffers.features,
                terms.weights, buffers.bias, layout.config.fire_reward, terms.spacing))
            buffers.decision_of = context
        targets = np.empty(state.targets.shape, dtype=np.int64)
        heading = np.empty(state.targets.shape, dtype=np.bool_)
        return environment.step_compiled(layout, state, _decide_and_tick, ((state.health, state.burning, state.asked),),
                                         targets, heading, buffers.decision)

    def _wait_apart(self, layout: Layout, state: BatchState, episodes: np.ndarray, buffers: Pricing,
                    targets: np.ndarray) -> None:
        """Re-award the episodes where nothing burns with the policy's waiting_apart interaction."""
        _space_idle(layout.arrays, layout.world_of, layout.episode_b_start, episodes, buffers.n_tasks, buffers.tasks,
                    state.burning, buffers.travel, buffers.bias, self.terms.spacing, targets)

    def price(self, layout: Layout, state: BatchState, episodes: np.ndarray) -> Pricing:
        """Each episode's tasks, travel times and features, as the market sees them (no bias yet)."""
        buffers = self.pricing_for(layout)
        if not layout.all_eager:  # a large world prices its burning buildings by their exact fields
            for e in episodes:
                if not layout.arrays.eager[layout.world_of[e]]:
                    layout.ask(state, int(e), np.flatnonzero(state.burning[layout.buildings(int(e))]))
        price_batch(layout.arrays, layout.world_of, layout.episode_b_start, episodes, state.health, state.burning,
                    state.asked, state.positions, layout.config.agent_speed, buffers.static, buffers.cached_count,
                    buffers.tasks, buffers.n_tasks, buffers.travel, buffers.features)
        return buffers

    # ------------------------------------------------------------------ what the last decision saw

    def features_of(self, layout: Layout, episode: int) -> TaskFeatures:
        buffers = self._buffers
        part = buffers.task_slice(layout, episode)
        return TaskFeatures(FEATURE_NAMES, buffers.features[part].copy(), buffers.tasks[part].copy())

    def market_of(self, layout: Layout, episode: int) -> TaskMarket:
        """The tasks, features and fixed profits of the episode's last decision (for explanations)."""
        features = self.features_of(layout, episode)
        n_agents, n_tasks = layout.config.n_agents, len(features.tasks)
        b0 = int(layout.episode_b_start[episode])
        travel = self._buffers.travel[n_agents * b0:n_agents * b0 + n_agents * n_tasks].reshape(n_agents, n_tasks)
        reward = layout.config.fire_reward * (features.column("fire") > 0)  # burning when it was priced
        return TaskMarket(features.tasks, features, reward[None, :] - travel, travel.copy())

    def tasks_of(self, layout: Layout, episode: int) -> np.ndarray:
        """The buildings the episode's last decision priced (`market_of`'s tasks, without the rest)."""
        return self._buffers.tasks[self._buffers.task_slice(layout, episode)].copy()

    def bias_of(self, layout: Layout, episode: int) -> np.ndarray:
        return self._buffers.bias[self._buffers.task_slice(layout, episode)].copy()

    def pricing_for(self, layout: Layout) -> Pricing:
        """The buffers the market prices this layout's episodes into (kept while the layout is)."""
        if self._buffers is None or self._buffers.layout is not layout:
            self._buffers = Pricing(layout)
        return self._buffers


class Pricing:
    """The market's last pricing of a batch's episodes, written by the compiled market: per
    episode its `n_tasks` tasks, their features and bias (ragged: episode e's rows start at its
    first building) and the (agents, tasks) travel seconds."""

    def __init__(self, layout: Layout) -> None:
        self.layout = layout
        total, n_agents, episodes = int(layout.episode_b_start[-1]), layout.config.n_agents, layout.n_episodes
        self.static = np.zeros((total, 2))
        self.cached_count = np.full(episodes, -1, dtype=np.int64)
        self.tasks = np.zeros(total, dtype=np.int64)
        self.n_tasks = np.zeros(episodes, dtype=np.int64)
        self.travel = np.zeros(n_agents * total)
        self.features = np.zeros((total, len(FEATURE_NAMES)))
        self.bias = np.zeros(total)
        self.decision: DecisionContext | None = None  # these buffers with the tick context they were made for
        self.decision_of: TickContext | None = None

    def task_slice(self, layout: Layout, episode: int) -> slice:
        b0 = int(layout.episode_b_start[episode])
        return slice(b0, b0 + int(self.n_tasks[episode]))


@njit(cache=True, nogil=True)
def price_batch(arrays: Arrays, world_of, episode_b_start, episodes, health, burning, asked, positions, speed,
                static, cached_count, tasks, n_tasks, travel, features):  # pragma: no cover - compiled
    """Each episode's tasks (buildings with health left), travel times (agents x tasks) and features."""
    n_agents = positions.shape[1]
    inverse_speed = 1.0 / speed
    for e in episodes:
        w = world_of[e]
        b0, b1 = episode_b_start[e], episode_b_start[e + 1]
        wb0, wb1 = arrays.b_start[w], arrays.b_start[w + 1]
        g0, n = arrays.g_start[w], b1 - b0
        count = 0
        for b in range(n):
            if health[b0 + b] > 0.0:
                tasks[b0 + count] = b
                count += 1
        n_tasks[e] = count
        own = tasks[b0:b0 + count]
        times = travel[n_agents * b0:n_agents * b0 + n_agents * count].reshape((n_agents, count))
        cols = arrays.cols[w]
        rows = (arrays.g_start[w + 1] - g0) // cols
        inverse_cell = 1.0 / arrays.cell[w]
        for a in range(n_agents):
            here = cell_of(positions[e, a, 0], positions[e, a, 1], inverse_cell, cols, rows)
            travel_row(arrays.fields, arrays.field_start[wb0:wb1], asked[b0:b1], own, here,
                       arrays.nearest_passable[g0:], cols, arrays.centroid[wb0:wb1],
                       arrays.radius[wb0:wb1], arrays.cell[w], times[a])
            for t in range(count):
                times[a, t] = times[a, t] * inverse_speed
        geo, near, around = arrays.geo_start[w], arrays.near_start[w], arrays.around_start[w]
        features_into(own, burning[b0:b1], health[b0:b1], times, arrays.relative_size[wb0:wb1],
                      arrays.near_ptr[geo:geo + n + 1], arrays.near[near:], arrays.gap[near:],
                      arrays.around_ptr[geo:geo + n + 1], arrays.around[around:], arrays.blur[around:],
                      static[b0:b1], cached_count[e:e + 1], features[b0:b0 + count])


@njit(cache=True, nogil=True)
def _allocate(episode_b_start, episodes, n_tasks, tasks, burning, travel, features, weights, use_weights, bias,
              fire_reward, targets):  # pragma: no cover - compiled
    """Each episode's tasks awarded (`award`); targets[i] for episodes[i]."""
    n_agents = targets.shape[1]
    won = np.empty(n_agents, dtype=np.int64)
    for i in range(episodes.size):
        e = episodes[i]
        b0, count = episode_b_start[e], n_tasks[e]
        lit = np.empty(count, dtype=np.bool_)
        for t in range(count):
            lit[t] = burning[b0 + tasks[b0 + t]]
        times = travel[n_agents * b0:n_agents * b0 + n_agents * count].reshape((n_agents, count))
        award(times, features[b0:b0 + count], lit, weights, use_weights, bias[b0:b0 + count], fire_reward, won)
        for a in range(n_agents):
            targets[i, a] = tasks[b0 + won[a]] if won[a] != UNASSIGNED else UNASSIGNED


@njit(cache=True, nogil=True)
def award(times, features, burning, weights, use_weights, bias, fire_reward, won):  # pragma: no cover - compiled
    """profit = reward - travel time + bias, auctioned: won[a] is agent a's task (column), or -1.

    times (agents, tasks) seconds; features (tasks, d); burning (tasks,); the bias is
    features @ weights when `use_weights` (written into `bias`), else read from it. The market
    of an episode and `firesim.rl.pettingzoo_env.MarketPolicy` both award through here.
    """
    n_agents, count = times.shape
    if use_weights:
        for t in range(count):
            total = 0.0
            for k in range(weights.size):
                total += features[t, k] * weights[k]
            bias[t] = total
    profits = np.empty((n_agents, count))
    for t in range(count):
        reward = fire_reward if burning[t] else 0.0
        for a in range(n_agents):
            profits[a, t] = (reward - times[a, t]) + bias[t]
    auction_into(profits, np.ones(count, dtype=np.int64), won)


@njit(cache=True, nogil=True)
def _space_idle(arrays: Arrays, world_of, episode_b_start, episodes, n_tasks, tasks, burning, travel, bias, spacing,
                targets):  # pragma: no cover - compiled
    """targets[i] of each episode where nothing burns, awarded again by `space_awards`."""
    n_agents = targets.shape[1]
    won = np.empty(n_agents, dtype=np.int64)
    for i in range(episodes.size):
        e = episodes[i]
        b0, count = episode_b_start[e], n_tasks[e]
        if count == 0:
            continue
        idle = True
        for b in range(b0, episode_b_start[e + 1]):
            if burning[b]:
                idle = False
                break
        if not idle:
            continue
        wb0 = arrays.b_start[world_of[e]]
        times = travel[n_agents * b0:n_agents * b0 + n_agents * count].reshape((n_agents, count))
        profits = np.empty((n_agents, count))
        centroids = np.empty((count, 2))
        for t in range(count):
            building = tasks[b0 + t]
            centroids[t, 0] = arrays.centroid[wb0 + building, 0]
            centroids[t, 1] = arrays.centroid[wb0 + building, 1]
            for a in range(n_agents):
                profits[a, t] = bias[b0 + t] - times[a, t]
        space_awards(profits, centroids, spacing, won)
        for a in range(n_agents):
            targets[i, a] = tasks[b0 + won[a]] if won[a] != UNASSIGNED else UNASSIGNED


@njit(cache=True, nogil=True)
def _decide_and_tick(now, decision, changing):  # pragma: no cover - compiled
    """`MarketController.decide` of a job's episodes (a linear policy's market: `price_batch`,
    `_allocate`, `_space_idle`) into its targets and heading, then their tick
    (`environment._tick_job`, whose count of aftershocks struck it returns). The positions are
    the state's until the tick moves them."""
    health, burning, asked = now
    static, cached_count, tasks, n_tasks, travel, features, weights, bias, fire_reward, spacing = decision.kept
    context = decision.tick
    arrays, world_of, episode_b_start, episodes, positions, speed, targets, heading = \
        environment.decision_inputs(context, changing)
    decided = np.empty((episodes.size, targets.shape[1]), dtype=np.int64)
    price_batch(arrays, world_of, episode_b_start, episodes, health, burning, asked, positions, speed, static,
                cached_count, tasks, n_tasks, travel, features)
    _allocate(episode_b_start, episodes, n_tasks, tasks, burning, travel, features, weights, True, bias, fire_reward,
              decided)
    if spacing != 0.0:
        _space_idle(arrays, world_of, episode_b_start, episodes, n_tasks, tasks, burning, travel, bias, spacing,
                    decided)
    for i in range(episodes.size):
        for a in range(decided.shape[1]):
            targets[episodes[i], a] = decided[i, a]
            heading[episodes[i], a] = decided[i, a] != UNASSIGNED
    return environment._tick_job(context, changing)
