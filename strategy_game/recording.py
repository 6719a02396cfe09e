"""Watching a game in rerun: bases, passages, agents running down them as pymunk bodies.

The outcome is the game's own seeded process: each passage's matchups are drawn first, in
order, and the physics only plays them out where the two sides meet. The only game module
that imports rerun.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pymunk
import rerun as rr
import rerun.blueprint as rrb
from rerun.blueprint.encodings import TimelineColumn

from plumbing.recording_file import RecordingFile
from strategy_game.features import Placement, task_name
from strategy_game.rules import GameOutcome

LANE_LENGTH, LANE_GAP, SPEED = 100.0, 20.0, 10.0  # metres, metres, metres per second
OURS, THEIRS = (66, 165, 245), (239, 83, 80)


# The text alone: the viewer's tick and entity-path columns are too narrow in a side panel.
_BODY_ONLY = rrb.TextLogColumns(timeline_columns=[TimelineColumn("tick", visible=False)], text_log_columns=["body"])


def blueprint() -> rrb.Blueprint:
    return rrb.Blueprint(rrb.Horizontal(
        rrb.Spatial2DView(origin="game/field", name="passages"),
        rrb.Vertical(rrb.TimeSeriesView(origin="game/score", name="points (and our score, the difference)"),
                     rrb.Tabs(rrb.TextLogView(origin="game/market/why", name="placements: why", columns=_BODY_ONLY),
                              rrb.TextLogView(origin="game/events", name="events", columns=_BODY_ONLY))),
        column_shares=[3, 2]), rrb.TimePanel(state="collapsed", timeline="tick", play_state="following"),
        collapse_panels=True)


def record_game(path: Path, advantages: np.ndarray, ours: tuple, theirs: tuple, outcome: GameOutcome,
                names: tuple[str, str], placements: list[Placement] | None = None) -> int:
    """Play one game out in physics, replaying the matchups `outcome` resolved (rules.play_one),
    and write it to `path`; returns the score the physics counted (the outcome's)."""
    stream = rr.RecordingStream("strategy_game", make_default=False, make_thread_default=False)
    file = RecordingFile(stream, path, blueprint())  # written beside, renamed when whole
    try:
        lanes = [LANE_GAP * (k + 1) for k in range(len(advantages))]
        log_field(stream, advantages, lanes, names)
        space = pymunk.Space()
        agents = place_agents(space, ours, theirs, lanes)
        log_placements(stream, placements, len(advantages), names[0])
        stream.log("game/events", rr.TextLog(f"{names[0]}: offense {list(map(int, ours[0]))}, defense "
                                             f"{list(map(int, ours[1]))}; {names[1]}: offense "
                                             f"{list(map(int, theirs[0]))}, defense {list(map(int, theirs[1]))}"),
                   static=True)
        plans = {key: list(results) for key, results in outcome.matchups.items()}
        points = [0, 0]
        for tick in range(40):
            stream.set_time("tick", sequence=tick)
            for body, team, _, role in agents:
                if role == "offense":
                    body.velocity = (SPEED * (1 if team == 0 else -1), 0.0)
            space.step(1.0)
            for team in (0, 1):
                for k in range(len(lanes)):
                    resolve_passage(stream, space, agents, plans, points, team, k, names)
            for body, team, k, role in agents:
                if role == "offense" and guards_ahead(agents, body, team, k):
                    body.velocity = (0.0, 0.0)
            log_tick(stream, agents, points, names)
    except BaseException:
        file.abandon()  # what was at the path stays
        raise
    file.finish()
    return points[0] - points[1]


def log_field(stream: rr.RecordingStream, advantages: np.ndarray, lanes: list[float], names: tuple[str, str]) -> None:
    """The passages with their advantages, and the two bases."""
    p = len(advantages)
    stream.log("game/field/passages", rr.LineStrips2D([[[0, y], [LANE_LENGTH, y]] for y in lanes],
                                                      labels=[f"passage {k}: advantage {a:.2f}"
                                                              for k, a in enumerate(advantages)],
                                                      radii=0.4, colors=[(120, 120, 120)]), static=True)
    stream.log("game/field/bases", rr.Boxes2D(centers=[[-5, LANE_GAP * (p + 1) / 2], [LANE_LENGTH + 5,
                                                                                        LANE_GAP * (p + 1) / 2]],
                                              sizes=[[6, LANE_GAP * p], [6, LANE_GAP * p]],
                                              labels=[names[0], names[1]], colors=[OURS, THEIRS]), static=True)


def place_agents(space: pymunk.Space, ours: tuple, theirs: tuple, lanes: list[float]) -> list[list]:
    """Every agent as a kinematic body at its team's end of its passage: [body, team, passage, role]."""
    agents = []
    for team, (offense, defense), direction in ((0, ours, 1.0), (1, theirs, -1.0)):
        home = 0.0 if team == 0 else LANE_LENGTH
        for k in range(len(lanes)):
            for role, count in (("offense", offense[k]), ("defense", defense[k])):
                for i in range(int(count)):
                    body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
                    x = home + direction * (12.0 if role == "defense" else 2.0 + i)
                    body.position = (x, lanes[k] + (i - count / 2) * 0.8)
                    space.add(body)
                    agents.append([body, team, k, role])
    return agents


def resolve_passage(stream: rr.RecordingStream, space: pymunk.Space, agents: list[list], plans: dict,
                    points: list[int], team: int, k: int, names: tuple[str, str]) -> None:
    """Team `team`'s attackers in passage k: a matchup when they reach the guards (its result
    replayed from the rules' draw), a point for each that gets through with no guard left."""
    sign = 1 if team == 0 else -1
    attackers = [a for a in agents if a[1] == team and a[2] == k and a[3] == "offense"]
    guards = [a for a in agents if a[1] != team and a[2] == k and a[3] == "defense"]
    front = max((a[0].position.x * sign for a in attackers), default=None)
    guard_x = (LANE_LENGTH - 12.0) if team == 0 else 12.0
    reached = front is not None and front >= guard_x * sign
    if reached and guards and plans[(team, k)]:
        won = plans[(team, k)].pop(0)
        loser = guards[0] if won else attackers[0]
        agents.remove(loser)
        space.remove(loser[0])
        stream.log("game/events", rr.TextLog(f"passage {k}: {names[team]} attacker "
                                             f"{'beats' if won else 'loses to'} a defender"))
    for a in attackers:
        if a in agents and a[0].position.x * sign >= (LANE_LENGTH if team == 0 else 0.0) * sign:
            if not [g for g in agents if g[1] != team and g[2] == k and g[3] == "defense"]:
                points[team] += 1
                agents.remove(a)
                space.remove(a[0])
                stream.log("game/events", rr.TextLog(f"passage {k}: {names[team]} scores"))


def log_tick(stream: rr.RecordingStream, agents: list[list], points: list[int], names: tuple[str, str]) -> None:
    positions = np.array([tuple(a[0].position) for a in agents]).reshape(-1, 2)
    colours = [OURS if a[1] == 0 else THEIRS for a in agents]
    stream.log("game/field/agents", rr.Points2D(positions, radii=0.8, colors=colours))
    stream.log(f"game/score/{names[0]}", rr.Scalars(float(points[0])))
    stream.log(f"game/score/{names[1]}", rr.Scalars(float(points[1])))
    stream.log("game/score/difference", rr.Scalars(float(points[0] - points[1])))


def log_placements(stream: rr.RecordingStream, placements: list[Placement] | None, passages: int,
                   name: str) -> None:
    """The market's placements in order: the task each agent went to, its score, the runner-up's."""
    stream.set_time("tick", sequence=0)
    if placements is None:
        stream.log("game/market/why", rr.TextLog(f"{name} does not place by market (a fixed or best-response "
                                                 "strategy): no auction to explain"))
        return
    for k, step in enumerate(placements):
        stream.log("game/market/why", rr.TextLog(
            f"agent {k + 1}: {task_name(step.task, passages)} (score {step.score:+.2f}) over "
            f"{task_name(step.runner_up, passages)} ({step.runner_up_score:+.2f})"))


def guards_ahead(agents: list, body, team: int, k: int) -> bool:
    """An attacker waits at the defenders' line while defenders remain there."""
    guard_x = (LANE_LENGTH - 12.0) if team == 0 else 12.0
    at_line = body.position.x >= guard_x if team == 0 else body.position.x <= guard_x
    return at_line and any(g[1] != team and g[2] == k and g[3] == "defense" for g in agents)
