from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import shapely

from firesim.control.episode import SimConfig, Simulation, WorldModel, make_simulation, run_episode
from firesim.world.town import World
from market import UNASSIGNED

from .conftest import box


def sim_in(world: World, n_agents: int = 1, seed: int = 0, **config) -> Simulation:
    cfg = replace(SimConfig(), n_agents=n_agents, **config)
    return Simulation(WorldModel(world, cfg), seed)


def test_same_seed_same_episode_and_different_seeds_differ():
    config = SimConfig()
    a, b, c = (make_simulation(s, config) for s in (4, 4, 5))
    trajectory = {id(a): [], id(b): [], id(c): []}
    for _ in range(200):
        for sim in (a, b, c):
            sim.step()
            trajectory[id(sim)].append(sim.positions.copy())
    np.testing.assert_array_equal(np.array(trajectory[id(a)]), np.array(trajectory[id(b)]))
    np.testing.assert_array_equal(a.fire_state.fuel, b.fire_state.fuel)
    assert a.value_remaining == b.value_remaining
    assert a.value_remaining != c.value_remaining


@pytest.mark.parametrize("seed", range(10))
def test_no_agent_ever_ends_a_step_inside_a_building(seed):
    sim = make_simulation(seed, replace(SimConfig(), n_agents=6))
    radius = sim.config.agent_radius
    for _ in range(250):
        sim.step()
        for building in sim.world.buildings:
            assert not shapely.contains_xy(building.footprint, *sim.positions.T).any()
            clearance = shapely.distance(building.footprint, shapely.points(sim.positions))
            assert (clearance > 0.5 * radius).all(), f"agent {np.argmin(clearance)} is in a wall"
        assert ((sim.positions >= 0) & (sim.positions <= sim.world.size[0])).all()


def test_travel_time_priced_by_the_market_is_the_time_the_body_needs():
    # A wall between the start and the goal makes the path geodesic, not straight.
    world = World(size=(100.0, 100.0), buildings=(box("goal", 50, 85, 10, 6), box("wall", 50, 50, 60, 4)),
                  agent_starts=np.array([[50.0, 15.0]]))
    sim = sim_in(world)
    goal = 0
    cell = sim.grid.flat_index(sim.positions)
    priced = sim.navigation.travel_distance(np.array([goal]), cell)[0, 0] / sim.config.agent_speed
    straight = (85 - 3 - 3 - 15) / sim.config.agent_speed
    assert priced > straight * 1.3  # it must go round the wall
    for tick in range(1, 200):  # noqa: B007 - the tick of arrival is read after the loop
        sim.step(targets=np.array([goal]))
        if sim.working[0]:
            break
    assert tick == pytest.approx(priced, rel=0.15, abs=2)


def test_agents_collide_with_each_other():
    world = World(size=(60.0, 60.0), buildings=(box("goal", 30, 50, 6, 6),), agent_starts=np.array([[30.0, 5.0],
                                                                                                     [30.5, 8.0]]))
    sim = sim_in(world, n_agents=2)
    for _ in range(30):
        sim.step(targets=np.array([0, 0]))
        gap = np.hypot(*(sim.positions[0] - sim.positions[1]))
        assert gap > 2 * sim.config.agent_radius * 0.9


def test_default_policy_sends_each_agent_to_the_nearest_fire(two_houses_world):
    world = replace(two_houses_world, fires=("west", "east"), agent_starts=np.array([[70.0, 50.0], [35.0, 50.0]]))
    sim = sim_in(world, n_agents=2)
    targets = sim.decide()
    assert targets.tolist() == [1, 0]  # agent 0 near east, agent 1 near west


def test_a_fire_beats_any_intact_building_for_the_default(two_houses_world):
    world = replace(two_houses_world, fires=("east",), agent_starts=np.array([[22.0, 40.0]]))
    sim = sim_in(world)
    assert sim.decide().tolist() == [1]  # the far fire, not the intact house next door


def test_responders_at_a_burning_building_save_it(two_houses_world):
    world = replace(two_houses_world, fires=("west",), agent_starts=np.array([[20.0, 40.0]]))
    attended, left_alone = sim_in(world, seed=3), sim_in(world, seed=3)
    for _ in range(300):
        attended.step()
        left_alone.step(targets=np.array([UNASSIGNED]))
    assert attended.health[0] > left_alone.health[0] + 0.3
    assert not attended.burning[0]


