"""What a recording shows of one episode, gathered tick by tick as plain arrays and text: no
rerun here, so tests read it as it is and any writer (`firesim.viz.recording`) sends it.

`gather(sim)` keeps a tick's state (references: the simulation makes fresh arrays every tick),
the events of the tick, and the market's reasoning: for every responder whose task changed,
its chosen task's profit taken apart and the best task it passed over (`firesim.control.
explain`). `take()` hands over everything kept since the last take as one `TickBatch`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from firesim.control import explain
from firesim.control.episode import Simulation, TickEvents
from firesim.control.protocols import weights_of
from market import UNASSIGNED

LABEL_EVERY = 10  # ticks between updates of the bias shown on each building
RECENT_WHY = 6  # explanations shown, newest first, in the "why now" document


@dataclass
class Lines:
    """Timed lines of text (and a level each, for the event log)."""

    ticks: list[int] = field(default_factory=list)
    text: list[str] = field(default_factory=list)
    level: list[str] = field(default_factory=list)

    def add(self, tick: int, text: str, level: str = "INFO") -> None:
        self.ticks.append(tick)
        self.text.append(text)
        self.level.append(level)


@dataclass
class TickBatch:
    """Ticks of one episode, oldest first: per tick the responders' positions and targets, each
    building's health and burning, each building cell's fuel and intensity, the market's bias per
    task (None where no market decided); and the text logged at some ticks."""

    ticks: list[int] = field(default_factory=list)
    positions: list[np.ndarray] = field(default_factory=list)
    targets: list[np.ndarray] = field(default_factory=list)
    health: list[np.ndarray] = field(default_factory=list)
    burning: list[np.ndarray] = field(default_factory=list)
    fuel: list[np.ndarray] = field(default_factory=list)
    intensity: list[np.ndarray] = field(default_factory=list)
    bias_tasks: list[np.ndarray | None] = field(default_factory=list)
    bias: list[np.ndarray | None] = field(default_factory=list)
    events: Lines = field(default_factory=Lines)
    why: Lines = field(default_factory=Lines)
    label_ticks: list[int] = field(default_factory=list)
    labels: list[list[str]] = field(default_factory=list)  # at each label tick, a text per building
    documents: Lines = field(default_factory=Lines)  # the latest explanations, as markdown

    def bias_series(self, n_buildings: int) -> np.ndarray:
        """(ticks, buildings) each building's bias; NaN where it was no task."""
        series = np.full((len(self.ticks), n_buildings), np.nan)
        for row, (tasks, bias) in enumerate(zip(self.bias_tasks, self.bias, strict=True)):
            if tasks is not None and bias is not None:
                series[row, tasks] = bias
        return series


class EpisodeLog:
    """Gathers one episode for a recording; `take()` returns what was gathered since the last take."""

    def __init__(self, sim: Simulation) -> None:
        self.ids = [b.id for b in sim.world.buildings]
        linear = weights_of(sim.policy)
        self.weighted = linear is not None
        self.names = linear[0] if linear is not None else ()
        self._recent: list[str] = []  # the last explanations, newest first in the document view
        self._batch = TickBatch()
        self._keep_state(sim)

    def __len__(self) -> int:
        return len(self._batch.ticks)

    def take(self) -> TickBatch:
        batch, self._batch = self._batch, TickBatch()
        return batch

    def gather(self, sim: Simulation) -> None:
        """This tick: its state, its events and the market's reasons."""
        events = sim.events  # computed on demand: once per tick here
        self._keep_state(sim)
        self._keep_events(sim, events)
        self._keep_why(sim, events.reassigned)

    def _keep_state(self, sim: Simulation) -> None:
        batch, tick = self._batch, sim.tick
        batch.ticks.append(tick)
        batch.positions.append(sim.positions)
        batch.targets.append(sim.targets.copy())
        batch.health.append(sim.health)
        batch.burning.append(sim.burning)
        batch.fuel.append(sim.fire_state.fuel)
        batch.intensity.append(sim.fire_state.intensity)
        tasks, bias = sim.market_tasks, sim.bias
        batch.bias_tasks.append(tasks)
        batch.bias.append(bias)
        if tasks is not None and bias is not None and tick % LABEL_EVERY == 0:
            market = sim.market
            shares = explain.contributions(sim.policy, market)
            batch.label_ticks.append(tick)
            batch.labels.append(explain.bias_labels(self.ids, market.tasks, bias, shares, self.names))

    def _keep_events(self, sim: Simulation, events: TickEvents) -> None:
        ids, struck = self.ids, set(events.aftershocks.tolist())
        lines = [(f"aftershock strikes {ids[b]}", "WARN") for b in events.aftershocks]
        lines += [(f"{ids[b]} ignites", "WARN") for b in events.ignited if b not in struck]
        lines += [(f"{ids[b]} extinguished at {sim.health[b]:.0%} health", "INFO") for b in events.extinguished]
        lines += [(f"{ids[b]} burnt out", "ERROR") for b in events.burnt_out]
        for agent in events.reassigned:
            lines.append((f"a{agent} -> {self._name(sim.targets[agent])}", "DEBUG"))
        for text, level in lines:
            self._batch.events.add(sim.tick, f"t{sim.tick} {text}", level)

    def _keep_why(self, sim: Simulation, reassigned: np.ndarray) -> None:
        """A line for each responder whose task changed."""
        if not len(reassigned):
            return
        lines = [f"t{sim.tick} {line}" for line in self._reasons(sim, reassigned)]
        for line in lines:
            self._batch.why.add(sim.tick, line)
        self._recent = (self._recent + lines)[-RECENT_WHY:]
        self._batch.documents.add(sim.tick, "\n".join(f"- {text}" for text in reversed(self._recent)))

    def _reasons(self, sim: Simulation, reassigned: np.ndarray) -> list[str]:
        market, bias = sim.market, sim.bias
        if market is None or bias is None:  # no market steered this choice
            reason = "an action given to the env" if sim.outside else f"the {sim.policy.name}'s own plan"
            return [f"a{agent} -> {self._name(sim.targets[agent])}: {reason} (no market bias)" for agent in reassigned]
        shares = explain.contributions(sim.policy, market)
        lines = []
        for agent in reassigned:
            target = int(sim.targets[agent])
            if target == UNASSIGNED:
                lines.append(f"a{agent} -> idle: no task it can reach")
                continue
            others = {int(b) for a, b in enumerate(sim.targets) if a != agent and b != UNASSIGNED}
            chosen, passed = explain.explain(market, bias, shares, self.names, int(agent), target, others)
            lines.append(explain.why_line(int(agent), chosen, passed, self.ids, self.weighted))
        return lines

    def _name(self, target: int) -> str:
        return self.ids[target] if target != UNASSIGNED else "idle"
