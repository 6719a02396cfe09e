"""Disaster response: buildings burn, responders move as pymunk bodies, a market allocates them.

The package in layers, imports running one way (DESIGN §1):
`world` (towns, grids, map files) -> `core` (the batched environment: state, step, fire,
navigation, physics, features) -> `control` (the Policy and Controller seams, the market, the
expert, the planner) -> `viz` (recordings, pictures) -> `learning` (demonstrations, training,
evaluation, iteration) and `rl` (PettingZoo and Gymnasium envs) -> `cli`.

The names most programs need are here, loaded on first use so that `import firesim` stays cheap:

    import firesim
    sim = firesim.make_simulation(seed=3, config=firesim.SimConfig(), policy=firesim.resolve_policy("default"))
    value = firesim.run_episode(sim, ticks=500)
"""

from __future__ import annotations

import importlib

from plumbing.compiled_cache import keep_true_once

keep_true_once()  # numba's cached kernels dropped if their sources changed, before any is loaded

_EXPORTS = {
    "SimConfig": "firesim.core.environment",
    "WorldModel": "firesim.core.environment",
    "World": "firesim.world.town",
    "generate_world": "firesim.world.town",
    "load_world": "firesim.world.files",
    "Policy": "firesim.control.protocols",
    "Controller": "firesim.control.protocols",
    "DefaultPolicy": "firesim.control.protocols",
    "MarketController": "firesim.control.market",
    "Expert": "firesim.control.expert",
    "RolloutPlanner": "firesim.control.planner",
    "resolve_policy": "firesim.control.names",
    "check_controller": "firesim.control.conformance",
    "Simulation": "firesim.control.episode",
    "make_simulation": "firesim.control.episode",
    "run_episode": "firesim.control.episode",
    "train_policy": "firesim.learning.training",
    "parallel_env": "firesim.rl.pettingzoo_env",
    "vector_env": "firesim.rl.pettingzoo_env",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'firesim' has no attribute {name!r}")
    return getattr(importlib.import_module(_EXPORTS[name]), name)


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
