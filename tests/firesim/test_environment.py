"""The environment core: a state value, step(layout, state, targets), batches in lockstep."""

from dataclasses import replace

import numpy as np
import pytest
from numba import njit
from scipy import sparse
from scipy.sparse.csgraph import dijkstra

from firesim.control.episode import Simulation, make_simulation
from firesim.control.expert import Expert, Situation
from firesim.control.market import MarketController
from firesim.core import environment, navigation, streams
from firesim.core.batch import run_batch, step_all
from firesim.core.environment import EpisodeSeeds, Layout, SimConfig, WorldModel
from firesim.core.fire import advance
from firesim.learning.training import train_policy
from firesim.world.files import load_world
from firesim.world.grid import Grid
from firesim.world.maps import resolve_world_path
from firesim.world.town import generate_world
from market import UNASSIGNED

CONFIG = SimConfig()


def trajectory(sim: Simulation, ticks: int) -> list[tuple]:
    out = []
    for _ in range(ticks):
        sim.step()
        out.append((sim.positions.copy(), sim.health.copy(), sim.targets.copy()))
    return out


@pytest.fixture(scope="module")
def learned():
    return train_policy(iterations=200).policy


def test_every_episode_of_a_mixed_batch_is_the_episode_run_alone(learned):
    """Different worlds (generated and a real map), seeds and policies, stepped together."""
    town = load_world(resolve_world_path("kouvola_30"))
    worlds = [generate_world(18, EpisodeSeeds.from_seed(s).world) for s in (3, 4)] + [town]
    models = [WorldModel(w, CONFIG) for w in worlds]
    world_of = [0, 0, 1, 2, 2]
    seeds = [3, 3, 4, 11, 12]
    market, steered = MarketController(), MarketController(learned)
    controllers = [market, steered, market, steered, market]
    layout = Layout(models, world_of)
    state = environment.reset(layout, seeds)
    plan = [(market, np.array([0, 2, 4])), (steered, np.array([1, 3]))]
    ticks = 150
    batched = []
    for _ in range(ticks):
        state = step_all(layout, state, plan)
        batched.append(state)
    for e, (w, seed, controller) in enumerate(zip(world_of, seeds, controllers, strict=True)):
        alone = trajectory(Simulation(models[w], seed, controller.policy), ticks)
        for tick, (positions, health, targets) in enumerate(alone):
            np.testing.assert_array_equal(batched[tick].positions[e], positions)
            np.testing.assert_array_equal(batched[tick].health[layout.buildings(e)], health)
            np.testing.assert_array_equal(batched[tick].targets[e], targets)
    values = run_batch(layout, seeds, controllers, ticks)
    assert values == [environment.value_remaining(layout, batched[-1], e) for e in range(5)]


STATE_ARRAYS = ("fuel", "intensity", "health", "burning", "positions", "targets", "working", "resting", "asked",
                "previous_burning", "previous_health", "previous_targets")


@pytest.mark.parametrize("policy", ["default", "iterated"])
def test_the_market_decided_inside_the_tick_is_decide_then_step(policy):
    """`decide_and_step` (one compiled call per part of the batch) against `decide` then
    `environment.step`, every array of the state, tick for tick, on a batch of 40 episodes
    (two parts, on two threads when the machine has them), aftershocks and waiting apart included."""
    from firesim.control.names import resolve_policy

    config = replace(SimConfig(), fire=replace(SimConfig().fire, aftershock_rate=0.02))
    models = [WorldModel(generate_world(18, EpisodeSeeds.from_seed(s).world), config) for s in range(20)]
    world_of = np.arange(40) % 20
    runs = []
    for fused in (True, False):
        controller = MarketController(resolve_policy(policy))
        layout = Layout(models, world_of)
        state = environment.reset(layout, list(range(40)))
        states = []
        for _ in range(150):
            if fused:
                state = controller.decide_and_step(layout, state)
                assert state is not None
            else:
                state = environment.step(layout, state, controller.decide(layout, state, layout.episodes))
            states.append(state)
        runs.append(states)
    assert any(s.size for state in runs[0] for s in state.struck), "no aftershock struck: the test lost its case"
    for a, b in zip(*runs, strict=True):
        for name in STATE_ARRAYS:
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
        assert a.tick == b.tick
        assert all(np.array_equal(x, y) for x, y in zip(a.struck, b.struck, strict=True))


