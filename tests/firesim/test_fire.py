from dataclasses import replace

import numpy as np
import pytest

from firesim.core import fire as firemodel
from firesim.learning.calibration import calibration_world, cluster_vs_isolated
from firesim.world.grid import rasterise
from firesim.world.town import World, generate_world

from .conftest import box

PARAMS = firemodel.FireParams()


def fire_grid_of(world: World, params=PARAMS):
    grid = rasterise(world, 2.0, agent_radius=0.6, reach=3.0)
    return grid, firemodel.build_fire_grid(grid, params)


def test_every_building_owns_cells_grouped_in_order(two_houses_world):
    _, fg = fire_grid_of(two_houses_world)
    assert fg.cell_count.tolist() == [25, 25]  # 10 m x 10 m on 2 m cells
    assert (np.diff(fg.building_of_cell) >= 0).all()
    assert fg.first_cell.tolist() == [0, 25]


def test_a_building_smaller_than_a_cell_still_burns():
    world = World(size=(50.0, 50.0), buildings=(box("shed", 25.3, 25.3, 0.8, 0.8),))
    _, fg = fire_grid_of(world)
    assert fg.cell_count.tolist() == [1]


def test_fire_step_is_pure_and_synchronous(two_houses_world):
    _, fg = fire_grid_of(two_houses_world)
    state = firemodel.initial_state(fg, np.array([0]), PARAMS)
    before = (state.fuel.copy(), state.intensity.copy())
    a = firemodel.fire_step(state, fg, PARAMS, np.random.default_rng(1))
    b = firemodel.fire_step(state, fg, PARAMS, np.random.default_rng(1))
    np.testing.assert_array_equal(state.fuel, before[0])
    np.testing.assert_array_equal(state.intensity, before[1])
    np.testing.assert_array_equal(a.intensity, b.intensity)
    # Only neighbours of the one burning cell can ignite in one step: no scan-order cascade.
    burning_now = np.flatnonzero(a.intensity > 0)
    centres = rasterise(two_houses_world, 2.0, 0.6, 3.0).centres(fg.cell_index)
    origin = centres[fg.first_cell[0]]
    assert (np.hypot(*(centres[burning_now] - origin).T) <= PARAMS.kernel_radius + 1e-9).all()


def test_intensity_grows_while_burning_and_consumes_fuel(two_houses_world):
    _, fg = fire_grid_of(two_houses_world)
    quiet = replace(PARAMS, ignition=0.0)
    state = firemodel.initial_state(fg, np.array([0]), quiet)
    cell = fg.first_cell[0]
    rng = np.random.default_rng(0)
    for _tick in range(10):
        state = firemodel.fire_step(state, fg, quiet, rng)
    assert state.intensity[cell] == pytest.approx(PARAMS.ignition_intensity + 10 * PARAMS.growth)
    assert state.fuel[cell] < 1.0
    assert (state.intensity > 0).sum() == 1  # ignition off: nothing else caught


def test_a_cell_burns_out_when_its_fuel_is_gone(two_houses_world):
    _, fg = fire_grid_of(two_houses_world)
    quiet = replace(PARAMS, ignition=0.0)
    state = firemodel.initial_state(fg, np.array([0]), quiet)
    rng = np.random.default_rng(0)
    for _ in range(400):
        state = firemodel.fire_step(state, fg, quiet, rng)
    cell = fg.first_cell[0]
    assert state.fuel[cell] == 0.0 and state.intensity[cell] == 0.0


def test_suppression_puts_fire_out_and_several_responders_add_up(two_houses_world):
    _, fg = fire_grid_of(two_houses_world)
    quiet = replace(PARAMS, ignition=0.0)

    def ticks_to_extinguish(crews: int) -> int:
        state = firemodel.initial_state(fg, np.array([0]), quiet)
        state = replace(state, intensity=np.where(fg.building_of_cell == 0, 1.0, 0.0))
        suppression = np.where(fg.building_of_cell == 0, crews * quiet.suppression, 0.0)
        rng = np.random.default_rng(0)
        for tick in range(1, 1000):
            state = firemodel.fire_step(state, fg, quiet, rng, suppression)
            if not (state.intensity > 0).any():
                return tick
        return 10**6

    one, two = ticks_to_extinguish(1), ticks_to_extinguish(2)
    # net rate: one crew -(0.07 - 0.04) per s from intensity 1; two crews much faster
    assert one == pytest.approx(1.0 / (quiet.suppression - quiet.growth), abs=2)
    assert two < one / 3


