"""Streaming disaster-response episodes to rerun (DESIGN §6).

With `firesim.viz.demo_recording`, the only firesim modules that import rerun (what an
episode shows is gathered without rerun by `firesim.viz.episode_log`). One explicit `rr.RecordingStream` per command,
written to a file sink with the blueprint embedded (or a spawned viewer). Each run logs
under its own root, `<run>/world/...`, `<run>/metrics/...`, `<run>/events`, so a comparison
is two subtrees of one recording placed side by side by the blueprint.

World coordinates are metres with y up; the static transform on `<run>/world` flips y so
that north is up in the viewer, whose 2D views draw y down.
"""

from __future__ import annotations

import functools
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.blueprint.encodings import TimelineColumn

from firesim.control.episode import Simulation
from firesim.control.protocols import Controller, Policy, weights_of
from firesim.viz.episode_log import EpisodeLog, TickBatch
from firesim.viz.palette import (
    AGENT_COLOURS,
    BURNING,
    BURNT,
    FIRE_LEVELS,
    FUEL_LEVELS,
    INTACT,
    STREET,
    fire_colour,
    fuel_colour,
)
from market import UNASSIGNED
from plumbing import interrupts
from plumbing.inputs import InputError, one_line
from plumbing.recording_file import RecordingFile

APPLICATION_ID = "firesim"



def packed(rgb: np.ndarray) -> np.ndarray:
    """RGB rows as rerun's packed 0xRRGGBBAA, which it takes without conversion."""
    rgb = np.asarray(rgb, dtype=np.uint32)
    return (rgb[:, 0] << 24) | (rgb[:, 1] << 16) | (rgb[:, 2] << 8) | 0xFF


STATE_COLOURS = packed(np.array([INTACT, BURNT, BURNING]))  # indexed by 0 intact, 1 gone, 2 burning



@functools.cache
def _fire_context() -> rr.AnnotationContext:
    """The fire image's palette, built once a process (it costs a millisecond and never changes)."""
    return rr.AnnotationContext(fire_palette())


def fire_palette() -> list[rr.AnnotationInfo]:
    infos = [rr.AnnotationInfo(id=0, label="street", color=STREET)]
    for level in range(FUEL_LEVELS):
        colour = fuel_colour(level / (FUEL_LEVELS - 1))
        infos.append(rr.AnnotationInfo(id=1 + level, label=f"fuel {(level + 1) * 10}%",
                                       color=tuple(int(c) for c in colour)))
    for level in range(FIRE_LEVELS):
        colour = fire_colour(level / (FIRE_LEVELS - 1))
        infos.append(rr.AnnotationInfo(id=1 + FUEL_LEVELS + level, label=f"burning {(level + 1) * 10}%",
                                       color=tuple(int(c) for c in colour)))
    return infos


def world_view(run: str, name: str | None = None) -> rrb.Spatial2DView:
    # The origin is the run, not its world: a view does not apply its origin's own transform,
    # and the world's transform is what turns y up.
    return rrb.Spatial2DView(origin=run, contents=[f"{run}/world/**"], name=name or f"{run}: world",
                             background=rrb.Background(color=STREET))


# The tick is written into each line ("t 123 ..."): the viewer's own tick column is too
# narrow for it in a side panel and shows "#...".
_IMAGES_PER_CHUNK = 128  # fire images per chunk: the viewer loads a large chunk late

_HIDDEN_TIMES = [TimelineColumn("tick", visible=False), TimelineColumn("sim_time", visible=False)]
_LOG_COLUMNS = {"why": rrb.TextLogColumns(timeline_columns=_HIDDEN_TIMES, text_log_columns=["body"]),
                "events": rrb.TextLogColumns(timeline_columns=_HIDDEN_TIMES, text_log_columns=["loglevel", "body"])}


def reasoning_views(run: str) -> list:
    """What the market thought, for one run: its choices in words, each task's bias, the weights."""
    return [rrb.TextDocumentView(origin=f"{run}/market/latest", name=f"{run}: why now"),
            rrb.TextLogView(origin=f"{run}/market/why", name=f"{run}: why (log)", columns=_LOG_COLUMNS["why"]),
            rrb.TimeSeriesView(origin=f"{run}/market/bias", name=f"{run}: bias per task (s)"),
            rrb.Horizontal(rrb.BarChartView(origin=f"{run}/policy/weights", name=f"{run}: weights"),
                           rrb.TextDocumentView(origin=f"{run}/policy/card", name=f"{run}: policy"),
                           name=f"{run}: policy")]