def test_the_market_decides_apart_from_the_tick_where_it_cannot_inside(monkeypatch):
    """A policy asked for its bias in Python, a lazily priced world, spaces stepped through
    pymunk: `decide_and_step` says None, and `Simulation.step` decides and steps apart."""
    from firesim.core import physics
    from learner.boosting import BoostedPolicy

    model = WorldModel(generate_world(18, EpisodeSeeds.from_seed(4).world), CONFIG)
    layout = Layout([model])
    state = environment.reset(layout, [4])
    assert MarketController().decide_and_step(layout, state) is not None
    trees = BoostedPolicy("firesim", ("fire",), [], weights=np.zeros(1))
    assert MarketController(trees).decide_and_step(layout, state) is None
    monkeypatch.setattr(physics.Handles, "__init__", _through_pymunk)
    physics.handles.clear()
    assert MarketController().decide_and_step(layout, environment.reset(layout, [4])) is None
    physics.handles.clear()
    monkeypatch.undo()
    monkeypatch.setattr(navigation, "EAGER_LIMIT", 4)
    lazy = Layout([WorldModel(model.world, CONFIG)])
    assert MarketController().decide_and_step(lazy, environment.reset(lazy, [4])) is None


def test_a_layout_pickles_and_its_copy_ticks_as_it_does():
    """The tick context (a compiled object) is not pickled: a copy of the layout makes its own."""
    import pickle

    layout = Layout([WorldModel(generate_world(18, EpisodeSeeds.from_seed(6).world), CONFIG)])
    state = environment.reset(layout, [6])
    controller = MarketController()
    stepped = controller.decide_and_step(layout, state.copy())
    copied = pickle.loads(pickle.dumps(layout))
    assert copied.tick_context(state) is not layout.tick_context(state)
    again = MarketController().decide_and_step(copied, state.copy())
    np.testing.assert_array_equal(stepped.fuel, again.fuel)
    np.testing.assert_array_equal(stepped.positions, again.positions)


def test_step_leaves_the_old_state_as_it_was_and_a_copy_branches():
    layout = Layout([WorldModel(generate_world(18, EpisodeSeeds.from_seed(5).world), CONFIG)])
    state = environment.reset(layout, [5])
    controller = MarketController()
    for _ in range(30):
        state = environment.step(layout, state, controller.decide(layout, state, [0]))
    frozen = {name: getattr(state, name).copy() for name in ("fuel", "intensity", "health", "positions", "targets")}
    branch = state.copy()
    a = environment.step(layout, state, controller.decide(layout, state, [0]))
    b = environment.step(layout, branch, controller.decide(layout, branch, [0]))
    for name, value in frozen.items():
        np.testing.assert_array_equal(getattr(state, name), value)  # stepping made a new state
    np.testing.assert_array_equal(a.fuel, b.fuel)  # the branch replays the same streams
    np.testing.assert_array_equal(a.positions, b.positions)
    assert a.tick == state.tick + 1


def test_the_core_knows_no_policy_targets_come_from_outside():
    sim = make_simulation(2, CONFIG)
    hold = np.full(CONFIG.n_agents, UNASSIGNED)
    for _ in range(20):
        sim.step(hold)
    assert not sim.working.any() and (sim.targets == UNASSIGNED).all()


def test_a_large_world_shared_in_a_batch_prices_each_episode_by_its_own_history(monkeypatch):
    """In a lazily priced world an episode uses the exact field of a building only once it has
    asked for it, so another episode of the same world computing fields changes nothing."""
    monkeypatch.setattr(navigation, "EAGER_LIMIT", 4)
    model = WorldModel(generate_world(18, EpisodeSeeds.from_seed(8).world), CONFIG)
    assert not model.navigation.eager
    alone = [trajectory(Simulation(WorldModel(model.world, CONFIG), seed), 120) for seed in (8, 9)]
    layout = Layout([model], [0, 0])
    state = environment.reset(layout, [8, 9])
    controller = MarketController()
    for tick in range(120):
        state = step_all(layout, state, [(controller, np.array([0, 1]))])
        for e in (0, 1):
            np.testing.assert_array_equal(state.positions[e], alone[e][tick][0])
            np.testing.assert_array_equal(state.health[layout.buildings(e)], alone[e][tick][1])


