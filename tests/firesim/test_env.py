"""The env APIs: the ecosystems' own checkers, the market through observations equal to the
simulation's own runs, observations as documented, autoreset and regrouped batches exact."""

from dataclasses import replace

import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

from firesim.control.episode import make_simulation
from firesim.control.market import MarketController
from firesim.control.observation import (
    BURNING,
    HEALTH,
    OBSERVATION_COLUMNS,
    TRAVEL,
    TRAVEL_UNIT,
    Observer,
    building_table,
    observation_size,
)
from firesim.core import environment
from firesim.core.batch import regroup, replaced
from firesim.core.environment import Layout, SimConfig, WorldModel
from firesim.core.features import FEATURE_NAMES, TaskFeatures
from firesim.core.fire import FireParams
from firesim.rl import pettingzoo_env as fire_env
from firesim.rl.pettingzoo_env import MarketPolicy, parallel_env, vector_env
from firesim.world.town import generate_world
from learner import LinearPolicy


def solo_run(seed, policy=None, ticks=100, world="random", agents=3):
    """Each tick's targets and the final value of `firesim run --seed` (the simulation alone)."""
    config = replace(SimConfig(), n_agents=agents, ticks=ticks)
    sim = make_simulation(seed, config, world=world, policy=policy)
    targets = []
    for _ in range(ticks):
        sim.step()
        targets.append(sim.targets.copy())
    return np.array(targets), sim.value_remaining


def env_run(env, policy, seed):
    observations, infos = env.reset(seed=seed)
    market = MarketPolicy(env, policy)
    targets = []
    while env.agents:
        observations, *_ = env.step(market(observations, infos))
        targets.append(env.simulation.targets.copy())
    return np.array(targets), env.value_remaining


class BoostedLike:
    """A nonlinear bias of the features (as a tree model would be): the market asks it per task."""

    name = "nonlinear"

    def bias(self, features: TaskFeatures) -> np.ndarray:
        return 300.0 * np.tanh(features.column("blurred_size") - features.column("health")) \
            + 200.0 * features.column("closest_task") ** 2


LINEAR = LinearPolicy("firesim", ("fire", "closest_task", "blurred_health", "threatened_value"),
                      np.array([50.0, 300.0, -120.0, 40.0]))
SPACED = LinearPolicy("firesim", LINEAR.feature_names, LINEAR.weights, interactions={"waiting_apart": -300.0})


def test_pettingzoo_checkers_pass():
    parallel_api_test(parallel_env(ticks=60), num_cycles=80)
    parallel_seed_test(lambda: parallel_env(ticks=40), num_cycles=40)


@pytest.mark.parametrize(("policy", "world", "seed"), [
    ("default", "random", 5), (LINEAR, "random", 8), (BoostedLike(), "random", 9), ("default", "kouvola_30", 3),
    (SPACED, "random", 7),  # an episode whose idle decisions the spacing changes
])
def test_the_market_through_observations_plays_the_simulations_episode(policy, world, seed):
    expected_targets, expected_value = solo_run(seed, None if policy == "default" else policy, 100, world)
    targets, value = env_run(parallel_env(world=world, ticks=100), policy, seed)
    assert np.array_equal(targets, expected_targets)
    assert value == expected_value


def test_the_expert_through_the_env_plays_its_own_episode():
    from firesim.control.expert import Expert

    expected_targets, expected_value = solo_run(4, Expert(), 40)
    targets, value = env_run(parallel_env(ticks=40), "expert", 4)
    assert np.array_equal(targets, expected_targets) and value == expected_value


def test_observations_are_the_markets_features_and_travel_times():
    env = parallel_env(ticks=50)
    observations, _ = env.reset(seed=2)
    for _ in range(30):
        observations, *_ = env.step(MarketPolicy(env)(observations))
    sim = env.simulation
    pricer = MarketController()
    pricer.decide(sim.layout, sim.state, [0])
    market = pricer.market_of(sim.layout, 0)
    stacked = np.stack([observations[a] for a in env.possible_agents])
    assert stacked.shape == (3, observation_size(18)) and len(OBSERVATION_COLUMNS) == len(FEATURE_NAMES) + 3
    table = building_table(stacked, 18)
    width, height = np.array(sim.grid.shape[::-1]) * sim.grid.cell
    assert np.allclose(stacked[:, :2], sim.positions / [width, height])
    assert np.array_equal(table[0, market.tasks, :len(FEATURE_NAMES)], market.features.values)
    assert np.array_equal(table[:, market.tasks, TRAVEL] * TRAVEL_UNIT, market.travel_time)  # exact: a power of two
    assert np.array_equal(table[1, :, HEALTH], sim.health)
    assert np.array_equal(table[2, :, BURNING], sim.burning.astype(float))
    gone = np.setdiff1d(np.arange(18), market.tasks)
    assert not table[:, gone, :len(FEATURE_NAMES)].any()
    for agent in env.possible_agents:
        assert env.observation_space(agent).contains(observations[agent])


