"""A reinforcement-learning baseline as a controller: a Stable-Baselines3 model trained on
`firesim/Fire-v0` (`firesim rl train`) decides from the team's state, as it did in training.

`RLController("DIR/model.zip")` reads `DIR/summary.json` (written beside the model) for the
building slots and responders the model was trained with; a town with more buildings, or
another number of responders, is refused by name. The model predicts deterministically, with
the action masks when it was trained with them (MaskablePPO), so the controller is a pure
function of the state and serves any number of episodes at once. torch and stable-baselines3
come with the project's `[rl]` extra and are imported only here and in `firesim.rl.baseline`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from firesim.control.observation import Observer, observation_size, team_state
from firesim.core.environment import BatchState, Layout
from market import UNASSIGNED
from plumbing.inputs import InputError, short_repr

ALGORITHMS = ("maskable-ppo", "ppo")


class ModelMismatch(InputError, ValueError):
    """The episodes are not what the model was trained for (more buildings, other responders)."""


class RLController:
    def __init__(self, model_path: str | Path, name: str | None = None) -> None:
        path = Path(model_path)  # name: as the policy was asked for (`rl:DIR/model.zip`), its path by default
        self.path, self.name = path, name if name is not None else str(path)
        info = _summary(path)
        self.slots, self.agents, self.algo = info["slots"], info["agents"], info["algo"]
        self._model = _load(path, self.algo)
        self._observer = Observer()

    def decide(self, layout: Layout, state: BatchState, episodes: Sequence[int] | np.ndarray) -> np.ndarray:
        episodes = np.asarray(episodes, dtype=np.int64)
        n_agents = layout.config.n_agents
        if n_agents != self.agents:
            raise ModelMismatch(f"{self.name}: trained for {self.agents} responders, asked to control {n_agents}")
        sizes = np.diff(layout.episode_b_start)[episodes]
        if sizes.max(initial=0) > self.slots:
            raise ModelMismatch(f"{self.name}: trained on {self.slots} building slots, the town has "
                                f"{int(sizes.max())} buildings (train with --max-buildings to pad)")
        observations = np.zeros((episodes.size, n_agents, observation_size(self.slots)))
        masks = np.zeros((episodes.size, n_agents, self.slots + 1), dtype=np.int8)
        self._observer.observe(layout, state, episodes, observations, masks)
        states = team_state(observations, self.slots)
        if self.algo == "maskable-ppo":
            actions, _ = self._model.predict(states, deterministic=True,
                                             action_masks=masks.reshape(episodes.size, -1).astype(bool))
        else:
            actions, _ = self._model.predict(states, deterministic=True)
        actions = np.asarray(actions, dtype=np.int64).reshape(episodes.size, n_agents)
        return np.where(actions >= sizes[:, None], UNASSIGNED, actions)  # hold, or a padding slot


def _summary(model: Path) -> dict:
    """What the model was trained with, from DIR/summary.json; an InputError naming what is wrong."""
    if model.suffix != ".zip" or not model.is_file():
        raise InputError(f"{short_repr(str(model))}: expected a model.zip written by `firesim rl train`")
    from plumbing.inputs import Fields, read_json

    top = Fields(read_json(model.parent / "summary.json"), model.parent / "summary.json")
    algo = top.get("algo", _algorithm, f"one of {', '.join(ALGORITHMS)}")
    slots = top.get("slots", _whole, "a whole number of building slots")
    agents = top.get("agents", _whole, "a whole number of responders")
    return {"algo": algo, "slots": slots, "agents": agents}


def _whole(value) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 100_000:
        raise ValueError("not a count")
    return value


def _algorithm(value) -> str:
    if value not in ALGORITHMS:
        raise ValueError("not an algorithm")
    return value


def _load(path: Path, algo: str):
    try:
        import torch
        from sb3_contrib import MaskablePPO
        from stable_baselines3 import PPO
    except ImportError as exc:  # the [rl] extra is not installed
        raise InputError(f"{short_repr(str(path))}: an RL policy needs the [rl] extra "
                         f"(pip install -e '.[rl]'): {exc}") from None
    torch.set_num_threads(1)  # a worker per core already: one thread each
    try:
        return (MaskablePPO if algo == "maskable-ppo" else PPO).load(str(path), device="cpu")
    except Exception as exc:  # noqa: BLE001 - a damaged or foreign zip
        raise InputError(f"{short_repr(str(path))}: not a {algo} model ({type(exc).__name__}: "
                         f"{str(exc)[:120]})") from None