def test_fields_computed_outside_the_batch_change_none_of_its_episodes(monkeypatch):
    """A batch of one world reads its world's fields in place; fields the world computes for
    someone else (the expert, an explanation) grow that array under it, and change nothing."""
    monkeypatch.setattr(navigation, "EAGER_LIMIT", 4)
    model = WorldModel(generate_world(18, EpisodeSeeds.from_seed(8).world), CONFIG)
    alone = trajectory(Simulation(WorldModel(model.world, CONFIG), 8), 120)
    layout = Layout([model])
    state = environment.reset(layout, [8])
    controller = MarketController()
    first = None
    for tick in range(120):
        if tick == 5:
            model.navigation.ensure(np.arange(3))
            first = model.navigation.fields
        if tick == 40:  # every field: the world's array grows while the batch reads the old one
            model.navigation.ensure(np.arange(18))
        state = step_all(layout, state, [(controller, np.array([0]))])
        np.testing.assert_array_equal(state.positions[0], alone[tick][0])
        np.testing.assert_array_equal(state.health, alone[tick][1])
    assert model.navigation.fields is not first  # it did grow


def test_the_moves_are_their_definition_on_random_grids():
    """The compiled moves: a move is open when its neighbour is passable (a diagonal also needs
    the two orthogonal neighbours it passes between), as numpy's shifted masks say."""
    rng = np.random.default_rng(1)
    offsets = navigation._OFFSETS
    for trial in range(30):
        rows, cols = (int(n) for n in rng.integers(1, 30, size=2))
        passable = rng.random((rows, cols)) < rng.uniform(0.2, 1.0)
        padded = np.zeros((rows + 2, cols + 2), dtype=bool)
        padded[1:-1, 1:-1] = passable
        want = np.stack([padded[1 + dr:rows + 1 + dr, 1 + dc:cols + 1 + dc] for dr, dc in offsets], axis=-1)
        for k, (a, b) in {4: (0, 1), 5: (1, 2), 6: (2, 3), 7: (3, 0)}.items():
            want[:, :, k] &= want[:, :, a] & want[:, :, b]
        want = want.reshape(rows * cols, 8)
        grid = Grid(2.0, (rows, cols), np.full((rows, cols), -1, np.int32), passable, ())
        nav = navigation.NavigationFields(grid)
        np.testing.assert_array_equal(nav.moves, want, err_msg=f"grid {trial}")
        np.testing.assert_array_equal(nav.move_mask, np.packbits(want, axis=1, bitorder="little")[:, 0])
        cells = np.arange(rows * cols)
        centres = np.array([navigation.centre_of(c, cols, grid.cell) for c in cells]).reshape(-1, 2)
        np.testing.assert_array_equal(centres, grid.centres(cells))  # the kernels' centres are the grid's


def test_navigation_fields_are_scipys_dijkstra_on_random_grids():
    rng = np.random.default_rng(0)
    for trial in range(20):
        rows, cols = rng.integers(3, 25, size=2)
        passable = rng.random((rows, cols)) < 0.75
        flat = np.flatnonzero(passable.ravel())
        ring = rng.choice(flat, size=min(3, flat.size), replace=False) if flat.size else np.empty(0, np.int64)
        grid = Grid(2.0, (int(rows), int(cols)), np.full((rows, cols), -1, np.int32), passable, (ring,))
        nav = navigation.NavigationFields(grid)
        moves = nav.moves
        neighbour = np.arange(rows * cols)[:, None] + navigation._OFFSETS[:, 0] * cols + navigation._OFFSETS[:, 1]
        source = [u for u in range(rows * cols) for k in (0, 1, 4, 5) if moves[u, k] and passable.ravel()[u]]
        target = [neighbour[u, k] for u in range(rows * cols) for k in (0, 1, 4, 5)
                  if moves[u, k] and passable.ravel()[u]]
        weight = [nav.step_length[k] for u in range(rows * cols) for k in (0, 1, 4, 5)
                  if moves[u, k] and passable.ravel()[u]]
        graph = sparse.csr_matrix((weight, (source, target)), shape=(rows * cols,) * 2)
        want = (dijkstra(graph, directed=False, indices=ring, min_only=True) if ring.size
                else np.full(rows * cols, np.inf))
        want[~passable.ravel()] = np.inf
        np.testing.assert_array_equal(nav.distance(0), want.astype(np.float32), err_msg=f"grid {trial}")