def test_rewards_add_up_to_the_value_lost_and_the_episode_truncates_at_its_tick_limit():
    env = parallel_env(ticks=30)
    env.reset(seed=1)
    first, total = env.value_remaining, 0.0
    steps = 0
    while env.agents:
        _, rewards, terms, truncs, _ = env.step({a: env.hold for a in env.agents})
        total += rewards["responder_0"]
        assert len(set(rewards.values())) == 1  # shared
        steps += 1
    assert steps == 30 and all(truncs.values()) and not any(terms.values())
    assert total == pytest.approx(env.value_remaining - first, abs=1e-12)


def test_an_episode_terminates_once_nothing_can_ignite(monkeypatch):
    env = parallel_env(ticks=100)
    env.reset(seed=1)
    monkeypatch.setattr(fire_env, "settled", lambda layout, state, e: state.tick >= 3)
    for _ in range(3):
        _, _, terms, truncs, _ = env.step({})
    assert all(terms.values()) and not any(truncs.values()) and env.agents == []
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})


def test_settled_means_nothing_burns_and_nothing_can_ignite():
    quiet = replace(SimConfig(), fire=FireParams(aftershock_rate=0.0))
    model = WorldModel(make_simulation(3, SimConfig()).world, quiet)
    layout = Layout([model])
    state = environment.reset(layout, [3])
    assert not environment.settled(layout, state, 0)  # the first fires burn
    state = replace(state, burning=np.zeros_like(state.burning))
    assert environment.settled(layout, state, 0)  # no aftershocks: nothing can start again
    noisy = Layout([WorldModel(model.world, SimConfig())])
    state = environment.reset(noisy, [3])
    state = replace(state, burning=np.zeros_like(state.burning))
    assert not environment.settled(noisy, state, 0)  # an aftershock may still strike fuel
    state = replace(state, fuel=np.zeros_like(state.fuel))
    assert environment.settled(noisy, state, 0)


@pytest.mark.parametrize("aftershock_rate", [0.0, 0.03])
def test_a_batchs_outcomes_are_its_episodes_values_and_settled(aftershock_rate):
    """`environment.outcomes` gives each episode what `np.add.reduceat` of weights * health and
    `environment.settled` give, to the bit: towns of 18 to 300 buildings (numpy's pairwise
    sums of every kind), states half burnt, quiet, burnt out or untouched."""
    config = replace(SimConfig(), fire=FireParams(aftershock_rate=aftershock_rate))
    rng = np.random.default_rng(5)
    models = [WorldModel(generate_world(n, np.random.default_rng(n)), config) for n in (18, 40, 150, 300, 18)]
    layout = Layout(models)
    state = environment.reset(layout, range(len(models)))
    weights = rng.random(state.health.size)
    for kind in ("mixed", "quiet", "burnt out", "fresh"):
        health, burning, fuel = rng.random(state.health.size), rng.random(state.health.size) < 0.2, state.fuel.copy()
        if kind != "mixed":
            burning[:] = kind == "fresh"
        if kind == "burnt out":
            health[:], fuel[:] = 0.0, 0.0
            fuel[layout.cells(2)][:3] = 0.5  # but one episode's few cells
        probe = replace(state, health=health, burning=burning, fuel=fuel)
        values, settled = np.empty(layout.n_episodes), np.empty(layout.n_episodes, dtype=bool)
        environment.outcomes(layout, probe, weights, values, settled)
        np.testing.assert_array_equal(values, np.add.reduceat(weights * health, layout.episode_b_start[:-1]))
        assert settled.tolist() == [environment.settled(layout, probe, e) for e in range(layout.n_episodes)]


@pytest.mark.parametrize("bad", [-1, 19, 2.0, "3", True, None, np.array([1, 2])])
def test_bad_actions_are_refused_by_name(bad):
    env = parallel_env(ticks=5)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action of responder_1"):
        env.step({"responder_1": bad})
    with pytest.raises(ValueError, match="not in the episode"):
        env.step({"responder_9": 0})


@pytest.mark.parametrize(("setting", "value"), [("agents", 0), ("agents", 2.5), ("buildings", -3), ("ticks", True),
                                                 ("ticks", 10**7), ("world", 3)])
