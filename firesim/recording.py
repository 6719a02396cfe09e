"""Streaming disaster-response episodes to rerun (DESIGN §6).

The only firesim module that imports rerun. One explicit `rr.RecordingStream` per command,
written to a file sink with the blueprint embedded (or a spawned viewer). Each run logs
under its own root, `<run>/world/...`, `<run>/metrics/...`, `<run>/events`, so a comparison
is two subtrees of one recording placed side by side by the blueprint.

World coordinates are metres with y up; the static transform on `<run>/world` flips y so
that north is up in the viewer, whose 2D views draw y down.
"""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from firesim.simulation import Simulation
from market import UNASSIGNED

APPLICATION_ID = "firesim"

STREET = (38, 42, 50)
AGENT_COLOURS = np.array([(66, 165, 245), (171, 71, 188), (38, 198, 218), (255, 238, 88), (236, 64, 122),
                          (141, 110, 99), (120, 144, 156), (255, 255, 255)], dtype=np.uint8)
_INTACT, _BURNT, _BURNING = (129, 199, 132), (97, 97, 97), (255, 112, 67)


def _packed(rgb: np.ndarray) -> np.ndarray:
    """RGB rows as rerun's packed 0xRRGGBBAA, which it takes without conversion."""
    rgb = np.asarray(rgb, dtype=np.uint32)
    return (rgb[:, 0] << 24) | (rgb[:, 1] << 16) | (rgb[:, 2] << 8) | 0xFF


_STATE_COLOURS = _packed(np.array([_INTACT, _BURNT, _BURNING]))  # indexed by 0 intact, 1 gone, 2 burning

# Classes of the fire image: 0 street; 1..10 building cell by fuel left; 11..20 burning, by intensity.
_FUEL_LEVELS, _FIRE_LEVELS = 10, 10


def _fire_palette() -> list[rr.AnnotationInfo]:
    infos = [rr.AnnotationInfo(id=0, label="street", color=STREET)]
    charcoal, timber = np.array([45, 45, 45]), np.array([205, 190, 150])
    for level in range(_FUEL_LEVELS):
        colour = charcoal + (timber - charcoal) * level / (_FUEL_LEVELS - 1)
        infos.append(rr.AnnotationInfo(id=1 + level, label=f"fuel {(level + 1) * 10}%",
                                                 color=tuple(int(c) for c in colour)))
    ember, flame = np.array([150, 20, 10]), np.array([255, 230, 60])
    for level in range(_FIRE_LEVELS):
        colour = ember + (flame - ember) * level / (_FIRE_LEVELS - 1)
        infos.append(rr.AnnotationInfo(id=1 + _FUEL_LEVELS + level, label=f"burning {(level + 1) * 10}%",
                                                 color=tuple(int(c) for c in colour)))
    return infos


def world_view(run: str, name: str | None = None) -> rrb.Spatial2DView:
    # The origin is the run, not its world: a view does not apply its origin's own transform,
    # and the world's transform is what turns y up.
    return rrb.Spatial2DView(origin=run, contents=[f"{run}/world/**"], name=name or f"{run}: world",
                             background=rrb.Background(color=STREET))