def test_fields_begun_on_the_pool_are_the_fields_waited_for():
    """A world model builds its fields on the pool while it builds the rest (`wait=False`):
    the same fields, every method waiting for them first."""
    for seed in range(6):
        grid = WorldModel(generate_world(18, EpisodeSeeds.from_seed(seed).world), CONFIG).grid
        waited = navigation.NavigationFields(grid)
        begun = navigation.NavigationFields(grid, wait=False)
        assert begun.known == len(grid.reach)  # waits
        np.testing.assert_array_equal(begun.fields, waited.fields)
        np.testing.assert_array_equal(begun.field_start, waited.field_start)
        later = navigation.NavigationFields(grid, wait=False)
        np.testing.assert_array_equal(later.distance(3), waited.distance(3))


def test_started_jobs_each_run_once_and_come_back_in_order():
    """`threads.Started`: whichever thread takes a job, each runs once, results in the jobs' order."""
    from firesim.core import threads

    def square(k: int, ran: list[int]) -> int:
        ran.append(k)
        return k * k

    for count in (0, 1, 2, 7, 40):
        ran: list[int] = []
        started = threads.Started(square, [(k, ran) for k in range(count)])
        assert started.join() == [k * k for k in range(count)]
        assert sorted(ran) == list(range(count))


def test_an_expert_rollout_is_the_environments_fire_draw_for_draw():
    """With nobody fighting the fire, a rollout's future is the environment's fire fed the same draws."""
    sim = make_simulation(6, replace(CONFIG, fire=replace(CONFIG.fire, aftershock_rate=0.0)))
    for _ in range(40):
        sim.step()
    now = Situation.of(sim.layout, sim.state, 0)
    expert = Expert(replace(Expert().settings, horizon=60))
    fire_grid = sim.fire_grid
    in_play = np.flatnonzero(expert._in_play(now)[fire_grid.building_of_cell])
    draws = np.random.default_rng(expert.settings.seed).random((60, 1, in_play.size))
    value = expert.rollout(now, np.full((1, CONFIG.n_agents), UNASSIGNED))[0]
    fuel, intensity = sim.state.fuel.copy(), sim.state.intensity.copy()
    for step in range(60):
        step_draws = np.ones(fire_grid.n_cells)  # cells out of play never ignite here ...
        step_draws[in_play] = draws[step, 0]
        fuel, intensity = advance(fuel, intensity, fire_grid, CONFIG.fire, step_draws)
    health = np.bincount(fire_grid.building_of_cell[in_play], fuel[in_play], fire_grid.n_buildings)
    counts = np.maximum(np.bincount(fire_grid.building_of_cell[in_play], minlength=fire_grid.n_buildings), 1)
    still = np.bincount(fire_grid.building_of_cell, intensity > 0, fire_grid.n_buildings) > 0
    kept = health / counts * sim.sizes
    assert value == pytest.approx(float(np.where(still, 0.0, kept).sum()), abs=1e-9)
    assert (sim.state.intensity[in_play] > 0).any()  # ... and there was a fire in play


def test_a_space_at_rest_is_a_fixed_point_of_pymunk():
    """The rule that skips stepping resting spaces: stepping one anyway changes nothing."""
    sim = make_simulation(1, CONFIG)
    for _ in range(300):
        sim.step()
        if sim.state.resting[0]:
            break
    assert sim.state.resting[0], "the responders never all stood still"
    body = sim.state.bodies[0]
    before = body.positions()
    for _ in range(20):
        after = body.step(np.zeros((CONFIG.n_agents, 2)), CONFIG.dt / CONFIG.substeps).copy()
        np.testing.assert_array_equal(after, before)


