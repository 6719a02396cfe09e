"""Demonstrations: scenes of the disaster world and the expert's allocation in each.

File format (YAML, DESIGN §3.3), small enough to write by hand:

    version: 1
    domain: firesim
    worlds:                      # optional: named worlds the scenes refer to
      town: {version: 1, size: [200, 200], buildings: [...]}     # or a path to a world file
    examples:
      - name: far-cluster-beats-near-isolated
        note: why the expert chose as it did
        scene:
          world: town            # a name from `worlds`, a world mapping, or a path to a world file
          buildings: {b3: {burning: true, health: 0.9}}   # unlisted buildings: intact, not burning
          agents: [[100, 20]]    # one position per responder, metres
        allocation: {a0: b3}     # responder a<i> -> building id, one entry per responder

Paths are relative to the demonstration file.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from firesim.control.episode import SimConfig, Simulation, WorldModel
from firesim.control.tasks import TaskMarket, price_tasks
from firesim.core.features import TaskFeaturizer
from firesim.world.files import load_world, world_from_dict, world_to_dict
from firesim.world.town import World
from learner.examples import AllocationExample
from plumbing.inputs import (
    Fields,
    InputError,
    as_list,
    as_mapping,
    atomic_write_text,
    boolean,
    expect_kind,
    finite_number,
    fraction,
    read_yaml,
    short_repr,
)

DOMAIN = "firesim"
DEMOS_VERSION = 1


@dataclass(frozen=True)
class Scene:
    world: World
    health: np.ndarray  # (B,) 0..1
    burning: np.ndarray  # (B,) bool
    agents: np.ndarray  # (A, 2) metres

    @staticmethod
    def of(sim: Simulation) -> Scene:
        return Scene(sim.world, sim.health.copy(), sim.burning.copy(), sim.positions.copy())


@dataclass(frozen=True)
class Demonstration:
    scene: Scene
    allocation: np.ndarray  # (A,) building index chosen for each responder
    name: str = ""
    note: str = ""
    world_name: str | None = None  # the name it was filed under, if any


@dataclass
class DemoSet:
    demonstrations: list[Demonstration]
    worlds: dict[str, World] = field(default_factory=dict)


# ------------------------------------------------------------------ scenes as training examples


class ScenePricer:
    """Prices scenes as the market would, keeping one WorldModel per world."""

    def __init__(self, config: SimConfig | None = None) -> None:
        self.config = config or SimConfig()
        self._models: dict[int, WorldModel] = {}

    def model(self, world: World) -> WorldModel:
        key = id(world)
        if key not in self._models:
            self._models[key] = WorldModel(world, self.config)
        return self._models[key]

    def price(self, scene: Scene) -> TaskMarket:
        model = self.model(scene.world)
        tasks = np.flatnonzero(scene.health > 0)
        return price_tasks(model.grid, model.navigation, TaskFeaturizer(model.geometry), tasks, scene.burning,
                           scene.health, scene.agents, self.config.agent_speed, self.config.fire_reward)

    def example(self, demo: Demonstration, inference: str = "auction") -> AllocationExample:
        market = self.price(demo.scene)
        column = {int(b): j for j, b in enumerate(market.tasks)}
        demonstrated = np.array([column[int(b)] for b in demo.allocation])
        # A decision is which buildings are served: the bias is per task, and who goes where
        # within the chosen set is the market's matching on travel time.
        return AllocationExample(market.base, market.features.values, demonstrated, inference, demo.name,
                                 decision="task")


# ------------------------------------------------------------------ files


def bundled_path() -> Path:
    return Path(__file__).resolve().parents[1] / "data" / "demos.yaml"


def load_demos(path: str | Path) -> DemoSet:
    path = Path(path)
    document = read_yaml(path)
    expect_kind(document, path, "demonstrations file", DOMAIN)
    top = Fields(document, path, known=("version", "domain", "worlds", "examples"))
    top.expect_header(DEMOS_VERSION, DOMAIN, "demonstration file")
    worlds: dict[str, World] = {}
    for name, spec in top.get("worlds", as_mapping, "a mapping of world names to worlds", {}).items():
        worlds[str(name)] = _world(spec, path, f"worlds.{name}")
    raw = top.get("examples", as_list, "a list of examples")
    if not raw:
        raise top.error("examples", "expected at least one example, got an empty list")
    demos = [_demonstration(entry, path, top.child("examples", i), worlds) for i, entry in enumerate(raw)]
    return DemoSet(demos, worlds)


def _world(spec, path: Path, where: str) -> World:
    if isinstance(spec, str):
        return load_world((path.parent / spec) if not Path(spec).is_absolute() else spec)
    if isinstance(spec, dict):
        return world_from_dict(spec, f"{path} ({where})")
    raise InputError(f"{path}: {where}: expected a world mapping or a world file path")


def _demonstration(entry, path: Path, where: str, worlds: dict[str, World]) -> Demonstration:
    item = Fields(entry, path, where, known=("name", "note", "scene", "allocation"))
    scene_fields = Fields(item.get("scene", lambda v: v, "a scene mapping"), path, f"{where}.scene",
                          known=("world", "buildings", "agents"))
    spec = scene_fields.get("world", lambda v: v, "a world name, mapping or file")
    world_name = None
    if isinstance(spec, str) and spec in worlds:
        world, world_name = worlds[spec], spec
    else:
        world = _world(spec, path, f"{where}.scene.world")
    index = world.building_index()
    health = np.ones(world.n_buildings)
    burning = np.zeros(world.n_buildings, dtype=bool)
    states = scene_fields.get("buildings", as_mapping, "a mapping of building id to {burning, health}", {})
    for bid, state in states.items():
        if str(bid) not in index:
            raise scene_fields.error(f"buildings.{bid}", "expected the id of a building of the scene's world")
        entry_fields = Fields(state, path, f"{where}.scene.buildings.{bid}", known=("health", "burning"))
        b = index[str(bid)]
        health[b] = entry_fields.get("health", fraction, "a health between 0 and 1", 1.0)
        burning[b] = entry_fields.get("burning", boolean, "true or false", False)
        if burning[b] and health[b] <= 0:
            raise entry_fields.error("health", "expected health above 0 for a burning building")
    agents = scene_fields.get("agents", _points, "a non-empty list of [x, y] responder positions")
    width, height = world.size
    if (agents < 0).any() or (agents[:, 0] > width).any() or (agents[:, 1] > height).any():
        raise scene_fields.error("agents", "expected positions inside the world")
    allocation_map = item.get("allocation", as_mapping, "a mapping of responder (a0, a1, ...) to building id")
    allocation = np.empty(len(agents), dtype=np.int64)
    for i in range(len(agents)):
        target = allocation_map.get(f"a{i}")
        if target is None:
            raise item.error("allocation", f"expected a building for responder a{i} (one per agent)")
        if str(target) not in index:
            raise item.error(f"allocation.a{i}",
                             f"expected a building id of the scene's world, got {short_repr(target)}")
        if health[index[str(target)]] <= 0:
            raise item.error(f"allocation.a{i}", f"expected a building with value left, {target} has none")
        allocation[i] = index[str(target)]
    extra = set(map(str, allocation_map)) - {f"a{i}" for i in range(len(agents))}
    if extra:
        raise item.error("allocation", f"expected responders a0..a{len(agents) - 1}, got {sorted(extra)[0]}")
    if len(set(allocation.tolist())) != len(allocation):
        raise item.error("allocation", "expected a different building for each responder (one agent per task)")
    scene = Scene(world, health, burning, agents)
    return Demonstration(scene, allocation, str(item.get("name", str, "a name", "")),
                         str(item.get("note", str, "a note", "")), world_name)


def demos_to_dict(demos: list[Demonstration]) -> dict:
    """The file form; worlds shared by several scenes are written once under `worlds`."""
    names: dict[int, str] = {}
    worlds: dict[str, dict] = {}
    for demo in demos:
        key = id(demo.scene.world)
        if key not in names:
            names[key] = demo.world_name or f"world{len(names)}"
            worlds[names[key]] = world_to_dict(demo.scene.world)
    examples = []
    for demo in demos:
        scene, ids = demo.scene, [b.id for b in demo.scene.world.buildings]
        states = {}
        for b in range(len(ids)):
            if scene.burning[b] or scene.health[b] < 1.0:
                states[ids[b]] = {"burning": bool(scene.burning[b]), "health": round(float(scene.health[b]), 4)}
        example = {"name": demo.name} if demo.name else {}
        if demo.note:
            example["note"] = demo.note
        example["scene"] = {"world": names[id(scene.world)], "buildings": states,
                            "agents": np.round(scene.agents, 3).tolist()}
        example["allocation"] = {f"a{i}": ids[b] for i, b in enumerate(demo.allocation)}
        examples.append(example)
    return {"version": DEMOS_VERSION, "domain": DOMAIN, "worlds": worlds, "examples": examples}


def save_demos(demos: list[Demonstration], path: str | Path) -> None:
    atomic_write_text(path, yaml.safe_dump(demos_to_dict(demos), sort_keys=False, default_flow_style=None))






def _points(value) -> np.ndarray:
    points = [[finite_number(x) for x in p] for p in as_list(value)]
    if not points or any(len(p) != 2 for p in points):
        raise ValueError("not a list of points")
    return np.array(points, dtype=float)