def test_bad_settings_are_refused_by_name(setting, value):
    with pytest.raises(ValueError, match=f"setting {setting}"):
        parallel_env(**{setting: value})
    with pytest.raises(ValueError, match=f"setting {setting}"):
        vector_env(2, **{setting: value})


def test_a_bad_world_file_is_refused_naming_it(tmp_path):
    bad = tmp_path / "town.yaml"
    bad.write_text("size: [10, 10]\nbuildings: nope\n")
    with pytest.raises(ValueError, match="setting world: .*town.yaml"):  # the setting, then the file and field
        parallel_env(world=str(bad))


def test_reset_without_a_seed_continues_the_seeded_stream():
    one, two = parallel_env(ticks=5), parallel_env(ticks=5)
    one.reset(seed=11)
    two.reset(seed=11)
    one.reset()
    two.reset()
    assert one.seed_played == two.seed_played != 11


def test_the_recording_has_the_entity_paths_of_firesim_run(tmp_path):
    from firesim.cli.main import main
    from tests.firesim.test_recording import entity_ticks

    env = parallel_env(ticks=20, render_mode="rerun", record=tmp_path / "env.rrd", run_name="default")
    observations, _ = env.reset(seed=3)
    market = MarketPolicy(env)
    while env.agents:
        observations, *_ = env.step(market(observations))
    env.close()
    assert main(["run", "--seed", "3", "--ticks", "20", "--record", str(tmp_path / "run.rrd"), "--quiet"]) == 0
    ours, _ = entity_ticks(tmp_path / "env.rrd")
    theirs, _ = entity_ticks(tmp_path / "run.rrd")
    assert set(ours) == set(theirs)


# ------------------------------------------------------------------ the vector env


def test_the_vector_env_plays_firesim_runs_episodes_and_autoresets_on_the_next_step():
    venv = vector_env(3, ticks=40)
    observations, _ = venv.reset(seed=20)
    assert observations.shape == (3, 3, observation_size(18)) and venv.observation_space.contains(observations)
    market = MarketPolicy(venv)
    for _ in range(40):
        observations, rewards, terms, truncs, _ = venv.step(market(observations))
    assert truncs.all() and not terms.any()
    for i in range(3):
        assert venv.value_remaining[i] == solo_run(20 + i, ticks=40)[1]
    observations, rewards, terms, truncs, _ = venv.step(venv.action_space.sample())  # ignored: they restart
    assert not rewards.any() and not truncs.any() and venv.seeds_played.tolist() != [20, 21, 22]
    seeds = venv.seeds_played.copy()
    for _ in range(25):
        observations, *_ = venv.step(market(observations))
    for i in range(3):
        assert venv.value_remaining[i] == solo_run(int(seeds[i]), ticks=25)[1]


@pytest.mark.parametrize("same_step", [False, True])
def test_observations_made_inside_the_tick_are_those_of_the_state_it_made(same_step, monkeypatch):
    """The vector env observes inside the compiled tick (`Observer.step_and_observe`), struck
    and restarted episodes again after it: every step's observations, masks and rewards equal
    stepping first and observing after, through aftershocks and restarts."""
    def play(inside):
        venv = vector_env(6, ticks=25, same_step=same_step)
        if not inside:
            monkeypatch.setattr(venv._observer, "step_and_observe", lambda *_: None)
        rng = np.random.default_rng(4)
        frames, struck = [venv.reset(seed=40)], 0
        copies = [frames[0][0].copy()]
        for _ in range(80):
            frames.append(venv.step(rng.integers(0, venv.hold + 1, size=(6, 3))))
            copies.append(frames[-1][0].copy())
            struck += sum(hit.size > 0 for hit in venv.state.struck)
            if inside and not same_step:
                observations, masks = np.zeros_like(frames[-1][0]), np.zeros_like(frames[-1][-1]["action_mask"])
                Observer().observe(venv.layout, venv.state, np.arange(6), observations, masks)
                assert np.array_equal(observations, frames[-1][0]) and np.array_equal(masks, venv.action_masks)
        # the observations returned are the caller's: no later step writes into them
        assert all(np.array_equal(frame[0], copy) for frame, copy in zip(frames, copies, strict=True))
        return frames, struck, venv.episode_ids.sum()

    (inside, struck, begun), (after, _, _) = play(True), play(False)
    assert struck > 3 and begun >= 6 * 4  # aftershocks struck, and every slot restarted
    for a, b in zip(inside, after, strict=True):
        for x, y in zip(a[:-1], b[:-1], strict=True):
            assert np.array_equal(x, y)
        assert np.array_equal(a[-1]["action_mask"], b[-1]["action_mask"])
        if "final_obs" in a[-1]:
            assert all(np.array_equal(x, y) for x, y in zip(a[-1]["final_obs"], b[-1]["final_obs"], strict=True)
                       if x is not None)