def run_blueprint(run: str) -> rrb.Blueprint:
    """One episode: the world beside its value curve and event log."""
    return rrb.Blueprint(
        rrb.Horizontal(
            world_view(run),
            rrb.Vertical(
                rrb.TimeSeriesView(origin=f"{run}/metrics/value_remaining", name="value remaining"),
                rrb.TimeSeriesView(origin=f"{run}/metrics/burning_buildings", name="burning buildings"),
                rrb.TextLogView(origin=f"{run}/events", name="events"),
                row_shares=[2, 1, 2],
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(state="collapsed", timeline="tick", play_state="following"),
        collapse_panels=True,
    )


def open_recording(path: str | Path | None, blueprint: rrb.Blueprint, spawn: bool = False) -> rr.RecordingStream:
    """A new recording stream to `path` (or a spawned viewer), with `blueprint` embedded."""
    stream = rr.RecordingStream(APPLICATION_ID, make_default=False, make_thread_default=False)
    if spawn:
        stream.spawn(default_blueprint=blueprint)
    else:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        stream.save(str(path), default_blueprint=blueprint)
    return stream


class EpisodeRecorder:
    """Logs one run of a simulation under `<run>/`; call `log_tick(sim)` after every step.

    Per-tick data is gathered and sent as columns every `batch` ticks (and by `flush`), which
    costs a fraction of one `log` call per entity and tick. Call `flush()` before closing.
    """

    def __init__(self, stream: rr.RecordingStream, run: str, sim: Simulation, batch: int = 64) -> None:
        self.stream, self.run, self.batch = stream, run, batch
        self.centroids = np.array([b.centroid for b in sim.world.buildings])
        self.n_agents, self._dt = sim.config.n_agents, sim.config.dt
        self._agent_colours = _packed(AGENT_COLOURS[np.arange(self.n_agents) % len(AGENT_COLOURS)])
        self._building_state: np.ndarray | None = None
        self._fire: np.ndarray | None = None
        self._reset_buffers()
        self._log_static(sim)
        self._gather(sim)

    def _reset_buffers(self) -> None:
        self._ticks: list[int] = []
        self._positions: list[np.ndarray] = []
        self._origins: list[np.ndarray] = []
        self._vectors: list[np.ndarray] = []
        self._arrow_colours: list[np.ndarray] = []
        self._value: list[float] = []
        self._burning: list[float] = []
        self._building_ticks: list[int] = []
        self._building_colours: list[np.ndarray] = []
        self._fire_ticks: list[int] = []
        self._fire_images: list[bytes] = []
        self._event_ticks: list[int] = []
        self._event_text: list[str] = []
        self._event_level: list[str] = []

    def _log_static(self, sim: Simulation) -> None:
        log, run = self.stream.log, self.run
        width, height = sim.world.size
        log(f"{run}/world", rr.Transform3D(translation=[0.0, height, 0.0], mat3x3=np.diag([1.0, -1.0, 1.0])),
            static=True)
        rows, cols = sim.grid.shape
        log(f"{run}/world/fire", rr.Transform3D(scale=sim.grid.cell), rr.AnnotationContext(_fire_palette()),
            rr.SegmentationImage.from_fields(format=rr.components.ImageFormat(width=cols, height=rows,
                                                                               channel_datatype="U8"),
                                             opacity=1.0, draw_order=-10.0), static=True)
        outlines, self._ring_building = sim.world.outlines()
        ids = [sim.world.buildings[k].id for k in self._ring_building]
        log(f"{run}/world/buildings", rr.LineStrips2D(outlines, radii=0.35, labels=ids,
                                                      show_labels=False, draw_order=20.0), static=True)
        border = np.array([[0, 0], [width, 0], [width, height], [0, height], [0, 0]], dtype=float)
        log(f"{run}/world/border", rr.LineStrips2D([border], radii=0.5, colors=[(90, 90, 90)]), static=True)
        labels = [f"a{i}" for i in range(self.n_agents)]
        log(f"{run}/world/agents", rr.Points2D.from_fields(radii=sim.config.agent_radius * 1.5,
                                                           colors=self._agent_colours, labels=labels,
                                                           show_labels=True, draw_order=30.0), static=True)
        log(f"{run}/world/assignments", rr.Arrows2D.from_fields(radii=0.3, draw_order=25.0), static=True)
        log(f"{run}/metrics/value_remaining", rr.SeriesLines(names=f"{run}: value remaining", widths=2.0),
            static=True)
        log(f"{run}/metrics/burning_buildings", rr.SeriesLines(names=f"{run}: burning buildings"), static=True)

    def _gather(self, sim: Simulation) -> None:
        """Buffer this tick's state; unchanged building colours and fire cells are not kept again."""
        tick = sim.tick
        self._ticks.append(tick)
        self._positions.append(sim.positions.copy())
        assigned = np.flatnonzero(sim.targets != UNASSIGNED)
        self._origins.append(sim.positions[assigned])
        self._vectors.append(self.centroids[sim.targets[assigned]] - sim.positions[assigned])
        self._arrow_colours.append(self._agent_colours[assigned])
        self._value.append(sim.value_remaining)
        self._burning.append(float(sim.burning.sum()))
        state = np.where(sim.burning, 2, np.where(sim.health > 0, 0, 1))
        if self._building_state is None or not np.array_equal(state, self._building_state):
            self._building_state = state
            self._building_ticks.append(tick)
            self._building_colours.append(_STATE_COLOURS[state[self._ring_building]])
        classes = self._fire_classes(sim)
        if self._fire is None or not np.array_equal(classes, self._fire):
            self._fire = classes
            self._fire_ticks.append(tick)
            self._fire_images.append(classes.tobytes())

    def log_tick(self, sim: Simulation) -> None:
        self._gather(sim)
        self._gather_events(sim)
        if len(self._ticks) >= self.batch:
            self.flush()

    def flush(self) -> None:
        """Send everything buffered so far."""
        if not self._ticks:
            return
        send, run = self.stream.send_columns, self.run

        def timeline(ticks: list[int]) -> list:
            return [rr.TimeColumn("tick", sequence=ticks),
                    rr.TimeColumn("sim_time", duration=np.asarray(ticks, dtype=float) * self._dt)]

        ticks = timeline(self._ticks)
        positions = rr.Points2D.columns(positions=np.concatenate(self._positions))
        send(f"{run}/world/agents", ticks, positions.partition([self.n_agents] * len(self._ticks)))
        lengths = [len(o) for o in self._origins]
        send(f"{run}/world/assignments", ticks,
             rr.Arrows2D.columns(origins=np.concatenate(self._origins), vectors=np.concatenate(self._vectors),
                                 colors=np.concatenate(self._arrow_colours)).partition(lengths))
        send(f"{run}/metrics/value_remaining", ticks, rr.Scalars.columns(scalars=self._value))
        send(f"{run}/metrics/burning_buildings", ticks, rr.Scalars.columns(scalars=self._burning))
        if self._building_ticks:
            send(f"{run}/world/buildings", timeline(self._building_ticks),
                 rr.LineStrips2D.columns(colors=np.concatenate(self._building_colours)).partition(
                     [len(c) for c in self._building_colours]))
        if self._fire_ticks:
            send(f"{run}/world/fire", timeline(self._fire_ticks),
                 rr.SegmentationImage.columns(buffer=self._fire_images))
        if self._event_ticks:
            send(f"{run}/events", timeline(self._event_ticks),
                 rr.TextLog.columns(text=self._event_text, level=self._event_level))
        self._reset_buffers()

    def _fire_classes(self, sim: Simulation) -> np.ndarray:
        fire_grid, state = sim.fire_grid, sim.fire_state
        classes = np.zeros(sim.grid.n_cells, dtype=np.uint8)
        fuel_class = 1 + np.minimum((state.fuel * _FUEL_LEVELS).astype(np.int64), _FUEL_LEVELS - 1)
        fire_class = 1 + _FUEL_LEVELS + np.minimum((state.intensity * _FIRE_LEVELS).astype(np.int64), _FIRE_LEVELS - 1)
        classes[fire_grid.cell_index] = np.where(state.intensity > 0, fire_class, fuel_class)
        return classes.reshape(sim.grid.shape)

    def _gather_events(self, sim: Simulation) -> None:
        events, ids = sim.events, [b.id for b in sim.world.buildings]
        lines: list[tuple[str, str]] = []
        struck = set(events.aftershocks.tolist())
        lines += [(f"aftershock strikes {ids[b]}", "WARN") for b in events.aftershocks]
        lines += [(f"{ids[b]} ignites", "WARN") for b in events.ignited if b not in struck]
        lines += [(f"{ids[b]} extinguished at {sim.health[b]:.0%} health", "INFO") for b in events.extinguished]
        lines += [(f"{ids[b]} burnt out", "ERROR") for b in events.burnt_out]
        for agent in events.reassigned:
            target = sim.targets[agent]
            lines.append((f"a{agent} -> {ids[target] if target != UNASSIGNED else 'idle'}", "DEBUG"))
        for text, level in lines:
            self._event_ticks.append(sim.tick)
            self._event_text.append(text)
            self._event_level.append(level)



def close(stream: rr.RecordingStream, *recorders: EpisodeRecorder) -> None:
    """Send what the recorders still hold, then finish the file (or the viewer connection)."""
    for recorder in recorders:
        recorder.flush()
    stream.flush()
    stream.disconnect()


@contextmanager
def recorded_episode(path: str | Path | None, spawn: bool, sim: Simulation, run: str):
    """An EpisodeRecorder of `sim` under `run`, to a file (or a spawned viewer), closed on the
    way out whatever happens, so an interrupted episode still leaves a recording that verifies."""
    stream = open_recording(path, run_blueprint(run), spawn=spawn)
    recorder = EpisodeRecorder(stream, run, sim)
    try:
        yield recorder
    finally:
        close(stream, recorder)


# ------------------------------------------------------------------ demonstrations and training


def demos_blueprint() -> rrb.Blueprint:
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial2DView(origin="demos", contents=["demos/world/**"], name="scene",
                              background=rrb.Background(color=STREET)),
            rrb.TextDocumentView(origin="demos/note", name="demonstration"),
            column_shares=[3, 1],
        ),
        rrb.TimePanel(timeline="scene", play_state="paused"),
        collapse_panels=True,
    )