def ignition_probability(gap: float, trials: int = 40, ticks: int = 150) -> float:
    """How often a house catches fire from a fully burning neighbour `gap` metres away."""
    world = World(size=(120.0, 60.0), buildings=(box("a", 30, 30, 10, 10), box("b", 40 + gap, 30, 10, 10)))
    _, fg = fire_grid_of(world)
    caught = 0
    for trial in range(trials):
        rng = np.random.default_rng(trial)
        state = firemodel.initial_state(fg, np.array([]), PARAMS)
        state = replace(state, intensity=np.where(fg.building_of_cell == 0, 0.5, 0.0))
        for _ in range(ticks):
            state = firemodel.fire_step(state, fg, PARAMS, rng)
            if (state.intensity[fg.building_of_cell == 1] > 0).any():
                caught += 1
                break
    return caught / trials


def test_fire_jumps_a_narrow_gap_and_rarely_a_wide_street():
    assert ignition_probability(3.0) > 0.8
    assert ignition_probability(20.0) < 0.05


def test_aftershocks_strike_the_same_places_whatever_the_state(two_houses_world):
    _, fg = fire_grid_of(two_houses_world)
    frequent = replace(PARAMS, aftershock_rate=0.5)
    intact = firemodel.initial_state(fg, np.array([]), frequent)
    burnt = replace(intact, fuel=np.where(fg.building_of_cell == 0, 0.0, 1.0))
    rng_a, rng_b = np.random.default_rng(5), np.random.default_rng(5)
    struck_a, struck_b = [], []
    for _ in range(50):
        _, a = firemodel.aftershocks(intact, fg, frequent, rng_a)
        _, b = firemodel.aftershocks(burnt, fg, frequent, rng_b)
        struck_a.append(a.tolist())
        struck_b.append(b.tolist())
    assert sum(map(len, struck_a)) > 10
    # the burnt house takes no fire; every other strike is identical
    assert [[x for x in s if x != 0] for s in struck_a] == struck_b


def test_a_fire_next_to_a_cluster_costs_far_more_than_an_isolated_one():
    ratio = cluster_vs_isolated(seeds=4)
    assert ratio.ratio >= 2.0
    world = calibration_world()
    assert ratio.isolated_damage <= world.buildings[-1].area + 1e-6


def test_health_is_mean_fuel(two_houses_world):
    _, fg = fire_grid_of(two_houses_world)
    state = firemodel.initial_state(fg, np.array([]), PARAMS)
    fuel = state.fuel.copy()
    fuel[fg.building_of_cell == 1] = 0.5
    health = firemodel.building_health(replace(state, fuel=fuel), fg)
    np.testing.assert_allclose(health, [1.0, 0.5])


def test_a_batch_of_fires_steps_row_for_row_as_each_alone_draw_for_draw():
    from firesim.control.episode import SimConfig, make_simulation
    from firesim.core.fire import advance

    sim = make_simulation(1, SimConfig())  # one world, four fire streams
    fire_grid, params = sim.fire_grid, sim.config.fire
    rngs = [np.random.default_rng(seed) for seed in (10, 11, 12, 13)]
    batch_rngs = [np.random.default_rng(seed) for seed in (10, 11, 12, 13)]
    single = [sim.fire_state for _ in rngs]
    fuel = np.stack([s.fuel for s in single])
    intensity = np.stack([s.intensity for s in single])
    suppression = np.zeros(fire_grid.n_cells)
    suppression[fire_grid.building_of_cell == 0] = params.suppression  # a crew at building 0
    for _ in range(120):
        single = [firemodel.fire_step(s, fire_grid, params, r, suppression) for s, r in zip(single, rngs, strict=True)]
        draws = np.stack([r.random(fire_grid.n_cells) for r in batch_rngs])
        fuel, intensity = advance(fuel, intensity, fire_grid, params, draws, suppression)
    for row, state in enumerate(single):
        np.testing.assert_array_equal(fuel[row], state.fuel)  # bit for bit, not approximately
        np.testing.assert_array_equal(intensity[row], state.intensity)
    assert (intensity > 0).any()  # the fires were alive: the comparison meant something