def run_blueprint(run: str) -> rrb.Blueprint:
    """One episode: the world beside its curves, the event log and the market's reasoning (tabs)."""
    return rrb.Blueprint(
        rrb.Horizontal(
            world_view(run),
            rrb.Vertical(
                rrb.Tabs(rrb.TimeSeriesView(origin=f"{run}/metrics/value_remaining", name="value remaining"),
                         rrb.TimeSeriesView(origin=f"{run}/metrics/burning_buildings", name="burning buildings")),
                rrb.Tabs(*reasoning_views(run)[:1],
                         rrb.TextLogView(origin=f"{run}/events", name="events", columns=_LOG_COLUMNS["events"]),
                         *reasoning_views(run)[1:]),
                row_shares=[2, 3],
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(state="collapsed", timeline="tick", play_state="following"),
        collapse_panels=True,
    )


_WRITING: dict[int, RecordingFile] = {}  # stream -> the file it writes


def open_recording(path: str | Path | None, blueprint: rrb.Blueprint, spawn: bool = False) -> rr.RecordingStream:
    """A new recording stream to `path` (or a spawned viewer), with `blueprint` embedded. The file
    is written beside `path` and takes its place when `close` finishes it, so a failure leaves
    whatever was at `path` whole (`plumbing.recording_file`)."""
    stream = rr.RecordingStream(APPLICATION_ID, make_default=False, make_thread_default=False)
    if spawn:
        stream.spawn(default_blueprint=blueprint)
    else:
        _WRITING[id(stream)] = RecordingFile(stream, path, blueprint)
    return stream


class EpisodeRecorder:
    """Logs one run of a simulation under `<run>/`; call `log_tick(sim)` after every step.

    What a tick shows is gathered by an `EpisodeLog` and sent as columns every `batch` ticks
    (and by `flush`), which costs a fraction of one `log` call per entity and tick. Call
    `flush()` before closing.
    """

    def __init__(self, stream: rr.RecordingStream, run: str, sim: Simulation, batch: int = 256) -> None:
        self.stream, self.run, self.batch = stream, run, batch
        self.episode = EpisodeLog(sim)
        self.centroids = np.array([b.centroid for b in sim.world.buildings])
        self.n_agents, self._dt = sim.config.n_agents, sim.config.dt
        self._cell_index, self._n_cells = sim.fire_grid.cell_index, sim.grid.n_cells
        self._sizes = sim.sizes
        self._agent_colours = packed(AGENT_COLOURS[np.arange(self.n_agents) % len(AGENT_COLOURS)])
        self._building_state: np.ndarray | None = None
        self._fire: np.ndarray | None = None
        self._log_static(sim)

    def log_tick(self, sim: Simulation) -> None:
        with interrupts.held():  # a Ctrl-C mid-tick would leave the tick's columns of unequal length
            self.episode.gather(sim)
            if len(self.episode) >= self.batch:
                self.flush()

    def flush(self) -> None:
        """Send everything gathered so far (a file's disk checked for room first)."""
        batch = self.episode.take()
        if not batch.ticks:
            return
        file = _WRITING.get(id(self.stream))
        if file is not None:
            file.check_space()
        self._send_agents(batch)
        self._send_buildings(batch)
        self._send_fire(batch)
        self._send_text(batch)

    def _timeline(self, ticks: list[int]) -> list:
        return [rr.TimeColumn("tick", sequence=ticks),
                rr.TimeColumn("sim_time", duration=np.asarray(ticks, dtype=float) * self._dt)]

    def _log_static(self, sim: Simulation) -> None:
        log, run = self.stream.log, self.run
        width, height = sim.world.size
        log(f"{run}/world", rr.Transform3D(translation=[0.0, height, 0.0], mat3x3=np.diag([1.0, -1.0, 1.0])),
            static=True)
        rows, cols = sim.grid.shape
        log(f"{run}/world/fire", rr.Transform3D(scale=sim.grid.cell), _fire_context(),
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
        log(f"{run}/market/bias", rr.SeriesLines(names=[f"{run}: {i}" for i in self.episode.ids], widths=1.0),
            static=True)
        log(f"{run}/world/bias", rr.Points2D(self.centroids, radii=0.01, show_labels=False, draw_order=5.0),
            static=True)
        self._log_policy(sim.policy)

    def _log_policy(self, policy: Policy | Controller) -> None:
        """The policy's weights as a bar chart, and a card naming each bar (BarChart has no labels)."""
        run, linear = self.run, weights_of(policy)
        if linear is None:
            text = (f"**{policy.name}**: no bias. Every burning building is worth the same reward, so each "
                    "responder goes where travel costs least (the nearest fire).")
            self.stream.log(f"{run}/policy/weights", rr.BarChart([0.0]), static=True)
        else:
            names, weights = linear
            rows = "\n".join(f"| {k} | {name} | {w:+.2f} |" for k, (name, w) in enumerate(
                zip(names, weights, strict=True)))
            text = (f"**{policy.name}**: bias = Σ weight × feature, in seconds of travel.\n\n"
                    f"| bar | feature | weight (s per unit) |\n|---|---|---|\n{rows}")
            self.stream.log(f"{run}/policy/weights", rr.BarChart(weights), static=True)
        self.stream.log(f"{run}/policy/card", rr.TextDocument(text, media_type="text/markdown"), static=True)

    def _send_agents(self, batch: TickBatch) -> None:
        send, run, ticks = self.stream.send_columns, self.run, self._timeline(batch.ticks)
        positions = np.concatenate(batch.positions)
        send(f"{run}/world/agents", ticks,
             rr.Points2D.columns(positions=positions).partition([self.n_agents] * len(batch.ticks)))
        targets = np.concatenate(batch.targets)
        assigned = targets != UNASSIGNED
        colours = np.tile(self._agent_colours, len(batch.ticks))
        send(f"{run}/world/assignments", ticks,
             rr.Arrows2D.columns(origins=positions[assigned], vectors=self.centroids[targets[assigned]] -
                                 positions[assigned], colors=colours[assigned]).partition(
                 assigned.reshape(len(batch.ticks), -1).sum(axis=1)))

    def _send_buildings(self, batch: TickBatch) -> None:
        send, run, ticks = self.stream.send_columns, self.run, self._timeline(batch.ticks)
        health, burning = np.array(batch.health), np.array(batch.burning)  # (ticks, buildings)
        value = (health * self._sizes).sum(axis=1) / self._sizes.sum()
        send(f"{run}/metrics/value_remaining", ticks, rr.Scalars.columns(scalars=value))
        send(f"{run}/metrics/burning_buildings", ticks, rr.Scalars.columns(scalars=burning.sum(axis=1)))
        state = np.where(burning, 2, np.where(health > 0, 0, 1))
        changed, self._building_state = _changed_rows(state, self._building_state)
        if changed.size:
            colours = STATE_COLOURS[state[changed][:, self._ring_building]]
            send(f"{run}/world/buildings", self._timeline([batch.ticks[i] for i in changed]),
                 rr.LineStrips2D.columns(colors=colours.ravel()).partition([colours.shape[1]] * len(changed)))
        n = len(self.episode.ids)
        send(f"{run}/market/bias", ticks, rr.Scalars.columns(scalars=batch.bias_series(n).ravel()).partition(
            [n] * len(batch.ticks)))

    def _send_fire(self, batch: TickBatch) -> None:
        classes = _cell_classes(np.array(batch.fuel), np.array(batch.intensity))
        changed, self._fire = _changed_rows(classes, self._fire)
        if not changed.size:
            return
        images = np.zeros((len(changed), self._n_cells), dtype=np.uint8)  # whole images, from the building cells
        images[:, self._cell_index] = classes[changed]
        fire_ticks = [batch.ticks[i] for i in changed]
        for start in range(0, len(images), _IMAGES_PER_CHUNK):  # small chunks load fast in the viewer
            part = slice(start, start + _IMAGES_PER_CHUNK)
            self.stream.send_columns(f"{self.run}/world/fire", self._timeline(fire_ticks[part]),
                                     rr.SegmentationImage.columns(buffer=images[part]))  # one row (blob) per image

    def _send_text(self, batch: TickBatch) -> None:
        send, run = self.stream.send_columns, self.run
        if batch.events.ticks:
            send(f"{run}/events", self._timeline(batch.events.ticks),
                 rr.TextLog.columns(text=batch.events.text, level=batch.events.level))
        if batch.label_ticks:
            send(f"{run}/world/bias", self._timeline(batch.label_ticks),
                 rr.Points2D.columns(labels=[text for labels in batch.labels for text in labels]).partition(
                     [len(labels) for labels in batch.labels]))
        if batch.why.ticks:
            send(f"{run}/market/why", self._timeline(batch.why.ticks), rr.TextLog.columns(text=batch.why.text))
        if batch.documents.ticks:
            docs = batch.documents.text
            send(f"{run}/market/latest", self._timeline(batch.documents.ticks),
                 rr.TextDocument.columns(text=docs, media_type=["text/markdown"] * len(docs)))


def _cell_classes(fuel: np.ndarray, intensity: np.ndarray) -> np.ndarray:
    """The fire image's class of each building cell (rows: ticks): 1..10 by fuel left, 11..20 by
    burning intensity."""
    burning = intensity > 0
    level = np.where(burning, intensity, fuel) * FUEL_LEVELS  # the two scales have 10 levels each
    classes = np.minimum(level.astype(np.uint8), FUEL_LEVELS - 1)
    classes += np.where(burning, np.uint8(1 + FUEL_LEVELS), np.uint8(1))
    return classes


def _changed_rows(rows: np.ndarray, before: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the rows that differ from the row before them (the first from `before`), and
    the last row, to compare the next batch with: what did not change is not sent again."""
    previous = np.concatenate([rows[:1] if before is None else before[None], rows[:-1]])
    changed = np.flatnonzero((rows != previous).any(axis=1))
    if before is None:
        changed = np.union1d([0], changed)
    return changed, rows[-1].copy()


def close(stream: rr.RecordingStream, *recorders: EpisodeRecorder) -> None:
    """Send what the recorders still hold, then finish the file (or the viewer connection). A
    write that fails (a full disk) is an InputError naming the file, and the part file goes."""
    with interrupts.held():  # a second Ctrl-C lands after the file is whole
        file = _WRITING.pop(id(stream), None)
        try:
            for recorder in recorders:
                recorder.flush()
        except RuntimeError as exc:
            if file is not None:
                raise file.abandon(file.error(exc)) from None
            raise
        except BaseException:
            if file is not None:
                file.abandon()
            raise
        if file is None:
            stream.flush()
            stream.disconnect()
        else:
            file.finish()


@contextmanager
def recorded_episode(path: str | Path | None, spawn: bool, sim: Simulation, run: str):
    """An EpisodeRecorder of `sim` under `run`, to a file (or a spawned viewer), closed on the
    way out whatever happens, so an interrupted episode still leaves a recording that verifies."""
    stream = open_recording(path, run_blueprint(run), spawn=spawn)
    recorder = None
    try:
        recorder = EpisodeRecorder(stream, run, sim)
        yield recorder
    except RuntimeError as exc:  # rerun could not write (a full disk): the file goes, the error is one line
        file = _WRITING.pop(id(stream), None)
        if file is None:
            raise InputError(f"the viewer: the recording could not be sent ({one_line(str(exc))[:160]})") from None
        raise file.abandon(file.error(exc)) from None
    finally:
        if id(stream) in _WRITING or path is None:
            close(stream, *([recorder] if recorder is not None else []))


# ------------------------------------------------------------------ side by side


def comparison_blueprint(runs: list[str]) -> rrb.Blueprint:
    """The runs' worlds side by side above one plot where their value curves overlay, and tabs
    with each run's reasoning (why, bias, weights), so the worlds keep their room."""
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.Horizontal(*[world_view(run) for run in runs]),
            rrb.Horizontal(
                rrb.Tabs(rrb.TimeSeriesView(origin="/", contents=[f"{run}/metrics/value_remaining" for run in runs],
                                            name="value remaining"),
                         rrb.TimeSeriesView(origin="/", contents=[f"{run}/metrics/burning_buildings" for run in runs],
                                            name="burning buildings")),
                rrb.Tabs(*[view for run in runs for view in reasoning_views(run)]),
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