def test_regrouped_episodes_carry_on_exactly():
    config = SimConfig()
    models = [WorldModel(make_simulation(s, config).world, config) for s in (30, 31, 32)]
    layout = Layout(models)
    state = environment.reset(layout, [30, 31, 32])
    controller = MarketController()
    for _ in range(20):
        state = environment.step(layout, state, controller.decide(layout, state, [0, 1, 2]))
    fresh_layout = Layout([models[0]])
    fresh = environment.reset(fresh_layout, [77])
    layout, state = regroup([(layout, state, 2), (fresh_layout, fresh, 0), (layout, state, 0)])
    assert layout.n_episodes == 3 and len(layout.models) == 2  # the shared world is one model
    controller = MarketController()
    for _ in range(30):
        state = environment.step(layout, state, controller.decide(layout, state, [0, 1, 2]))
    values = [environment.value_remaining(layout, state, e) for e in range(3)]
    alone = []
    for seed, model, ticks in ((32, models[2], 50), (77, models[0], 30), (30, models[0], 50)):
        sim = make_simulation(seed, config, model=model)
        for _ in range(ticks):
            sim.step()
        alone.append(sim.value_remaining)
    assert values == alone


def test_vector_actions_are_checked():
    venv = vector_env(2, ticks=5)
    venv.reset(seed=0)
    for bad in (np.zeros((2, 2), dtype=int), np.full((2, 3), 19), np.full((2, 3), -1), np.zeros((2, 3)) + 0.5):
        with pytest.raises(ValueError, match="actions"):
            venv.step(bad)
    with pytest.raises(ValueError, match="num_envs"):
        vector_env(0)


@pytest.mark.parametrize("worlds", ["fresh", "few"])
def test_replaced_episodes_carry_on_exactly_as_regrouped_ones(worlds):
    """`batch.replaced` (fresh worlds appended to the batch's arrays) against `regroup` (all
    rebuilt), over a chain of replacements long enough to drop dead worlds, and after branching;
    with a fresh world for every episode, and with episodes drawn from a few worlds (as a world
    file's are), often ones the batch holds already."""
    config = SimConfig()
    seeds = iter(range(100, 200))
    few = [WorldModel(make_simulation(seed, config).world, config) for seed in (7, 8, 9, 10)]

    def make():
        seed = next(seeds)
        if worlds == "few":
            return few[seed % 4], seed
        return WorldModel(make_simulation(seed, config).world, config), seed

    models = [make() for _ in range(3)]
    layout = Layout([m for m, _ in models])
    state = environment.reset(layout, [s for _, s in models])
    pair = [(layout, state), (layout, state.copy())]
    controller = MarketController()
    rng = np.random.default_rng(0)
    buffers = set()
    for round_ in range(14):
        slots = np.sort(rng.choice(3, size=rng.integers(1, 3), replace=False))
        fresh = [make() for _ in slots]
        fresh_layout = Layout([m for m, _ in fresh])
        fresh_state = environment.reset(fresh_layout, [s for _, s in fresh])
        (a_layout, a_state), (b_layout, b_state) = pair
        a = replaced(a_layout, a_state, slots, fresh_layout, fresh_state)
        buffers.add(id(a[0].growth))
        index = dict(zip(slots.tolist(), range(len(slots)), strict=True))
        b = regroup([(fresh_layout, fresh_state.copy(), index[i]) if i in index else (b_layout, b_state, i)
                     for i in range(3)])
        if round_ == 7:  # an older layout replaced again: its arrays must not be overwritten
            extra = Layout([make()[0]])
            replaced(a_layout, a_state.copy(), slots[:1], extra, environment.reset(extra, [1]))
        pair = []
        for lay, st in (a, b):
            for _ in range(6):
                st = environment.step(lay, st, controller.decide(lay, st, [0, 1, 2]))
            pair.append((lay, st))
        (a_layout, a_state), (b_layout, b_state) = pair
        for e in range(3):
            np.testing.assert_array_equal(a_state.positions[e], b_state.positions[e])
            np.testing.assert_array_equal(a_state.health[a_layout.buildings(e)], b_state.health[b_layout.buildings(e)])
    assert len(a_layout.models) < 3 + 14 * 2  # worlds no episode plays were dropped on the way
    assert len(buffers) == 1  # and the batch rebuilt in its own buffers (their pages kept)
