"""Streaming disaster-response episodes to rerun (DESIGN §6).

The only firesim module that imports rerun. One explicit `rr.RecordingStream` per command,
written to a file sink with the blueprint embedded (or a spawned viewer). Each run logs
under its own root, `<run>/world/...`, `<run>/metrics/...`, `<run>/events`, so a comparison
is two subtrees of one recording placed side by side by the blueprint.

World coordinates are metres with y up; the static transform on `<run>/world` flips y so
that north is up in the viewer, whose 2D views draw y down.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from firesim.simulation import NO_TARGET, Simulation

APPLICATION_ID = "firesim"

STREET = (38, 42, 50)
AGENT_COLOURS = np.array([(66, 165, 245), (171, 71, 188), (38, 198, 218), (255, 238, 88), (236, 64, 122),
                          (141, 110, 99), (120, 144, 156), (255, 255, 255)], dtype=np.uint8)
_INTACT, _BURNING, _BURNT = (129, 199, 132), (255, 112, 67), (97, 97, 97)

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
        rrb.TimePanel(timeline="tick", play_state="following"),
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
    """Logs one run of a simulation under `<run>/`; call `log_tick(sim)` after every step."""

    def __init__(self, stream: rr.RecordingStream, run: str, sim: Simulation) -> None:
        self.stream, self.run = stream, run
        self.centroids = np.array([b.centroid for b in sim.world.buildings])
        self._log_static(sim)
        self._log_state(sim)

    def _log_static(self, sim: Simulation) -> None:
        log, run = self.stream.log, self.run
        width, height = sim.world.size
        log(f"{run}/world", rr.Transform3D(translation=[0.0, height, 0.0], mat3x3=np.diag([1.0, -1.0, 1.0])),
            static=True)
        log(f"{run}/world/fire", rr.Transform3D(scale=sim.grid.cell), rr.AnnotationContext(_fire_palette()),
            static=True)
        outlines = [np.vstack([b.polygon, b.polygon[:1]]) for b in sim.world.buildings]
        log(f"{run}/world/buildings", rr.LineStrips2D(outlines, radii=0.35, labels=[b.id for b in sim.world.buildings],
                                                      show_labels=False, draw_order=20.0), static=True)
        border = np.array([[0, 0], [width, 0], [width, height], [0, height], [0, 0]], dtype=float)
        log(f"{run}/world/border", rr.LineStrips2D([border], radii=0.5, colors=[(90, 90, 90)]), static=True)
        log(f"{run}/metrics/value_remaining", rr.SeriesLines(names=f"{run}: value remaining", widths=2.0),
            static=True)
        log(f"{run}/metrics/burning_buildings", rr.SeriesLines(names=f"{run}: burning buildings"), static=True)

    def _time(self, sim: Simulation) -> None:
        self.stream.set_time("tick", sequence=sim.tick)
        self.stream.set_time("sim_time", duration=sim.tick * sim.config.dt)

    def _log_state(self, sim: Simulation) -> None:
        self._time(sim)
        log, run = self.stream.log, self.run
        colours = np.where(sim.burning[:, None], _BURNING, np.where(sim.health[:, None] > 0, _INTACT, _BURNT))
        log(f"{run}/world/buildings", rr.LineStrips2D.from_fields(colors=colours.astype(np.uint8)))
        log(f"{run}/world/fire", rr.SegmentationImage(self._fire_classes(sim), opacity=1.0, draw_order=-10.0))
        n = sim.config.n_agents
        log(f"{run}/world/agents", rr.Points2D(sim.positions, radii=sim.config.agent_radius * 1.5,
                                               colors=AGENT_COLOURS[np.arange(n) % len(AGENT_COLOURS)],
                                               labels=[f"a{i}" for i in range(n)], show_labels=True, draw_order=30.0))
        assigned = np.flatnonzero(sim.targets != NO_TARGET)
        vectors = self.centroids[sim.targets[assigned]] - sim.positions[assigned]
        log(f"{run}/world/assignments", rr.Arrows2D(origins=sim.positions[assigned], vectors=vectors, radii=0.3,
                                                    colors=AGENT_COLOURS[assigned % len(AGENT_COLOURS)],
                                                    draw_order=25.0))
        log(f"{run}/metrics/value_remaining", rr.Scalars(sim.value_remaining))
        log(f"{run}/metrics/burning_buildings", rr.Scalars(float(sim.burning.sum())))

    def _fire_classes(self, sim: Simulation) -> np.ndarray:
        fire_grid, state = sim.fire_grid, sim.fire_state
        classes = np.zeros(sim.grid.n_cells, dtype=np.uint8)
        fuel_class = 1 + np.minimum((state.fuel * _FUEL_LEVELS).astype(np.int64), _FUEL_LEVELS - 1)
        fire_class = 1 + _FUEL_LEVELS + np.minimum((state.intensity * _FIRE_LEVELS).astype(np.int64), _FIRE_LEVELS - 1)
        classes[fire_grid.cell_index] = np.where(state.intensity > 0, fire_class, fuel_class)
        return classes.reshape(sim.grid.shape)

    def _log_events(self, sim: Simulation) -> None:
        events, ids = sim.events, [b.id for b in sim.world.buildings]
        lines: list[tuple[str, str]] = []
        struck = set(events.aftershocks.tolist())
        lines += [(f"aftershock strikes {ids[b]}", "WARN") for b in events.aftershocks]
        lines += [(f"{ids[b]} ignites", "WARN") for b in events.ignited if b not in struck]
        lines += [(f"{ids[b]} extinguished at {sim.health[b]:.0%} health", "INFO") for b in events.extinguished]
        lines += [(f"{ids[b]} burnt out", "ERROR") for b in events.burnt_out]
        for agent in events.reassigned:
            target = sim.targets[agent]
            lines.append((f"a{agent} -> {ids[target] if target != NO_TARGET else 'idle'}", "DEBUG"))
        for text, level in lines:
            self.stream.log(f"{self.run}/events", rr.TextLog(text, level=level))

    def log_tick(self, sim: Simulation) -> None:
        self._log_state(sim)
        self._log_events(sim)


def close(stream: rr.RecordingStream) -> None:
    stream.flush()
    stream.disconnect()