def record_demonstrations(stream: rr.RecordingStream, demos: list, pricer) -> None:
    """One step of the `scene` timeline per demonstration: the scene, the expert's allocation
    (coloured arrows) and the nearest-fire market's choice (grey arrows) where it differs."""
    from market import sequential_auction

    log = stream.log
    log("demos/world/fire", rr.AnnotationContext(_fire_palette()), static=True)
    for i, demo in enumerate(demos):
        scene, world = demo.scene, demo.scene.world
        stream.set_time("scene", sequence=i)
        model = pricer.model(world)
        width, height = world.size
        log("demos/world", rr.Transform3D(translation=[0.0, height, 0.0], mat3x3=np.diag([1.0, -1.0, 1.0])))
        classes = np.zeros(model.grid.n_cells, dtype=np.uint8)
        cells = model.fire_grid.cell_index
        owner = model.fire_grid.building_of_cell
        fuel_class = 1 + np.minimum((scene.health[owner] * _FUEL_LEVELS).astype(np.int64), _FUEL_LEVELS - 1)
        classes[cells] = np.where(scene.burning[owner], 1 + _FUEL_LEVELS + _FIRE_LEVELS // 2, fuel_class)
        log("demos/world/fire", rr.Transform3D(scale=model.grid.cell),
            rr.SegmentationImage(classes.reshape(model.grid.shape), opacity=1.0, draw_order=-10.0))
        state = np.where(scene.burning, 2, np.where(scene.health > 0, 0, 1))
        outlines, ring_building = world.outlines()
        log("demos/world/buildings", rr.LineStrips2D(outlines, radii=0.35, colors=_STATE_COLOURS[state[ring_building]],
                                                     labels=[world.buildings[k].id for k in ring_building],
                                                     show_labels=True))
        border = np.array([[0, 0], [width, 0], [width, height], [0, height], [0, 0]], dtype=float)
        log("demos/world/border", rr.LineStrips2D([border], radii=0.5, colors=[(90, 90, 90)]))
        n = len(scene.agents)
        colours = _packed(AGENT_COLOURS[np.arange(n) % len(AGENT_COLOURS)])
        log("demos/world/agents", rr.Points2D(scene.agents, radii=1.0, colors=colours,
                                              labels=[f"a{k}" for k in range(n)], show_labels=True))
        centroids = np.array([b.centroid for b in world.buildings])
        log("demos/world/assignments", rr.Arrows2D(origins=scene.agents, vectors=centroids[demo.allocation]
                                                   - scene.agents, colors=colours, radii=0.4))
        market = pricer.price(scene)
        default = market.tasks[sequential_auction(market.base).task_of_agent]
        differs = default != demo.allocation
        log("demos/world/default_choice", rr.Arrows2D(origins=scene.agents[differs],
                                                      vectors=centroids[default[differs]] - scene.agents[differs],
                                                      colors=[(150, 150, 150)], radii=0.25))
        ids = [b.id for b in world.buildings]
        text = (f"## {demo.name or f'example {i}'}\n\n{demo.note}\n\n"
                + "\n".join(f"- a{k} → **{ids[b]}** (nearest fire: {ids[d]})"
                            for k, (b, d) in enumerate(zip(demo.allocation, default, strict=True))))
        log("demos/note", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN))