def test_lockstep_futures_are_each_cell_update_alone():
    """Futures sharing draws by sample and suppression by building, each column the update alone."""
    from firesim.core.fire import advance_cells, advance_futures, hottest_of, update_constants

    _, fg = fire_grid_of(calibration_world())
    rng = np.random.default_rng(3)
    n, rows, samples = fg.n_cells, 7, 3
    k = fg.kernel
    constants = update_constants(PARAMS, 1.0)
    for _ in range(5):
        fuel = np.where(rng.random((n, rows)) < 0.1, 0.0, rng.random((n, rows)))
        intensity = np.where(rng.random((n, rows)) < 0.2, rng.random((n, rows)), 0.0)
        draws, sample_of = rng.random((samples, n)) ** 3, rng.integers(0, samples, rows)  # small draws: many ignite
        crews = rng.integers(0, 3, (fg.n_buildings, rows)).astype(float)
        new_fuel, new_intensity, heat = np.empty((n, rows)), np.empty((n, rows)), np.empty((n, rows))
        lit = np.empty((rows, fg.n_buildings), dtype=bool)
        next_hottest = np.empty(n)
        any_lit = advance_futures(fuel, intensity, k.indptr, k.indices, k.data, draws, sample_of, crews,
                                  fg.building_of_cell, 0.07, constants, new_fuel, new_intensity, heat, lit,
                                  hottest_of(intensity), next_hottest)
        np.testing.assert_array_equal(next_hottest, new_intensity.max(axis=1))
        for r in range(rows):
            one_fuel, one_intensity = np.empty(n), np.empty(n)
            suppression = crews[fg.building_of_cell, r] * 0.07
            advance_cells(fuel[:, r].copy(), intensity[:, r].copy(), k.indptr, k.indices, k.data,
                          draws[sample_of[r]].copy(), suppression, constants, one_fuel, one_intensity, np.empty(n),
                          fg.building_of_cell)
            np.testing.assert_array_equal(new_fuel[:, r], one_fuel)
            np.testing.assert_array_equal(new_intensity[:, r], one_intensity)
            burning = np.bincount(fg.building_of_cell, one_intensity > 0, fg.n_buildings) > 0
            np.testing.assert_array_equal(lit[r], burning)
        assert any_lit == bool(lit.any())
        ignited = (new_intensity == constants[4]) & ~(intensity > 0)
        assert ignited.any()  # ignitions happened: the gathered heat was tested


def _fire_by_building(fg, rng):
    """A state as fires leave towns: each building intact, burning throughout, burnt out, or
    mixed, so that many burning cells have no cell that may ignite within their reach."""
    modes = rng.integers(0, 4, fg.n_buildings)[fg.building_of_cell]
    fuel = np.where(modes == 2, 0.0, rng.uniform(0.05, 1.0, fg.n_cells))
    intensity = np.where(modes == 1, rng.uniform(0.01, 1.0, fg.n_cells), 0.0)
    mixed = modes == 3
    fuel[mixed] = np.where(rng.random(mixed.sum()) < 0.3, 0.0, fuel[mixed])
    intensity[mixed] = np.where(rng.random(mixed.sum()) < 0.5, rng.random(mixed.sum()), 0.0)
    return fuel, intensity