def test_spaces_stepped_from_compiled_code_move_as_through_pymunk(monkeypatch):
    """The compiled tick (`chipmunk.step_spaces`) against pymunk's own API, tick for tick, in a
    batch whose responders crowd each other and the walls."""
    from firesim.core import chipmunk, physics

    assert chipmunk.LAYOUT is not None, "this pymunk's cpBody layout was not recognised"
    config = replace(SimConfig(), n_agents=6)
    models = [WorldModel(generate_world(18, EpisodeSeeds.from_seed(s).world), config) for s in (5, 6)]
    runs = []
    for compiled in (True, False):
        if not compiled:
            monkeypatch.setattr(physics.Handles, "__init__", _through_pymunk)
        layout = Layout(models, [0, 1, 1])
        state = environment.reset(layout, [5, 6, 7])
        controller, states = MarketController(), []
        for _ in range(120):
            state = environment.step(layout, state, controller.decide(layout, state, [0, 1, 2]))
            states.append((state.positions.copy(), state.resting.copy(), state.working.copy(), state.health.copy()))
        runs.append(states)
        physics.handles.clear()
    for compiled, through_pymunk in zip(*runs, strict=True):
        for a, b in zip(compiled, through_pymunk, strict=True):
            np.testing.assert_array_equal(a, b)


def _through_pymunk(self, bodies):
    self.spaces = self.bodies = None


def test_the_chipmunk_probe_finds_velocity_and_position():
    """Writing a velocity where the probe says moves the body as pymunk's setter does."""
    import pymunk

    from firesim.core import chipmunk

    layout = chipmunk.LAYOUT
    spaces = []
    for _ in range(2):
        space = pymunk.Space()
        body = pymunk.Body(1.0, 3.0)
        body.position = (4.0, 5.0)
        space.add(body, pymunk.Circle(body, 0.6), pymunk.Segment(space.static_body, (0, 8.0), (10, 8.0), 0.5))
        spaces.append((space, body))
    velocities = np.array([[[0.25, 1.0]]])
    positions = np.zeros((1, 1, 2))
    space, body = spaces[0]
    for _ in range(10):
        chipmunk.step_spaces(np.array([0]), np.array([chipmunk.address(space._space)]),
                             np.array([[chipmunk.address(body._body)]]), velocities, positions, 0.5, *layout)
    space, body = spaces[1]
    for _ in range(10):
        body.velocity = (0.25, 1.0)
        space.step(0.5)
    assert tuple(positions[0, 0]) == tuple(body.position)
    assert 6.0 < positions[0, 0, 1] < 8.0  # moved, and the wall held it (its centre line at 8)


def test_the_nearest_open_cell_is_the_nearest_of_all():
    """`_nearest_open_cell`'s growing windows find what a search of every open cell finds: the
    nearest centre, the lowest index among equals (points on cell corners and edges make ties),
    -1 when nothing is open."""
    rng = np.random.default_rng(3)
    for trial in range(300):
        rows, cols = (int(n) for n in rng.integers(1, 60, size=2))
        cell = float(rng.choice([0.5, 1.0, 2.0, 3.0]))
        open_cells = rng.random(rows * cols) < rng.choice([0.0, 0.002, 0.05, 0.6])
        x, y = rng.uniform(-5, cols * cell + 5), rng.uniform(-5, rows * cell + 5)
        if trial % 3 == 0:  # on a grid corner or edge
            x, y = round(x / cell) * cell, round(y / cell * 2) / 2 * cell
        flat = np.flatnonzero(open_cells)
        got = environment._nearest_open_cell(x, y, open_cells, rows, cols, cell)
        if not flat.size:
            assert got == -1
            continue
        grid = Grid(cell, (rows, cols), np.full((rows, cols), -1, np.int32), open_cells.reshape(rows, cols), ())
        d2 = ((grid.centres(flat) - np.array([x, y])) ** 2).sum(axis=1)
        assert got == flat[d2 == d2.min()].min(), f"trial {trial}"


