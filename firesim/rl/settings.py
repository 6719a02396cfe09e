"""An env's settings, named and defaulted as the command line's options, checked once."""

from __future__ import annotations

import functools
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from firesim.control.episode import make_world
from firesim.core.environment import EpisodeSeeds, SimConfig, WorldModel
from firesim.core.limits import LIMITS, SEED, check_scale
from firesim.world.town import World
from plumbing.inputs import InputError


@dataclass(frozen=True)
class EnvSettings:
    """An env's settings, checked: the world file is loaded once, here."""

    world: str = "random"
    agents: int = 3
    buildings: int = 18
    ticks: int = 500
    max_buildings: int | None = None  # building slots of every space (None: the town's own count)

    @staticmethod
    def checked(world: str | Path = "random", agents: int = 3, buildings: int = 18, ticks: int | None = None,
                max_cycles: int | None = None, max_buildings: int | None = None) -> EnvSettings:
        """Settings checked once; `max_cycles` is PettingZoo's name for `ticks` (default 500)."""
        if ticks is not None and max_cycles is not None and ticks != max_cycles:
            raise ValueError(f"settings ticks and max_cycles: one length, two values ({ticks!r} and {max_cycles!r})")
        length = "ticks" if ticks is not None or max_cycles is None else "max_cycles"  # as the caller named it
        ticks = next((v for v in (ticks, max_cycles) if v is not None), 500)
        agents, buildings = (LIMITS[name].check(name, value) for name, value in (("agents", agents),
                                                                                 ("buildings", buildings)))
        ticks = LIMITS["ticks"].check(length, ticks)
        if max_buildings is not None:
            max_buildings = LIMITS["buildings"].check("max_buildings", max_buildings)
        if not isinstance(world, str | Path) or not str(world).strip():
            raise ValueError(f"setting world: expected 'random', a bundled map's name or a file, got {world!r}")
        settings = EnvSettings(str(world), agents, buildings, ticks, max_buildings)
        try:
            n_buildings = settings.n_buildings  # a world file is loaded (and validated) here, once
        except InputError as exc:
            raise ValueError(f"setting world: {exc}") from None
        check_scale(agents, n_buildings)
        if max_buildings is not None and settings.n_buildings > max_buildings:
            raise ValueError(f"setting max_buildings: the town {settings.world!r} has {settings.n_buildings} "
                             f"buildings, more than max_buildings={max_buildings}")
        return settings

    @property
    def slots(self) -> int:
        """Building slots of the spaces: max_buildings, else the town's buildings."""
        return self.max_buildings if self.max_buildings is not None else self.n_buildings

    @functools.cached_property
    def loaded_world(self) -> World | None:
        """The world file's world (None for generated towns); errors name the file."""
        from firesim.world.files import load_world

        return None if self.world == "random" else load_world(self.world)

    @functools.cached_property
    def config(self) -> SimConfig:
        """One object for every world the env builds (a batch compares its worlds' settings)."""
        return replace(SimConfig(), n_agents=self.agents, ticks=self.ticks)

    @property
    def n_buildings(self) -> int:
        return self.buildings if self.loaded_world is None else self.loaded_world.n_buildings

    def model(self, seed: int, cache: dict) -> WorldModel:
        """The world episode `seed` plays, as `firesim run --seed` draws it (a file's is built once)."""
        if self.loaded_world is not None:
            if "model" not in cache:
                cache["model"] = WorldModel(self.loaded_world, self.config)
            return cache["model"]
        return WorldModel(make_world("random", self.buildings, EpisodeSeeds.from_seed(seed).world), self.config)


def next_seed(rng: np.random.Generator) -> int:
    """The seed of an episode reset without one (drawn from the env's own stream)."""
    return int(rng.integers(2**63 - 1))


def checked_seed(seed) -> int:
    return SEED.check("seed", seed)
