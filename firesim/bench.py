"""`firesim bench`: how fast each part of the system runs (DESIGN §3.4).

Timings are measured here, never asserted in tests.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np

from firesim.simulation import SimConfig, make_simulation
from market import optimal_assignment, sequential_auction


def ticks_per_second(n_buildings: int, n_agents: int, ticks: int, seeds: range) -> float:
    config = replace(SimConfig(), n_agents=n_agents)
    total_ticks, total_time = 0, 0.0
    for seed in seeds:
        sim = make_simulation(seed, config, n_buildings=n_buildings)
        start = time.perf_counter()
        for _ in range(ticks):
            sim.step()
        total_time += time.perf_counter() - start
        total_ticks += ticks
    return total_ticks / total_time


def tick_parts(ticks: int = 500, seeds: range = range(4)) -> dict[str, float]:
    """Microseconds per tick spent in each part, over paper-scenario episodes."""
    totals = {"features": 0.0, "market": 0.0, "physics": 0.0, "fire": 0.0}
    for seed in seeds:
        sim = make_simulation(seed, SimConfig(), profile=True)
        for _ in range(ticks):
            sim.step()
        for part, seconds in sim.timings.items():
            totals[part] += seconds
    n = ticks * len(seeds)
    return {f"{part}_us": 1e6 * seconds / n for part, seconds in totals.items()}


def recording_cost(ticks: int = 500, seeds: range = range(5), policy: str = "default") -> float:
    """Microseconds per tick the simulation's thread spends recording an episode to an .rrd
    file (gathering, explanations, sending columns, closing), the median over `seeds`."""
    from firesim import recording
    from firesim.named_policies import resolve_policy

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
    from firesim.learning import train_policy

    return train_policy(iterations=500).seconds


def run_bench(log: Callable[[str], None] | None = None) -> dict:
    say = log or (lambda _text: None)
    say("paper scenario (18 buildings, 3 agents), headless, one process ...")
    result: dict = {"ticks_per_s": ticks_per_second(18, 3, 500, range(4))}
    say(f"  {result['ticks_per_s']:.0f} ticks/s")
    result.update(tick_parts())
    say("  " + ", ".join(f"{k} {v:.1f}" for k, v in result.items() if k.endswith("_us")))
    result["recording_us_per_tick"] = recording_cost()
    with tempfile.TemporaryDirectory() as folder:
        from firesim.learning import train_policy

        learned = Path(folder) / "learned.yaml"
        train_policy().policy.save(learned)
        result["recording_learned_us_per_tick"] = recording_cost(policy=str(learned))
    say(f"  recording, explanations included: {result['recording_us_per_tick']:.0f} us per tick (default policy), "
        f"{result['recording_learned_us_per_tick']:.0f} (learned)")
    result["market_vs_optimal"] = market_vs_optimal()
    result["train_500_iterations_s"] = training_time()
    say(f"500 MMP iterations on the six bundled demonstrations: {result['train_500_iterations_s']:.2f} s")
    m = result["market_vs_optimal"]
    say(f"market 100 x 1000: auction {m['auction_us']:.0f} us, optimal {m['optimal_us']:.0f} us, "
        f"value ratio {m['value_ratio']:.4f}")
    result["scale"] = []
    for buildings, agents, ticks in ((18, 3, 500), (120, 10, 200), (1000, 50, 100)):
        start = time.perf_counter()
        tps = ticks_per_second(buildings, agents, ticks, range(1))
        wall = time.perf_counter() - start
        result["scale"].append({"buildings": buildings, "agents": agents, "ticks_per_s": tps,
                                "ticks": ticks, "wall_s_with_setup": wall})
        say(f"scale {buildings} buildings x {agents} agents: {tps:.0f} ticks/s "
            f"({ticks} ticks, {wall:.1f} s with set-up)")
    return result