def test_pcg64_drawn_inline_is_numpys_pcg64():
    """`streams.pcg64_fill` (four chains side by side, the state read and written where numpy
    keeps it) gives the numbers `Generator.random` gives and leaves the state where it would:
    every count from 0 to 40 and some long ones, from generators fresh, jumped, advanced and
    half-way through a buffered 32-bit draw; a generator of another kind (Philox) goes through
    its own `next_double`, as before."""
    from firesim.core import streams

    assert streams.INLINE_PCG64  # numpy's layout, as probed when the module loaded
    rng = np.random.default_rng(7)
    for count in [*range(41), 1000, 4097]:
        seed = int(rng.integers(2**63))
        ours, theirs = np.random.PCG64(seed), np.random.PCG64(seed)
        for bits in (ours, theirs):  # the same history: advanced, a 32-bit draw buffered, jumped
            bits.advance(count * 7919)
            bits.random_raw()
            np.random.Generator(bits).integers(2**31, dtype=np.int32)
        if count % 3 == 0:
            ours, theirs = ours.jumped(), theirs.jumped()
        out = np.full(count + 2, -1.0)
        streams.pcg64_fill(ours.ctypes.state_address, out, 1, count + 1)
        np.testing.assert_array_equal(out[1:-1], np.random.Generator(theirs).random(count))
        assert out[0] == out[-1] == -1.0
        assert ours.state == theirs.state
    philox = np.random.Generator(np.random.Philox(3))
    known = streams.Streams((philox, np.random.default_rng(3)))
    assert known.uniform[0] == known.next_double[0] and known.uniform[1] == 0
    out = np.empty(5)
    streams.uniform_into((philox,), np.array([0, 5]), out)
    np.testing.assert_array_equal(out, np.random.Generator(np.random.Philox(3)).random(5))


@pytest.mark.parametrize("lam", [0.03, 0.7, 4.0, 9.99, 0.0, 25.0])
def test_compiled_draws_are_the_generators_own(lam):
    """`streams` draws through each generator's next_double: the numbers, and the Poisson
    counts, that the generators' own methods give, and the streams left where they would be."""
    from firesim.core import streams

    rng = np.random.default_rng(int(lam * 100))
    seeds = rng.integers(0, 2**63, size=30)
    ours = tuple(np.random.default_rng(s) for s in seeds)
    theirs = tuple(np.random.default_rng(s) for s in seeds)
    starts = np.concatenate([[0], np.cumsum(rng.integers(0, 200, size=30))])
    for _ in range(50):
        out = np.empty(starts[-1])
        streams.uniform_into(ours, starts, out)
        np.testing.assert_array_equal(out, np.concatenate([g.random(b - a) for g, a, b
                                                           in zip(theirs, starts[:-1], starts[1:], strict=True)]))
        np.testing.assert_array_equal(streams.poisson_counts(ours, lam), [g.poisson(lam) for g in theirs])
    assert [g.bit_generator.state for g in ours] == [g.bit_generator.state for g in theirs]


@njit(cache=False)
def _bounded_then_uniform(next_uint32, next_double, state, highs, out, uniforms):  # pragma: no cover - compiled
    for k in range(highs.size):
        out[k] = streams.bounded_one(next_uint32, state, highs[k])
        uniforms[k] = streams.call_next_double(next_double, state)


def test_compiled_bounded_draws_are_the_generators_own():
    """`streams.bounded_one` is `Generator.integers(high)` for any high up to 2**32 (the
    edges, powers of two, random ones), interleaved with doubles, after a half-used 64-bit
    draw or not; and a `size=` array of them is the same numbers one at a time."""
    rng = np.random.default_rng(17)
    edges = [1, 2, 3, 2**31, 2**31 + 1, 2**32 - 1, streams.BOUNDED_LIMIT]
    for trial in range(200):
        ours, theirs = (np.random.default_rng(trial) for _ in range(2))
        if trial % 2:  # PCG64 keeps the other half of a 64-bit draw for the next 32-bit one
            ours.integers(7), theirs.integers(7)
        highs = np.concatenate([edges, rng.integers(1, 2**32, size=20), rng.integers(1, 40, size=20)]).astype(np.int64)
        known = streams.Streams((ours,))
        out, uniforms = np.empty(highs.size, dtype=np.int64), np.empty(highs.size)
        _bounded_then_uniform(known.next_uint32[0], known.next_double[0], known.states[0], highs, out, uniforms)
        for k, high in enumerate(highs):
            assert (out[k], uniforms[k]) == (theirs.integers(int(high)), theirs.random()), f"trial {trial}, high {high}"
        assert ours.bit_generator.state == theirs.bit_generator.state
    many, one_by_one = np.random.default_rng(5), np.random.default_rng(5)
    assert many.integers(18, size=50).tolist() == [int(one_by_one.integers(18)) for _ in range(50)]


