"""Many episodes in lockstep: the environment core stepped by each episode's controller.

Episodes that share a controller (every learned-policy episode of a comparison, say) are
decided together in one compiled pass; an expert decides for its own episode.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np

from firesim.core import environment
from firesim.core.environment import Arrays, BatchState, Layout, WorldModel


@runtime_checkable
class DecidesInTheTick(Protocol):
    """A controller that can decide inside the compiled tick (the market of a linear policy):
    the next state of the whole batch, or None where it cannot."""

    def decide_and_step(self, layout: Layout, state: BatchState) -> BatchState | None: ...


def run_batch(layout: Layout, seeds: Sequence[int | np.random.SeedSequence], controllers: Sequence, ticks: int,
              on_tick=None) -> list[float]:
    """Play every episode of the layout for `ticks` ticks, episode e with seeds[e] and
    controllers[e]; returns each episode's value remaining. on_tick(state) after each tick."""
    state = environment.reset(layout, seeds)
    groups: dict[int, tuple[object, list[int]]] = {}
    for e, controller in enumerate(controllers):
        groups.setdefault(id(controller), (controller, []))[1].append(e)
    plan = [(controller, np.array(episodes, dtype=np.int64)) for controller, episodes in groups.values()]
    for _ in range(ticks):
        state = step_all(layout, state, plan)
        if on_tick is not None:
            on_tick(state)
    return [environment.value_remaining(layout, state, e) for e in range(layout.n_episodes)]


def step_all(layout: Layout, state: BatchState, plan: Sequence[tuple[object, np.ndarray]]) -> BatchState:
    """One tick: every controller decides for its episodes, then the core steps them all (in
    one compiled call where one market decides for every episode)."""
    if len(plan) == 1 and len(plan[0][1]) == layout.n_episodes and isinstance(plan[0][0], DecidesInTheTick):
        stepped = plan[0][0].decide_and_step(layout, state)
        if stepped is not None:
            return stepped
    targets = np.empty(state.targets.shape, dtype=np.int64)
    for controller, episodes in plan:
        targets[episodes] = controller.decide(layout, state, episodes)
    return environment.step(layout, state, targets)


# ------------------------------------------------------------------ regrouping episodes

_PER_CELL = ("fuel", "intensity")
_PER_BUILDING = ("health", "burning", "asked", "previous_burning", "previous_health")
_PER_EPISODE = ("positions", "targets", "working", "resting", "previous_targets")
_STREAMS = ("struck", "fire_rngs", "aftershock_rngs", "bodies")


def regroup(pieces: Sequence[tuple[Layout, BatchState, int]]) -> tuple[Layout, BatchState]:
    """One batch of the given episodes (layout, state, episode index), in that order, each
    carrying on exactly where it was: how a vector env replaces the episodes that ended with
    fresh ones. The batch's tick is the first piece's (ticks are per batch, never read by the
    dynamics). Worlds are shared by identity; the pieces' streams move on with the new batch."""
    return Layout(*_worlds_of(pieces)), _regrouped_state(pieces)


def _worlds_of(pieces: Sequence[tuple[Layout, BatchState, int]]) -> tuple[list[WorldModel], list[int]]:
    """The distinct worlds the pieces' episodes play, in order of first use, and each episode's world."""
    models: list[WorldModel] = []
    index: dict[int, int] = {}
    for layout, _, e in pieces:
        model = layout.model(e)
        if id(model) not in index:
            index[id(model)] = len(models)
            models.append(model)
    return models, [index[id(layout.model(e))] for layout, _, e in pieces]


def _regrouped_state(pieces: Sequence[tuple[Layout, BatchState, int]]) -> BatchState:
    runs = _runs(pieces)
    values = {}
    for name in _PER_CELL:
        values[name] = np.concatenate([getattr(state, name)[layout.episode_c_start[first]:layout.episode_c_start[end]]
                                       for layout, state, first, end in runs])
    for name in _PER_BUILDING:
        values[name] = np.concatenate([getattr(state, name)[layout.episode_b_start[first]:layout.episode_b_start[end]]
                                       for layout, state, first, end in runs])
    for name in _PER_EPISODE:
        values[name] = np.concatenate([getattr(state, name)[first:end] for _, state, first, end in runs])
    for name in _STREAMS:
        values[name] = tuple(item for _, state, first, end in runs for item in getattr(state, name)[first:end])
    return BatchState(tick=pieces[0][1].tick, **values)


