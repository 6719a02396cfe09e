"""A Gymnasium VectorEnv over the batched core: `num_envs` fire episodes stepped in lockstep.

One joint action per episode: an (agents,) array of building slots (`slots`: hold, as is a
padding slot), so the batch's action is (num_envs, agents). Observations are (num_envs, agents,
observation_size) (`firesim.control.observation`), or with `team=True` (the form of
`firesim/Fire-v0`) each episode's global state, (num_envs, state_size); the infos carry
`action_mask` (num_envs, agents, slots + 1); rewards are the change in each episode's value
remaining. Seeded the
Gymnasium way: `reset(seed=S)` plays episode i as `firesim run --seed S+i`; an episode that
ends is reset on the next step (next-step autoreset: that step ignores its action and returns
its first observation, reward 0), with a seed drawn from its own stream.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from firesim.control.observation import Observer, observation_bounds, state_bounds, team_state
from firesim.core import environment
from firesim.core.batch import replaced, with_room
from firesim.core.environment import Layout
from firesim.core.limits import LIMITS
from firesim.rl.settings import EnvSettings, checked_seed, next_seed
from market import UNASSIGNED

MEMORY_BUDGET = 8 * 2**30  # bytes of worlds a vector env may keep (a 2-core, 24 GiB machine runs several)


class FireVectorEnv(VectorEnv):
    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP}  # `same_step=True`: AutoresetMode.SAME_STEP

    def __init__(self, num_envs: int, world: str | Path = "random", agents: int = 3, buildings: int = 18,
                 ticks: int | None = None, max_cycles: int | None = None, max_buildings: int | None = None,
                 team: bool = False, same_step: bool = False) -> None:
        self.num_envs = LIMITS["num_envs"].check("num_envs", num_envs)
        self.same_step = bool(same_step)  # an ended episode restarts in the step that ends it (final_obs in infos)
        if self.same_step:
            self.metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}
        self.settings = EnvSettings.checked(world, agents, buildings, ticks, max_cycles, max_buildings)
        self._check_memory()
        self.n_buildings, self.slots = self.settings.n_buildings, self.settings.slots
        self.hold, self.team = self.slots, bool(team)
        low, high = observation_bounds(self.slots)
        if self.team:
            self.single_observation_space = spaces.Box(*state_bounds(agents, self.slots), dtype=np.float64)
        else:
            self.single_observation_space = spaces.Box(np.tile(low, (agents, 1)), np.tile(high, (agents, 1)),
                                                       dtype=np.float64)
        self.single_action_space = spaces.MultiDiscrete(np.full(agents, self.slots + 1))
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._models: dict = {}
        self._observer = Observer()
        self._observations = np.zeros((self.num_envs, agents, low.size))
        self._masks = np.zeros((self.num_envs, agents, self.slots + 1), dtype=np.int8)
        self._streams = [np.random.default_rng() for _ in range(self.num_envs)]
        self.layout: Layout | None = None
        self.state: environment.BatchState | None = None
        self.episode_ids = np.zeros(self.num_envs, dtype=np.int64)  # per slot, episodes begun there
        self.seeds_played = np.zeros(self.num_envs, dtype=np.int64)
        self._ended = np.zeros(self.num_envs, dtype=bool)
        self._weights_of: Layout | None = None

    def reset(self, *, seed: int | list[int] | None = None, options: dict | None = None):
        """Begin every episode afresh: seed S (episode i plays S + i), a list (one each) or None."""
        if seed is not None:
            seeds = [checked_seed(seed + i) for i in range(self.num_envs)] if not isinstance(seed, list | tuple) \
                else [checked_seed(s) for s in seed]
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed: expected {self.num_envs} seeds, got {len(seeds)}")
            self._streams = [np.random.default_rng(s) for s in seeds]
        else:
            seeds = [next_seed(stream) for stream in self._streams]
        layout, self.state = self._fresh(seeds)
        self.layout = with_room(layout)
        self.seeds_played[:] = seeds
        self.episode_ids += 1
        self._ticks = np.zeros(self.num_envs, dtype=np.int64)
        self._ended[:] = False
        self._values = self._outcomes()[0]
        return self._observe(), self._infos()

    def step(self, actions):
        if self.state is None:
            raise RuntimeError("call reset() first")
        actions = np.asarray(actions)
        expected = (self.num_envs, self.settings.agents)
        if actions.shape != expected or actions.dtype.kind not in "iu" or actions.min() < 0 \
                or actions.max() > self.hold:
            raise ValueError(f"actions: expected {expected} whole numbers from 0 to {self.hold} "
                             f"({self.hold}: hold), got shape {actions.shape} of {actions.dtype}")
        targets = np.where(actions >= self.n_buildings, UNASSIGNED, actions).astype(np.int64)  # hold, or padding
        stale = self._step(targets)
        self._ticks += 1
        restart = np.flatnonzero(self._ended)
        if restart.size:
            self._restart(restart)
            stale = np.union1d(stale, restart)
        if stale.size:
            self._observe_rows(stale)
        values, terminated = self._outcomes()
        rewards = values - self._values
        rewards[restart] = 0.0
        self._values = values
        truncated = self._ticks >= self.settings.ticks
        truncated &= ~terminated
        self._ended = terminated | truncated
        if self.same_step and self._ended.any():
            return self._restart_now(rewards, terminated, truncated)
        return self._observed(), rewards, terminated, truncated, self._infos()

    def _step(self, targets: np.ndarray) -> np.ndarray:
        """Step every episode; returns the slots whose kept observations are not of the new state
        (none where they were made inside the compiled tick, `Observer.step_and_observe`). The
        observations go into a fresh array (the last one is the caller's now: `_observed`)."""
        if not self.team:
            self._observations = np.empty_like(self._observations)
        stepped = self._observer.step_and_observe(self.layout, self.state, targets, self._observations, self._masks)
        if stepped is not None:
            self.state = stepped
            return np.empty(0, dtype=np.int64)
        self.state = environment.step(self.layout, self.state, targets)
        return np.arange(self.num_envs)

    def _restart_now(self, rewards, terminated, truncated):
        """Same-step autoreset: the ended episodes' last observations go to infos["final_obs"],
        fresh episodes take their slots, and the observations returned are their first."""
        ended = np.flatnonzero(self._ended)
        final = dict(zip(ended.tolist(), self._observed()[ended], strict=True))  # of the step's state (a copy)
        self._restart(ended)
        self._ended[:] = False
        self._values = self._outcomes()[0]
        self._observe_rows(ended)
        observations, infos = self._observed(), self._infos()  # the fresh episodes' masks
        infos["final_obs"] = np.empty(self.num_envs, dtype=object)
        for i in ended:
            infos["final_obs"][i] = final[i]
        infos["_final_obs"] = np.isin(np.arange(self.num_envs), ended)
        return observations, rewards, terminated, truncated, infos

    def _check_memory(self) -> None:
        """Refuse, with the estimate, a batch whose worlds would not fit: each generated episode
        keeps its own world (its navigation fields, grid and heat kernel)."""
        model = self.settings.model(0, {})
        per_world = model.navigation.fields.nbytes + model.fire_grid.kernel.data.nbytes * 3 + model.grid.n_cells * 200
        worlds = 1 if self.settings.loaded_world is not None else self.num_envs
        need = per_world * worlds
        if need > MEMORY_BUDGET:
            raise ValueError(f"num_envs: {self.num_envs:,} episodes of generated towns need about {need / 2**30:.1f} "
                             f"GiB for their worlds, more than {MEMORY_BUDGET / 2**30:g} GiB; use fewer, or one "
                             "world file for all")

    @property
    def action_masks(self) -> np.ndarray:
        """(num_envs, agents, slots + 1) int8: the current action masks, as in the infos."""
        return self._masks.copy()

    @property
    def value_remaining(self) -> np.ndarray:
        """(num_envs,) each episode's value remaining, as `firesim run --json` reports it."""
        return np.array([environment.value_remaining(self.layout, self.state, e) for e in range(self.num_envs)])

    # ------------------------------------------------------------------ inside

    def _fresh(self, seeds: list[int]):
        models = [self.settings.model(s, self._models) for s in seeds]
        distinct = list({id(m): m for m in models}.values())  # a world file's model serves every episode
        position = {id(m): k for k, m in enumerate(distinct)}
        layout = Layout(distinct, [position[id(m)] for m in models])
        return layout, environment.reset(layout, seeds)

    def _restart(self, slots: np.ndarray) -> None:
        """Replace the episodes in these slots by fresh ones (next-step autoreset)."""
        seeds = [next_seed(self._streams[i]) for i in slots]
        layout, state = self._fresh(seeds)
        self.layout, self.state = replaced(self.layout, self.state, slots, layout, state)
        self.seeds_played[slots] = seeds
        self.episode_ids[slots] += 1
        self._ticks[slots] = 0

    def _outcomes(self) -> tuple[np.ndarray, np.ndarray]:
        """Per episode, its value remaining for the rewards (equal to `value_remaining` but for
        the rounding of the sums' order) and whether it is `environment.settled`, for the whole
        batch in one compiled pass."""
        layout = self.layout
        if self._weights_of is not layout:
            sizes = np.concatenate([layout.model(e).sizes / layout.model(e).sizes.sum()
                                    for e in range(layout.n_episodes)])
            self._weights, self._weights_of = sizes, layout
        values, settled = np.empty(self.num_envs), np.empty(self.num_envs, dtype=bool)
        environment.outcomes(layout, self.state, self._weights, values, settled)
        return values, settled

    def _observe(self) -> np.ndarray:
        """The observations of the current state (a fresh array), the masks kept for the infos."""
        if not self.team:
            self._observations = np.empty_like(self._observations)
        self._observer.observe(self.layout, self.state, np.arange(self.num_envs), self._observations, self._masks)
        return self._observed()

    def _observe_rows(self, slots: np.ndarray) -> None:
        """The observations and masks of these slots' episodes made again (fresh ones)."""
        self._observer.observe(self.layout, self.state, slots, self._observations, self._masks, rows=slots)

    def _observed(self) -> np.ndarray:
        """The kept observations, as returned: each step writes a fresh array (`_step`), so the
        caller may keep it; in team form, each episode's state made from them."""
        return team_state(self._observations, self.slots) if self.team else self._observations

    def _infos(self) -> dict:
        return {"action_mask": self._masks.copy()}