def test_aftershocks_struck_inside_the_tick_are_pythons():
    """With the counts drawn in the tick, its aftershocks are struck there too (`_strike`):
    the same strikes, number for number, as `_aftershocks` in Python after the tick, on a
    batch whose aftershocks come often enough that a tick sees several in one episode."""
    config = replace(SimConfig(), fire=replace(SimConfig().fire, aftershock_rate=0.6))
    models = [WorldModel(generate_world(18, EpisodeSeeds.from_seed(s).world), config) for s in range(10)]
    runs = []
    for inside in (True, False):
        layout = Layout(models, np.arange(20) % 10)
        layout.poisson_compiled = inside  # counted, and struck, inside the tick, or after it in Python
        state, controller, states = environment.reset(layout, list(range(20))), MarketController(), []
        for _ in range(120):
            state = environment.step(layout, state, controller.decide(layout, state, layout.episodes))
            states.append(state)
        runs.append(states)
    several = sum(s.size > 1 for state in runs[0] for s in state.struck)
    assert several, "no tick struck two buildings of one episode: the test lost its case"
    for a, b in zip(*runs, strict=True):
        for name in STATE_ARRAYS:
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
        assert all(np.array_equal(x, y) for x, y in zip(a.struck, b.struck, strict=True))


@pytest.mark.parametrize("cores", [1, 2, 3, 4])
def test_uniforms_drawn_on_the_cores_are_the_generators_own(cores, monkeypatch):
    """`uniform_on_cores` fills stretches from jumped-ahead copies of the stream: the numbers
    `Generator.random` gives, whatever the sizes and cores, and the stream left where it would be."""
    from firesim.core import streams, threads

    monkeypatch.setattr(threads, "THREADS", cores)
    rng = np.random.default_rng(cores)
    ours, theirs = np.random.default_rng(99), np.random.default_rng(99)
    split = streams._SPLIT_FROM
    for size in [0, 1, split - 1, split, split + 1, *rng.integers(split, 8 * split, size=6)]:
        out = np.empty((int(size),))
        streams.uniform_on_cores(ours, out)
        np.testing.assert_array_equal(out, theirs.random(int(size)))
        assert ours.random() == theirs.random()  # interleaved with the generator's own draws
    assert ours.bit_generator.state == theirs.bit_generator.state


def test_one_aftershock_strikes_as_the_arrays_draw_it():
    """The one-strike path of `_aftershocks` takes the same draws from the stream as the arrays'
    path (numpy's bounded integers and uniforms, size 1) and leaves the same state."""
    config = SimConfig()
    layout = Layout([WorldModel(make_simulation(s, config).world, config) for s in (3, 4)], [0, 1, 0])
    rng = np.random.default_rng(11)
    struck_some = missed_some = False
    for _ in range(300):
        episode = int(rng.integers(3))
        n_cells, n_buildings = int(layout.episode_c_start[-1]), int(layout.episode_b_start[-1])
        fuel = np.where(rng.random(n_cells) < 0.3, 0.0, rng.random(n_cells))
        intensity = np.where(rng.random(n_cells) < 0.3, rng.random(n_cells), 0.0)
        burning = rng.random(n_buildings) < 0.2
        seed = int(rng.integers(2**32))
        got = [a.copy() for a in (intensity, burning)]
        stream = np.random.default_rng(seed)
        struck = environment._aftershocks(layout, episode, 1, stream, fuel, *got)
        # The arrays' path, written out.
        fire_grid, want = layout.model(episode).fire_grid, [a.copy() for a in (intensity, burning)]
        expected_stream = np.random.default_rng(seed)
        buildings = expected_stream.integers(fire_grid.n_buildings, size=1)
        offsets = (expected_stream.random(1) * fire_grid.cell_count[buildings]).astype(np.int64)
        cells = layout.episode_c_start[episode] + fire_grid.first_cell[buildings] + offsets
        takes = (fuel[cells] > 0.0) & (intensity[cells] == 0.0)
        want[0][cells[takes]] = config.fire.ignition_intensity
        want[1][layout.episode_b_start[episode] + buildings[takes]] = True
        np.testing.assert_array_equal(struck, buildings[takes])
        assert struck.dtype == np.int64
        for g, w in zip(got, want, strict=True):
            np.testing.assert_array_equal(g, w)
        assert stream.random() == expected_stream.random()  # the stream goes on alike
        struck_some |= bool(takes.any())
        missed_some |= not takes.any()
    assert struck_some and missed_some