def _runs(pieces: Sequence[tuple[Layout, BatchState, int]]) -> list[tuple[Layout, BatchState, int, int]]:
    """The pieces as runs of consecutive episodes of one state, (layout, state, first, end): a
    batch with a few episodes replaced is a few slices of the old one's arrays, not one per episode."""
    runs: list[list] = []
    for layout, state, e in pieces:
        if runs and runs[-1][1] is state and runs[-1][3] == e:
            runs[-1][3] = e + 1
        else:
            runs.append([layout, state, e, e + 1])
    return [tuple(run) for run in runs]


# ------------------------------------------------------------------ replacing episodes in place

# Static arrays of a layout, by how two layouts' arrays join: per element (world-relative
# indices, end to end), per world, and offsets per world into another array.
_PER_ELEMENT = ("relative_size", "first_cell", "cell_count", "centroid", "radius", "field_start", "building_of_cell",
                "k_indptr", "k_indices", "k_weights", "move_mask", "nearest_passable", "near_ptr",
                "near", "gap", "around_ptr", "around", "blur", "fields")
_PER_WORLD = ("cols", "cell", "eager", "step_length")
_OFFSETS_INTO = {"k_start": "k_indptr", "geo_start": "near_ptr", "k_data_start": "k_indices", "near_start": "near",
                 "around_start": "around"}
_STARTS = ("b_start", "c_start", "g_start")  # (W+1,) bounds


ROOM = 3  # a replacing batch's buffers hold three times its live worlds' arrays (`Growth`)


class Growth:
    """Buffers with room to spare behind a layout's per-element arrays, so the next layout's
    worlds are appended after them rather than everything copied again; `used` is how much of
    each buffer the newest layout made from them takes. They never grow: a batch whose fresh
    worlds no longer fit is rebuilt of its live worlds alone (`replaced`), from the buffers'
    start, which frees the room the worlds no episode plays any more took and keeps their
    pages, already faulted in (fresh pages cost a fresh episode ~2.6 ms of its ~13)."""

    def __init__(self, arrays: Arrays, room: int = ROOM) -> None:
        self.buffers = {}
        for name in _PER_ELEMENT:
            part = getattr(arrays, name)
            self.buffers[name] = np.empty((max(room * len(part), 16), *part.shape[1:]), dtype=part.dtype)
            self.buffers[name][: len(part)] = part
        self.used = {name: len(getattr(arrays, name)) for name in _PER_ELEMENT}

    def extends(self, arrays: Arrays) -> bool:
        """Whether these arrays are the newest made from the buffers (so appending keeps them valid)."""
        return all(len(getattr(arrays, name)) == self.used[name]
                   and np.shares_memory(getattr(arrays, name)[:1], self.buffers[name]) for name in _PER_ELEMENT
                   if self.used[name])

    def fits(self, arrays: Arrays) -> bool:
        """Whether these arrays can be appended without outgrowing the buffers."""
        return all(self.used[name] + len(getattr(arrays, name)) <= len(self.buffers[name]) for name in _PER_ELEMENT)

    def append(self, name: str, part: np.ndarray) -> np.ndarray:
        """The buffer's used part with `part` after it (a view); it must fit (`fits`)."""
        used, buffer = self.used[name], self.buffers[name]
        if used + len(part) > len(buffer):
            raise ValueError(f"{name}: {len(part)} more elements do not fit behind {used} in {len(buffer)}")
        buffer[used:used + len(part)] = part
        self.used[name] = used + len(part)
        return buffer[: used + len(part)]


def with_room(layout: Layout) -> Layout:
    """The layout, its per-element arrays moved into buffers with room to append (`Growth`): for
    a batch whose episodes will be replaced (`replaced`), so that replacements append the fresh
    worlds instead of copying them all."""
    if layout.growth is None and layout.all_eager:
        growth = Growth(layout.arrays)
        layout.arrays = layout.arrays._replace(**{name: growth.buffers[name][: growth.used[name]]
                                                  for name in _PER_ELEMENT})
        layout.growth = growth
    return layout