def test_value_remaining_is_a_fraction_and_episodes_end():
    sim = make_simulation(0, SimConfig())
    value = run_episode(sim, 100)
    assert 0.0 <= value <= 1.0 and sim.tick == 100


def test_a_ticks_events_and_the_markets_tasks_are_their_definitions():
    """`Simulation.events` (one compiled call) is what the state's arrays say, tick for tick over
    episodes with ignitions, aftershocks, fires put out and buildings burnt out; `market_tasks`
    is the last decision's market's tasks."""
    from firesim.control.names import resolve_policy

    seen = {"ignited": 0, "extinguished": 0, "burnt_out": 0, "reassigned": 0}
    for seed, policy in ((3, None), (8, resolve_policy("iterated"))):
        sim = make_simulation(seed, SimConfig(), policy=policy)
        assert sim.market_tasks is None  # nothing decided yet
        for _ in range(400):
            sim.step()
            state, events = sim.state, sim.events
            want = {"ignited": np.flatnonzero(state.burning & ~state.previous_burning),
                    "extinguished": np.flatnonzero(state.previous_burning & ~state.burning & (state.health > 0)),
                    "burnt_out": np.flatnonzero((state.health <= 0) & (state.previous_health > 0)),
                    "reassigned": np.flatnonzero(state.targets[0] != state.previous_targets[0])}
            for name, value in want.items():
                np.testing.assert_array_equal(getattr(events, name), value, err_msg=name)
                seen[name] += value.size
            np.testing.assert_array_equal(sim.market_tasks, sim.market.tasks)
    assert all(seen.values()), f"some kind of event never happened: {seen}"


def _space_contents(space):
    """(shapes, bodies) chipmunk itself holds in a space, its own static body included."""
    from pymunk._chipmunk_cffi import ffi, lib

    counts = {"shapes": 0, "bodies": 0}

    @ffi.callback("void(cpShape *, void *)")
    def shape(_shape, _data):
        counts["shapes"] += 1

    @ffi.callback("void(cpBody *, void *)")
    def body(_body, _data):
        counts["bodies"] += 1

    lib.cpSpaceEachShape(space._space, shape, ffi.NULL)
    lib.cpSpaceEachBody(space._space, body, ffi.NULL)
    static = lib.cpSpaceContainsBody(space._space, space.static_body._body)
    return counts["shapes"], counts["bodies"] + int(static)


def test_every_space_is_known_and_can_be_emptied_for_the_end_of_the_program():
    import copy

    from firesim.core import physics

    sim = make_simulation(3, SimConfig())
    for _ in range(5):
        sim.step()
    branch = copy.deepcopy(sim.state)  # a planner's copy has a space of its own
    assert set(sim.state.bodies + branch.bodies) <= set(physics._alive)
    space = branch.bodies[0].space
    assert _space_contents(space)[0] > 0 and _space_contents(space)[1] > 1
    branch.bodies[0].detach()
    assert _space_contents(space) == (0, 0)


def test_a_script_holding_episodes_at_its_end_exits_cleanly(tmp_path):
    """A space still held when the program ends (by the addresses' cache or a script's globals)
    may be freed after the interpreter restored its builtins, when pymunk's listing callbacks no
    longer run: it must hold nothing by then (a segfault at exit otherwise, seen on first runs)."""
    import os
    import subprocess
    import sys

    script = tmp_path / "held.py"
    script.write_text(
        "import atexit\n"
        "import gc\n"
        "def check():  # registered before firesim is imported, so it runs after firesim's exit handler\n"
        "    import pymunk\n"
        "    from tests.firesim.test_simulation import _space_contents\n"
        "    spaces = [o for o in gc.get_objects() if isinstance(o, pymunk.Space)]\n"
        "    print('left', sorted({_space_contents(s) for s in spaces}), len(spaces))\n"
        "atexit.register(check)\n"
        "import copy\n"
        "from firesim.control.episode import SimConfig, make_simulation\n"
        "sim = make_simulation(3, SimConfig())\n"
        "for _ in range(20):\n    sim.step()\n"
        "branch = copy.deepcopy(sim.state)\n")
    root = str(Path(__file__).parents[2])
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")])})
    assert done.returncode == 0, done.stderr[-2000:]
    assert "def_extern" not in done.stderr
    assert done.stdout.split()[:3] == ["left", "[(0,", "0)]"], done.stdout