@pytest.mark.parametrize("states", ["scattered", "by building", "a small fire"])
def test_the_update_is_the_sparse_product_model_exactly(states):
    """The compiled update against the model written with whole-array numpy (DESIGN §4): with
    fire scattered over the cells, and by building, where the update skips the burning cells
    that have nothing within reach that may ignite (on the calibration town and generated ones)."""
    rng = np.random.default_rng(5)
    grids = [fire_grid_of(calibration_world())[1]]
    grids += [fire_grid_of(generate_world(n, np.random.default_rng(n)))[1] for n in (6, 18, 40)]
    ignited = inside = 0
    for trial in range(80):
        fg = grids[trial % len(grids)]
        if states != "by building":  # a small fire (under an eighth of the cells) is not searched for its inside
            fuel = np.where(rng.random(fg.n_cells) < 0.1, 0.0, rng.random(fg.n_cells))
            share = 0.3 if states == "scattered" else 0.05
            intensity = np.where(rng.random(fg.n_cells) < share, rng.random(fg.n_cells), 0.0)
        else:
            fuel, intensity = _fire_by_building(fg, rng)
        draws = rng.random(fg.n_cells)
        suppression = np.where(rng.random(fg.n_cells) < 0.2, 0.14, 0.0)
        burning = intensity > 0
        heat = fg.kernel @ intensity
        grown = np.minimum(intensity + PARAMS.growth, 1.0) - suppression
        want_intensity = np.where(burning, grown, 0.0)
        want_fuel = fuel - PARAMS.burn_rate * intensity
        spent = want_fuel <= 0
        want_fuel[spent] = 0.0
        want_intensity[spent | (want_intensity < 0)] = 0.0
        ignites = ~burning & (fuel > 0) & (draws < -np.expm1(-PARAMS.ignition * heat))
        want_intensity[ignites] = PARAMS.ignition_intensity
        got_fuel, got_intensity = firemodel.advance(fuel, intensity, fg, PARAMS, draws, suppression)
        np.testing.assert_array_equal(got_fuel, want_fuel)
        np.testing.assert_array_equal(got_intensity, want_intensity)
        ignited += int((ignites).sum())
        reaches_ignitable = (fg.kernel @ (~burning & (fuel > 0)).astype(float)) > 0
        inside += int((burning & ~reaches_ignitable).sum())
    assert ignited > (100 if states != "a small fire" else 20)  # the heat decided ignitions
    assert inside > 1000 or states != "by building"  # the update had burning cells to skip


def _kernel_by_kd_tree(grid, fg, params):
    """The heat kernel as scipy's KD-tree finds it: every other cell whose centre is within the radius."""
    from scipy import sparse
    from scipy.spatial import cKDTree

    tree = cKDTree(grid.centres(fg.cell_index))
    pairs = tree.sparse_distance_matrix(tree, params.kernel_radius, output_type="coo_matrix")
    keep = pairs.row != pairs.col
    kernel = sparse.csr_matrix((np.exp(-pairs.data[keep] / params.kernel_length), (pairs.row[keep], pairs.col[keep])),
                               shape=(fg.n_cells,) * 2)
    kernel.sort_indices()
    return kernel


@pytest.mark.parametrize("cell, radius, length", [(2.0, 12.0, 4.0), (1.0, 5.0, 2.0), (3.0, 13.3, 4.0), (2.0, 2.0, 1.0),
                                                  (1.5, 7.5, 3.0)])
def test_the_kernel_is_the_kd_trees_to_the_bit(cell, radius, length):
    """The kernel found at grid offsets is, weight for weight, the one a KD-tree finds (radii on
    and off the cells' spacing, so distances equal to the radius are met)."""
    params = replace(PARAMS, kernel_radius=radius, kernel_length=length)
    for seed in range(4):
        world = generate_world(12, np.random.default_rng(seed))
        grid = rasterise(world, cell, agent_radius=0.6, reach=3.0)
        fg = firemodel.build_fire_grid(grid, params)
        expected = _kernel_by_kd_tree(grid, fg, params)
        np.testing.assert_array_equal(fg.kernel.indptr, expected.indptr)
        np.testing.assert_array_equal(fg.kernel.indices, expected.indices)
        np.testing.assert_array_equal(fg.kernel.data, expected.data)


@pytest.mark.parametrize("name", ["kouvola_30", "helsinki_centre_39"])
def test_the_kernel_of_a_real_town_is_the_kd_trees_to_the_bit(name):
    """Footprints of every shape (shared walls, courtyards, slanted edges) on the default grid."""
    from pathlib import Path

    from firesim.world.files import load_world

    world = load_world(Path(__file__).parents[2] / "firesim" / "data" / "maps" / f"{name}.geojson")
    grid = rasterise(world, 2.0, agent_radius=0.6, reach=3.0)
    fg = firemodel.build_fire_grid(grid, PARAMS)
    expected = _kernel_by_kd_tree(grid, fg, PARAMS)
    for got, want in [(fg.kernel.indptr, expected.indptr), (fg.kernel.indices, expected.indices),
                      (fg.kernel.data, expected.data)]:
        np.testing.assert_array_equal(got, want)