def joined(first: Layout, second: Layout, world_of: np.ndarray) -> Layout:
    """A layout of first's worlds, then second's, episode e playing world world_of[e] of that
    list; second's static arrays are appended to first's buffers (`Growth`), which must be
    first's newest and have room for them (`appendable`)."""
    if not appendable(first, second):
        raise ValueError("the second layout's arrays cannot be appended to the first's buffers")
    models = first.models + second.models
    growth, a, b = first.growth, first.arrays, second.arrays
    values = {}
    for name in _PER_ELEMENT:
        part = getattr(b, name)
        if name == "field_start":  # absolute offsets into fields
            part = np.where(part >= 0, part + len(a.fields), -1)
        values[name] = growth.append(name, part)
    for name in _PER_WORLD:
        values[name] = np.concatenate([getattr(a, name), getattr(b, name)])
    for name, into in _OFFSETS_INTO.items():
        values[name] = np.concatenate([getattr(a, name), getattr(b, name) + len(getattr(a, into))])
    for name in _STARTS:
        values[name] = np.concatenate([getattr(a, name)[:-1], getattr(b, name) + getattr(a, name)[-1]])
    layout = Layout(models, world_of, arrays=Arrays(**values))
    layout.growth = growth
    return layout


def appendable(first: Layout, second: Layout) -> bool:
    """Whether second's worlds can be appended to first's buffers: both eagerly priced (lazy
    fields grow in place, `Layout.ask`), first the newest layout made from its buffers (an
    older one's would be overwritten), and room left."""
    return _newest(first, second) and first.growth.fits(second.arrays)


def _newest(first: Layout, second: Layout) -> bool:
    """Both eagerly priced, and first the newest layout made from its buffers."""
    growth = first.growth
    return first.all_eager and second.all_eager and growth is not None and growth.extends(first.arrays)


def _rebuilt_in_place(growth: Growth, models: list[WorldModel], world_of: list[int]) -> Layout | None:
    """A layout of these worlds in the growth's buffers, from their start (every layout made
    from them before is overwritten), or None where the worlds do not fit."""
    arrays = environment.batch_arrays(models, into=growth.buffers)
    if arrays is None:
        return None
    growth.used = {name: len(getattr(arrays, name)) for name in _PER_ELEMENT}
    layout = Layout(models, world_of, arrays=arrays)
    layout.growth = growth
    return layout


def replaced(layout: Layout, state: BatchState, slots: np.ndarray, fresh_layout: Layout,
             fresh_state: BatchState) -> tuple[Layout, BatchState]:
    """The batch with the episodes in `slots` replaced by fresh_layout's (in order), the others
    carrying on: `regroup`, but the fresh worlds appended to the batch's buffers (`with_room`).
    Worlds no episode plays any more stay until the buffers are full; then the batch is rebuilt
    of the live ones alone in the same buffers, which invalidates every layout made from them
    before (a vector env keeps only its newest). A fresh episode of a world the batch holds
    already plays it there. A batch of lazily priced worlds is rebuilt each time (its fields
    grow in place)."""
    n = layout.n_episodes
    if fresh_layout.n_episodes != len(slots):
        raise ValueError(f"{len(slots)} slots to replace, but {fresh_layout.n_episodes} fresh episodes")
    fresh = dict(zip(slots.tolist(), range(len(slots)), strict=True))
    pieces = [(fresh_layout, fresh_state, fresh[i]) if i in fresh else (layout, state, i) for i in range(n)]
    held = {id(model): w for w, model in enumerate(layout.models)}
    if layout.all_eager and all(id(model) in held for model in fresh_layout.models):
        # Worlds the batch holds already (a world file's, which every episode plays): point at them.
        world_of = layout.world_of.copy()
        world_of[slots] = [held[id(fresh_layout.model(k))] for k in range(len(slots))]
        same = Layout(layout.models, world_of, arrays=layout.arrays)
        same.growth = layout.growth
        return same, _regrouped_state(pieces)
    if not appendable(layout, fresh_layout):
        models, world_of = _worlds_of(pieces)
        rebuilt = _rebuilt_in_place(layout.growth, models, world_of) if _newest(layout, fresh_layout) else None
        if rebuilt is None:
            rebuilt = with_room(Layout(models, world_of))
        return rebuilt, _regrouped_state(pieces)
    world_of = layout.world_of.copy()
    world_of[slots] = len(layout.models) + fresh_layout.world_of
    return joined(layout, fresh_layout, world_of), _regrouped_state(pieces)