def training_blueprint() -> rrb.Blueprint:
    return rrb.Blueprint(rrb.Vertical(
        rrb.TimeSeriesView(origin="training/objective", name="MMP objective"),
        rrb.TimeSeriesView(origin="training/agreement", name="training agreement"),
    ), collapse_panels=True)


def record_training(stream: rr.RecordingStream, objective: np.ndarray, agreement: np.ndarray) -> None:
    iterations = rr.TimeColumn("iteration", sequence=np.arange(1, len(objective) + 1))
    stream.log("training/objective", rr.SeriesLines(names="objective c(w)"), static=True)
    stream.log("training/agreement", rr.SeriesLines(names="fraction of demonstrated decisions"), static=True)
    stream.send_columns("training/objective", [iterations], rr.Scalars.columns(scalars=objective))
    stream.send_columns("training/agreement", [iterations], rr.Scalars.columns(scalars=agreement))


# ------------------------------------------------------------------ side by side


def comparison_blueprint(runs: list[str]) -> rrb.Blueprint:
    """The runs' worlds side by side above one plot where their value curves overlay."""
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Horizontal(*[world_view(run) for run in runs]),
            rrb.Horizontal(
                rrb.TimeSeriesView(origin="/", contents=[f"{run}/metrics/value_remaining" for run in runs],
                                   name="value remaining"),
                rrb.TimeSeriesView(origin="/", contents=[f"{run}/metrics/burning_buildings" for run in runs],
                                   name="burning buildings"),
            ),
            row_shares=[3, 1],
        ),
        rrb.TimePanel(state="collapsed", timeline="tick", play_state="following"),
        collapse_panels=True,
    )


def record_side_by_side(stream: rr.RecordingStream, sims: dict[str, Simulation], ticks: int) -> dict[str, float]:
    """Run each simulation `ticks` ticks, logging each under its own root; returns value remaining by run."""
    recorders = {run: EpisodeRecorder(stream, run, sim) for run, sim in sims.items()}
    for _ in range(ticks):
        for run, sim in sims.items():
            sim.step()
            recorders[run].log_tick(sim)
    for recorder in recorders.values():
        recorder.flush()
    return {run: sim.value_remaining for run, sim in sims.items()}
