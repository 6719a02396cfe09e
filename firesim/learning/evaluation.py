"""Paired comparisons in the fire domain: one trial = both policies on the same world and streams."""

from __future__ import annotations

import os
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from firesim.control.episode import controller_for, make_simulation
from firesim.control.names import PLANNER, policy_file, resolve_policy, with_file
from firesim.control.planner import PlannerSettings, RolloutPlanner
from firesim.core.batch import run_batch
from firesim.core.environment import EpisodeSeeds, Layout, SimConfig, WorldModel
from firesim.world.files import load_world
from firesim.world.town import World, generate_world
from learner import statistics
from learner.evaluation import TrialJob, TrialLog, TrialRunner, file_digest, read_rows, trial_seeds
from learner.statistics import paired_summary
from plumbing import plots
from plumbing.inputs import atomic_write_text, strict_json
from plumbing.plots import write_histogram

_WORLDS: dict[str, World] = {}  # world files loaded once per worker process
ROW_RANGES = {"policy": (0.0, 1.0), "baseline": (0.0, 1.0)}  # value remaining of both runs of a trial


@dataclass(frozen=True)
class FireTrialSpec:
    policy: str  # default, expert or a policy file
    baseline: str
    ticks: int = 500
    n_agents: int = 3
    n_buildings: int = 18
    world: str = "random"  # or a world file
    planner: PlannerSettings | None = None  # how a planner:FILE policy plans (None: its defaults)


def trial_world(spec: FireTrialSpec, seed: int) -> World:
    if spec.world == "random":
        return generate_world(spec.n_buildings, EpisodeSeeds.from_seed(seed).world)
    if spec.world not in _WORLDS:
        _WORLDS[spec.world] = load_world(spec.world)
    return _WORLDS[spec.world]


def trial_simulations(spec: FireTrialSpec, seed: int, also: tuple[str, ...] = ()):
    """The policy's and the baseline's simulations of one trial (then those of `also`'s
    policies), sharing the world's model."""
    config = replace(SimConfig(), n_agents=spec.n_agents, ticks=spec.ticks)
    model = WorldModel(trial_world(spec, seed), config)
    return [make_simulation(seed, config, policy=resolve_policy(name), model=model)
            for name in (spec.policy, spec.baseline, *also)]


BATCH_TRIALS = 50  # trials stepped in lockstep by one worker (100 episodes)


def plans_alone(name: str) -> bool:
    """Whether the policy of this name plans each episode on its own (the expert, a planner)."""
    return name == "expert" or name.startswith(PLANNER)


def batch_size(spec: FireTrialSpec) -> int:
    """Trials a worker steps in lockstep: one at a time where a policy plans each episode on its
    own, which lockstep does not speed up; single trials go to the workers as they free up, so
    a long one does not hold others back behind it."""
    return 1 if plans_alone(spec.policy) or plans_alone(spec.baseline) else BATCH_TRIALS


def fire_trials(indices: list[int], seeds: list[int], spec: FireTrialSpec) -> list[dict]:
    """Run these trials in lockstep: each one's value remaining of the policy and of the baseline.

    Episodes 2k and 2k+1 are trial k's policy and baseline, on one world; each is the episode
    `firesim run --seed` plays alone.
    """
    config = replace(SimConfig(), n_agents=spec.n_agents, ticks=spec.ticks)
    if spec.world == "random":
        models = [WorldModel(trial_world(spec, seed), config) for seed in seeds]
        layout = Layout(models, np.repeat(np.arange(len(models)), 2))
    else:  # one world file: every episode plays the same model
        layout = Layout([WorldModel(trial_world(spec, seeds[0]), config)], np.zeros(2 * len(seeds), dtype=np.int64))
    policies = [_controllers(name, len(seeds), spec.planner) for name in (spec.policy, spec.baseline)]
    controllers = [policies[role][k] for k in range(len(seeds)) for role in (0, 1)]
    values = run_batch(layout, [s for s in seeds for _ in (0, 1)], controllers, spec.ticks)
    return [{"trial": index, "seed": seed, "policy": values[2 * k], "baseline": values[2 * k + 1]}
            for k, (index, seed) in enumerate(zip(indices, seeds, strict=True))]


def _controllers(name: str, count: int, planner: PlannerSettings | None = None) -> list:
    """One controller for all of a policy's episodes; the expert plans each episode on its own."""
    if name.startswith(PLANNER) and planner is not None:
        base = resolve_policy(name.removeprefix(PLANNER))
        return [RolloutPlanner(base, planner, name=name) for _ in range(count)]
    if plans_alone(name):  # a planner keeps its episode's plan
        return [controller_for(resolve_policy(name)) for _ in range(count)]
    return [controller_for(resolve_policy(name))] * count


