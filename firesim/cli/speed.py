"""The measurements behind `firesim bench`: how fast each part of the system runs (DESIGN §3.4).

Timings are measured here, never asserted in tests.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

from firesim.control.episode import Simulation, make_simulation
from firesim.control.expert import Expert
from firesim.control.market import MarketController
from firesim.core import environment
from firesim.core.batch import step_all
from firesim.core.environment import EpisodeSeeds, Layout, SimConfig, WorldModel
from firesim.world.town import World, generate_world
from market import optimal_assignment, sequential_auction


def _paper_worlds(count: int, n_buildings: int = 18) -> list[World]:
    return [generate_world(n_buildings, EpisodeSeeds.from_seed(seed).world) for seed in range(count)]


def ticks_per_second(n_buildings: int, n_agents: int, ticks: int, seeds: range) -> tuple[float, float]:
    """Running speed of single episodes once set up, and the mean set-up time (world, model, state) in seconds."""
    config = replace(SimConfig(), n_agents=n_agents)
    total_ticks, total_time, setup = 0, 0.0, 0.0
    for seed in seeds:
        start = time.perf_counter()
        sim = make_simulation(seed, config, n_buildings=n_buildings)
        setup += time.perf_counter() - start
        start = time.perf_counter()
        for _ in range(ticks):
            sim.step()
        total_time += time.perf_counter() - start
        total_ticks += ticks
    return total_ticks / total_time, setup / len(seeds)


def setup_ms(worlds: int = 20) -> float:
    """Median milliseconds to set up a paper-scenario world already generated: grid, heat kernel,
    every navigation field, geometry, walls, and the first state of an episode."""
    config = SimConfig()
    made = _paper_worlds(worlds + 1)
    Simulation(WorldModel(made[0], config), 0)  # compiled code loaded once per process
    times = []
    for world in made[1:]:
        start = time.perf_counter()
        Simulation(WorldModel(world, config), 0)
        times.append(time.perf_counter() - start)
    return 1e3 * float(np.median(times))


def batch_speed(episodes: int, ticks: int = 500) -> float:
    """Episode-ticks per second of `episodes` paper-scenario episodes (each its own world) in
    lockstep in one process, under the default market; set-up not counted."""
    config = SimConfig()
    layout = Layout([WorldModel(world, config) for world in _paper_worlds(episodes)])
    controller = MarketController()
    state = environment.reset(layout, list(range(episodes)))
    plan = [(controller, np.arange(episodes))]
    start = time.perf_counter()
    for _ in range(ticks):
        state = step_all(layout, state, plan)
    return episodes * ticks / (time.perf_counter() - start)


def vector_env_speed(num_envs: int, steps: int = 200, settle: int = 0) -> dict:
    """Env-steps per second of the Gymnasium vector env under random actions (one env-step is
    one episode's tick, observations built); set-up, the first reset and `settle` steps before
    the timed ones not counted. With settle=500 (an episode's length) every slot has ended once
    and the fresh episodes' restarts are spread as in a long training run; `restarts` counts
    those in the timed steps."""
    from firesim.rl.pettingzoo_env import vector_env

    venv = vector_env(num_envs)
    start = time.perf_counter()
    venv.reset(seed=0)
    reset_s = time.perf_counter() - start
    venv.action_space.seed(0)
    for _ in range(settle):
        venv.step(venv.action_space.sample())
    begun = int(venv.episode_ids.sum())
    actions = [venv.action_space.sample() for _ in range(steps)]
    start = time.perf_counter()
    for action in actions:
        venv.step(action)
    return {"num_envs": num_envs, "env_steps_per_s": num_envs * steps / (time.perf_counter() - start),
            "reset_s": reset_s, "restarts": int(venv.episode_ids.sum()) - begun}


def cartpole_speeds(num_envs: int = 64, steps: int = 300, seconds: float = 2.0) -> dict:
    """The reference in the same run: Gymnasium's CartPole-v1 under random actions, one env
    (unwrapped: its step alone) and a sync vector env of `num_envs`."""
    import gymnasium

    env = gymnasium.make("CartPole-v1").unwrapped
    env.reset(seed=0)
    env.action_space.seed(0)
    count, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(1000):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            count += 1
            if terminated or truncated:
                env.reset()
    single = count / (time.perf_counter() - start)
    venv = gymnasium.make_vec("CartPole-v1", num_envs=num_envs, vectorization_mode="sync")
    venv.reset(seed=0)
    venv.action_space.seed(0)
    actions = [venv.action_space.sample() for _ in range(steps)]
    start = time.perf_counter()
    for action in actions:
        venv.step(action)
    return {"cartpole_steps_per_s": single,
            "cartpole_vector_steps_per_s": num_envs * steps / (time.perf_counter() - start)}


def expert_episode_seconds(seeds: range = range(100, 105)) -> float:
    """Mean wall time of one 500-tick expert episode in the paper scenario (after a warm-up)."""
    warm = make_simulation(0, replace(SimConfig(), ticks=20), policy=Expert())
    for _ in range(20):
        warm.step()
    times = []
    for seed in seeds:
        sim = make_simulation(seed, SimConfig(), policy=Expert())
        start = time.perf_counter()
        for _ in range(500):
            sim.step()
        times.append(time.perf_counter() - start)
    return float(np.mean(times))


def tick_parts(ticks: int = 500, seeds: range = range(4)) -> dict[str, float]:
    """Microseconds per tick spent deciding (the market: pricing, features, auction) and stepping
    (physics and fire), over paper-scenario episodes."""
    totals = {"market": 0.0, "step": 0.0}
    for seed in seeds:
        sim = make_simulation(seed, SimConfig())
        for _ in range(ticks):
            start = time.perf_counter()
            targets = sim.decide()
            middle = time.perf_counter()
            sim.step(targets)
            totals["market"] += middle - start
            totals["step"] += time.perf_counter() - middle
    n = ticks * len(seeds)
    return {f"{part}_us": 1e6 * seconds / n for part, seconds in totals.items()}


def recording_cost(ticks: int = 500, seeds: range = range(5), policy: str = "default") -> float:
    """Microseconds per tick the simulation's thread spends recording an episode to an .rrd
    file (gathering, explanations, sending columns, closing), the median over `seeds`."""
    from firesim.control.names import resolve_policy
    from firesim.viz import recording

    costs = []
    with tempfile.TemporaryDirectory() as folder:
        warm = make_simulation(0, SimConfig(), policy=resolve_policy(policy))  # the first recording of a process
        stream = recording.open_recording(Path(folder) / "warm.rrd", recording.run_blueprint("run"))  # pays imports
        recorder = recording.EpisodeRecorder(stream, "run", warm)
        for _ in range(40):
            warm.step()
            recorder.log_tick(warm)
        recording.close(stream, recorder)
        for seed in seeds:
            sim = make_simulation(seed, SimConfig(), policy=resolve_policy(policy))
            stream = recording.open_recording(Path(folder) / f"bench{seed}.rrd", recording.run_blueprint("run"))
            start = time.perf_counter()
            recorder = recording.EpisodeRecorder(stream, "run", sim)
            spent = time.perf_counter() - start
            for _ in range(ticks):
                sim.step()
                start = time.perf_counter()
                recorder.log_tick(sim)
                spent += time.perf_counter() - start
            start = time.perf_counter()
            recording.close(stream, recorder)
            costs.append(1e6 * (spent + time.perf_counter() - start) / ticks)
    return float(np.median(costs))


def market_vs_optimal(n_agents: int = 100, n_tasks: int = 1000, repeats: int = 5, seed: int = 0) -> dict:
    rng = np.random.default_rng(seed)
    auction_time = optimal_time = 0.0
    ratios = []
    for _ in range(repeats):
        profits = rng.random((n_agents, n_tasks))
        start = time.perf_counter()
        auction = sequential_auction(profits)
        auction_time += time.perf_counter() - start
        start = time.perf_counter()
        optimum = optimal_assignment(profits)
        optimal_time += time.perf_counter() - start
        ratios.append(auction.total_profit / optimum.total_profit)
    return {"agents": n_agents, "tasks": n_tasks, "auction_us": 1e6 * auction_time / repeats,
            "optimal_us": 1e6 * optimal_time / repeats, "value_ratio": float(np.mean(ratios))}


def training_time() -> float:
    from firesim.learning.training import train_policy

    return train_policy(iterations=500).seconds


def run_bench(log: Callable[[str], None] | None = None) -> dict:
    say = log or (lambda _text: None)
    result: dict = {}
    _core_speeds(result, say)
    _recording_speeds(result, say)
    _market_and_learning(result, say)
    _scale(result, say)
    return result


def _core_speeds(result: dict, say: Callable[[str], None]) -> None:
    say("paper scenario (18 buildings, 3 agents), one episode, headless ...")
    make_simulation(0, SimConfig()).step()  # compiled code loaded once per process
    result.update({"ticks_per_s": ticks_per_second(18, 3, 500, range(4))[0], "setup_ms": setup_ms()})
    say(f"  {result['ticks_per_s']:.0f} ticks/s once set up; set-up {result['setup_ms']:.1f} ms per world")
    result.update(tick_parts())
    say("  per tick: " + ", ".join(f"{k} {v:.1f}" for k, v in result.items() if k.endswith("_us")))
    result["batch"] = []
    for episodes in (1, 10, 50, 200):
        speed = batch_speed(episodes)
        result["batch"].append({"episodes": episodes, "episode_ticks_per_s": speed})
        say(f"  {episodes} episodes in lockstep: {speed:,.0f} episode-ticks/s")
    result["vector_env_steps_per_s"] = [vector_env_speed(n) for n in (64, 256)]
    for entry in result["vector_env_steps_per_s"]:
        say(f"  Gymnasium vector env of {entry['num_envs']}: {entry['env_steps_per_s']:,.0f} env-steps/s "
            f"(reset {entry['reset_s']:.1f} s)")
    steady = vector_env_speed(64, steps=500, settle=500)
    result["vector_env_steady_steps_per_s"] = steady["env_steps_per_s"]
    say(f"  the same of 64 once every episode has ended once (as in a long run; {steady['restarts']} fresh towns "
        f"in 500 steps): {steady['env_steps_per_s']:,.0f} env-steps/s")
    result.update(cartpole_speeds())
    fire64 = result["vector_env_steps_per_s"][0]["env_steps_per_s"]
    say(f"  reference, Gymnasium CartPole-v1: {result['cartpole_steps_per_s']:,.0f} steps/s (one env; the paper "
        f"episode's tick at {result['ticks_per_s'] / result['cartpole_steps_per_s']:.2f}x), sync vector env of 64: "
        f"{result['cartpole_vector_steps_per_s']:,.0f} env-steps/s (the fire env at "
        f"{fire64 / result['cartpole_vector_steps_per_s']:.2f}x)")
    result["expert_episode_s"] = expert_episode_seconds()
    say(f"  expert episode (500 ticks): {result['expert_episode_s']:.2f} s")


def _recording_speeds(result: dict, say: Callable[[str], None]) -> None:
    result["recording_us_per_tick"] = recording_cost()
    with tempfile.TemporaryDirectory() as folder:
        from firesim.learning.training import train_policy

        learned = Path(folder) / "learned.yaml"
        train_policy().policy.save(learned)
        result["recording_learned_us_per_tick"] = recording_cost(policy=str(learned))
    say(f"  recording, explanations included: {result['recording_us_per_tick']:.0f} us per tick (default policy), "
        f"{result['recording_learned_us_per_tick']:.0f} (learned)")


def _market_and_learning(result: dict, say: Callable[[str], None]) -> None:
    result["market_vs_optimal"] = market_vs_optimal()
    result["train_500_iterations_s"] = training_time()
    say(f"500 MMP iterations on the six bundled demonstrations: {result['train_500_iterations_s']:.2f} s")
    m = result["market_vs_optimal"]
    say(f"market 100 x 1000: auction {m['auction_us']:.0f} us, optimal {m['optimal_us']:.0f} us, "
        f"value ratio {m['value_ratio']:.4f}")


def _scale(result: dict, say: Callable[[str], None]) -> None:
    result["scale"] = []
    for buildings, agents, ticks in ((18, 3, 500), (120, 10, 200), (1000, 50, 100)):
        start = time.perf_counter()
        tps, setup = ticks_per_second(buildings, agents, ticks, range(1))
        wall = time.perf_counter() - start
        result["scale"].append({"buildings": buildings, "agents": agents, "ticks_per_s": tps, "setup_s": setup,
                                "ticks": ticks, "wall_s_with_setup": wall})
        say(f"scale {buildings} buildings x {agents} agents: {tps:,.0f} ticks/s running, set-up {setup:.2f} s "
            f"({ticks} ticks, {wall:.1f} s in all)")