def compare(spec: FireTrialSpec, trials: int, seed: int, out: Path, executor: str = "local",
            workers: int | None = None, scheduler: str | None = None, resume: bool = False,
            on_row=None) -> dict:
    """Run (or finish) a comparison into `out`; returns the summary (also written to summary.json).

    Everything is checked (settings, the folder, the scheduler) before anything is written.
    """
    runner = TrialRunner(executor, workers, scheduler, trials)
    try:
        with Comparison(spec, trials, seed, out, resume) as comparison:
            if on_row is not None and comparison.done:
                on_row(comparison.done)
            for _, row in runner.run_jobs([comparison.job()], meanwhile=prepare_summary):
                if comparison.add(row) and on_row is not None:
                    on_row(1)
    finally:
        runner.close()
    return summarise(spec, out, seed)


class Comparison:
    """A comparison's folder, open for its trials: the job of the missing ones (for a
    `TrialRunner`, alone or beside other jobs), the rows as they come, then the summary."""

    def __init__(self, spec: FireTrialSpec, trials: int, seed: int, out: Path, resume: bool = False) -> None:
        # settings left at None are not written, so folders of older versions still resume
        settings = dict({k: v for k, v in asdict(spec).items() if v is not None}, trials=trials, seed=seed,
                        digests=policy_digests(spec))
        settings.update({role: portable(settings[role], out) for role in ("policy", "baseline")})
        self.spec, self.trials, self.seed, self.out = spec, trials, seed, out
        self.seeds = trial_seeds(seed, trials)
        self._log = TrialLog(out, settings, resume, self.seeds, ranges=ROW_RANGES)

    @property
    def done(self) -> int:
        return len(self._log.rows)

    def job(self) -> TrialJob:
        missing = [i for i in range(self.trials) if i not in self._log.rows]
        return TrialJob(fire_trials, self.spec, self.seeds, missing, batch_size(self.spec))

    def add(self, row: dict) -> bool:
        """Log a finished trial's row; False if it was in already (a retried task)."""
        return self._log.add(row)

    def summary(self) -> dict:
        """The comparison's summary (summary.json and histogram.png written), once its trials are in."""
        return summarise(self.spec, self.out, self.seed)

    def __enter__(self) -> Comparison:
        return self

    def __exit__(self, *exc) -> None:
        self._log.close()


def portable(name: str, out: Path) -> str:
    """A policy's name as a folder stores it: a file relative to the folder, so that a folder
    moved together with its policies (as `firesim iterate`'s rounds are) still resumes; the
    digests say whether the file is the same."""
    return with_file(name, lambda path: os.path.relpath(path.resolve(), Path(out).resolve()))


def policy_digests(spec: FireTrialSpec) -> dict[str, str]:
    """sha256 of each policy file of the comparison: a resumed batch must use the same policies."""
    roles = (("policy", spec.policy), ("baseline", spec.baseline))
    return {role: file_digest(policy_file(name)) for role, name in roles if policy_file(name) is not None}


def prepare_summary() -> None:
    """What `summarise` imports (scipy's tests, matplotlib), imported while the trials run."""
    statistics.prepare()
    plots.prepare()


def summarise(spec: FireTrialSpec, out: Path, seed: int) -> dict:
    rows = read_rows(out / "trials.jsonl")
    policy = np.array([r["policy"] for r in rows])
    baseline = np.array([r["baseline"] for r in rows])
    summary = paired_summary(policy, baseline, np.random.default_rng(seed))
    buildings = spec.n_buildings if spec.world == "random" else trial_world(spec, seed).n_buildings
    summary.update(policy=spec.policy, baseline=spec.baseline, ticks=spec.ticks, agents=spec.n_agents,
                   buildings=buildings, world=spec.world, seed=seed)
    atomic_write_text(out / "summary.json", strict_json(summary, indent=1))
    write_histogram(out / "histogram.png", policy, baseline, _label(spec.policy), _label(spec.baseline),
                    "fraction of building value remaining",
                    f"{len(rows)} paired trials: {_label(spec.policy)} wins {summary['wins']}, "
                    f"loses {summary['losses']}, p = {summary['p_value']:.2g}")
    return summary


def _label(name: str) -> str:
    path = policy_file(name)
    return name if path is None else ("planner:" if name.startswith(PLANNER) else "") + Path(path).stem


def record_trial(spec: FireTrialSpec, index: int, seed: int, path: Path, also: tuple[str, ...] = ()
                 ) -> dict[str, float]:
    """A side-by-side recording of one trial: the policy, the baseline and any policies of
    `also` on the same world and streams, each a subtree of one recording."""
    from firesim.viz import recording

    names = [_run_name(spec.policy, "policy"), _run_name(spec.baseline, "baseline"),
             *[_run_name(name, f"run{k}") for k, name in enumerate(also, 2)]]
    if len(set(names)) < len(names):
        names = ["policy", "baseline", *[f"run{k}" for k in range(2, 2 + len(also))]]
    sims = dict(zip(names, trial_simulations(spec, seed, also), strict=True))
    stream = recording.open_recording(path, recording.comparison_blueprint(list(sims)))
    try:
        return recording.record_side_by_side(stream, sims, spec.ticks)
    finally:
        recording.close(stream)


def _run_name(name: str, fallback: str) -> str:
    label = _label(name)
    return label if label.replace("_", "").isalnum() else fallback
