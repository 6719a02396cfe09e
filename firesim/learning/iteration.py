"""Expert iteration (`firesim iterate`): DAgger on the states the learned policy visits,
labelled by a rollout planner on the learned market (while something burns) and by the
coverage teacher of waiting places (while nothing burns), MMP again, round after round.

Round 0 is the policy learned from the six bundled scenes. Round k plays episodes with round
k-1's policy and labels states on the way: busy ones with a rollout planner whose base policy
is round k-1's market (`firesim.control.planner`), idle ones with `firesim.control.spacing`'s coverage
teacher. It adds the labels to every earlier round's (the six scenes included) and refines
round k-1's fire weight and its waiting_apart spacing on them all; the other weights stay
round 0's. With `teach="values"` (cost-sensitive, as in AggreVaTe) a busy label teaches
instead that the planner's best candidate must beat each other one it weighed by what that
one loses in its futures, and all nine weights move. Every round is measured on the same
paired evaluation trials against the default, and its planner on the first of them.

DIR/round_k/ holds policy.yaml, demos.yaml (the labels so far), labels/ (the labelled
episodes, resumable) and the comparisons evaluation/ and planner/; DIR/rounds.jsonl has a row
per finished round (with, from round 1, `vs_round_0`: its paired gain over round 0 on the same
trials), and DIR/rounds.png draws them.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from firesim.control.episode import make_simulation
from firesim.control.names import PLANNER, resolve_policy
from firesim.control.planner import PlannerSettings, RolloutPlanner
from firesim.control.spacing import INTERACTIONS, WAITING_APART, coverage_allocation, spacing_kernel
from firesim.core.environment import EpisodeSeeds, SimConfig
from firesim.core.features import FEATURE_NAMES
from firesim.learning.demos import Demonstration, Scene, ScenePricer, bundled_path, load_demos, save_demos
from firesim.learning.evaluation import Comparison, FireTrialSpec, compare
from firesim.learning.training import TRAINING, demonstration_examples, train_policy
from firesim.viz.rounds_picture import draw_rounds, gain_over_first
from firesim.world.town import generate_world
from learner import LinearPolicy
from learner.evaluation import TrialJob, TrialLog, TrialRunner, file_digest, read_rows, read_settings, trial_seeds
from learner.examples import CandidateExample, InteractingExample
from learner.mmp import MaxMarginPlanner
from learner.policy_file import load_policy
from market import UNASSIGNED
from plumbing.inputs import InputError, atomic_write_text, locked_folder, short_repr, strict_json


@dataclass(frozen=True)
class IterationSettings:
    label_episodes: int = 12  # episodes of the last round's policy labelled per round
    labels_per_episode: int = 4
    label_every: int = 25  # ticks between the labelled states of an episode (while something burns)
    evaluation_trials: int = 100  # paired trials of each round's policy against the default
    planner_trials: int = 4  # of those, the ones its planner also plays (a planned episode is a round's slowest part)
    iterations: int = 500  # of MMP for round 0
    refine_iterations: int = 1000  # of MMP for round k, from round k-1's weights (DAgger updates the policy)
    refine_step: float = 20.0  # seconds of bias per unit of feature and step
    # The planner leaves fires for intact buildings, which the market does only when the fire
    # weight nearly cancels fire_reward (about -960 s). At lambda = 0.001 the regulariser pulls
    # at such a weight with ~1 s per step, as hard as all the labels push, and held it at -20..-60
    # (round 3: 0.649 against round 0's 0.660); unregularised, the rounds find -956..-963
    # (0.652, 0.681, 0.671 with 32 futures). The margin and the tail average keep the weights finite.
    refine_regularization: float = 0.0
    teach: str = "choice"  # what a label teaches: the planner's choice, or "values" of all its candidates
    # Idle states (nothing burns) are labelled by the coverage teacher (`firesim.control.spacing`): the
    # planner never weighs them, and where responders wait between fires is the consistent gain.
    idle_labels_per_episode: int = 4
    # With teach="choice", a round moves only these weights (and the waiting_apart interaction),
    # the others held at round 0's: refining all nine, the labels' noise went into the rest and
    # round 3 moved by three points with which episodes were labelled (docs/expert_iteration.md).
    refine_features: tuple[str, ...] = ("fire",)
    regret_unit: float = 5.0  # with "values": m² a candidate loses that count one unit of MMP's loss (10 s)
    # The teacher: the planner with 64 futures a candidate, twice `planner:FILE`'s 32. Its labels
    # are noisy (two 32-future estimates of a state agree on 29 of 54 choices); with 64 the
    # rounds keep 0.678, 0.681, 0.679 (32: 0.652, 0.681, 0.671) for twice the labelling time.
    planner: PlannerSettings = field(default_factory=lambda: PlannerSettings(samples=64))


@dataclass(frozen=True)
class LabelSpec:
    policy: str  # the policy file whose episodes are labelled (and the planner's base)
    planner: PlannerSettings
    labels_per_episode: int
    label_every: int
    ticks: int = 500
    idle_labels_per_episode: int = 0


def label_episodes(indices: list[int], seeds: list[int], spec: LabelSpec) -> list[dict]:
    """Trial function: play each seed's episode with the policy and label states on the way,
    busy ones with the planner's allocation, idle ones with the coverage teacher's waiting
    places (a row per episode, JSON)."""
    rows = []
    pricer = ScenePricer()
    for index, seed in zip(indices, seeds, strict=True):
        policy = resolve_policy(spec.policy)
        planner = RolloutPlanner(policy, spec.planner)
        sim = make_simulation(seed, replace(SimConfig(), ticks=spec.ticks), policy=policy)
        labels, busy, idle = [], 0, 0
        for _ in range(spec.ticks):
            due = sim.tick % spec.label_every == spec.label_every // 2
            state = {"tick": sim.tick, "health": sim.health.tolist(), "burning": sim.burning.astype(int).tolist(),
                     "agents": sim.positions.tolist()} if due else {}
            if due and sim.burning.any() and busy < spec.labels_per_episode:
                busy += 1
                allocation = planner.plan(sim.layout, sim.state, 0)
                labels.append(state | {"allocation": allocation.tolist(), "coverage": 0,
                                       "deviates": int(not np.array_equal(allocation, planner.last_base)),
                                       "candidates": [] if planner.last_candidates is None else
                                       planner.last_candidates.tolist(),
                                       "values": [] if planner.last_values is None else planner.last_values.tolist()})
            elif due and not sim.burning.any() and idle < spec.idle_labels_per_episode:
                idle += 1
                market = pricer.price(Scene.of(sim))
                labels.append(state | {"allocation": coverage_allocation(sim.world, sim.health, market).tolist(),
                                       "coverage": 1})  # the coverage teacher's
            sim.step()
        rows.append({"trial": index, "seed": seed, "labels": labels})
    return rows


def candidate_examples(rows: list[dict], pricer: ScenePricer, regret_unit: float) -> list[CandidateExample]:
    """Each label as the planner weighed it: its candidates, with the value each lost against
    the best (in units of `regret_unit` m²), on the scene priced as the market prices it."""
    examples = []
    for row in sorted(rows, key=lambda r: r["trial"]):
        world = generate_world(18, EpisodeSeeds.from_seed(row["seed"]).world)
        for label in row["labels"]:
            if len(label.get("candidates", [])) < 2:
                continue
            scene = Scene(world, np.array(label["health"]), np.array(label["burning"], dtype=bool),
                          np.array(label["agents"]))
            market = pricer.price(scene)
            column = {int(b): j for j, b in enumerate(market.tasks)}
            candidates = np.array([[column.get(int(b), UNASSIGNED) for b in c] for c in label["candidates"]])
            values = np.array(label["values"])
            examples.append(CandidateExample(market.base, market.features.values, candidates,
                                             (values.max() - values) / regret_unit,
                                             name=f"trial{row['trial']}-t{label['tick']}"))
    return examples


def demonstrations_of(rows: list[dict], round_index: int) -> list[Demonstration]:
    """The labels as demonstrations in their episodes' worlds (generated from the seeds again)."""
    demos = []
    for row in sorted(rows, key=lambda r: r["trial"]):
        world = generate_world(18, EpisodeSeeds.from_seed(row["seed"]).world)
        for label in row["labels"]:
            allocation = np.array(label["allocation"], dtype=np.int64)
            if (allocation < 0).any() or len(set(allocation.tolist())) != len(allocation):
                continue  # a demonstration gives every responder its own task
            scene = Scene(world, np.array(label["health"]), np.array(label["burning"], dtype=bool),
                          np.array(label["agents"]))
            name = f"round{round_index}-trial{row['trial']}"
            teacher = ("the coverage teacher's waiting places" if label.get("coverage") else
                       "the rollout planner's allocation")
            demos.append(Demonstration(scene, allocation, name=f"{name}-t{label['tick']}", world_name=name,
                                       note=f"{teacher} on a state the last policy visited"))
    return demos


class Iteration:
    """The rounds of `firesim iterate` in one folder (resumable round by round, trial by trial)."""

    def __init__(self, out: Path, seed: int, settings: IterationSettings = IterationSettings(),
                 workers: int | None = None, resume: bool = False, executor: str = "local",
                 scheduler: str | None = None, say: Callable[[str], None] = lambda text: None) -> None:
        self.out, self.seed, self.settings, self.workers, self.say = out, seed, settings, workers, say
        self.resume, self.executor, self.scheduler = resume, executor, scheduler
        self.rounds_path = out / "rounds.jsonl"
        self.rows: list[dict] = []
        streams = np.random.SeedSequence(seed).generate_state(2)
        self.evaluation_seed, self.label_seed = int(streams[0]), int(streams[1])

    def run(self, rounds: int) -> list[dict]:
        """Run (or finish) rounds 0..`rounds`; the folder is held while they run, so a second
        iteration on it is refused, and what it holds is verified before it is used. A scheduler
        is reached first, so one that cannot be leaves nothing behind."""
        if self.scheduler is not None:
            TrialRunner(self.executor, 1, self.scheduler).close()  # a SchedulerError if unreachable
        with locked_folder(self.out, "iteration"):
            self._open_folder()
            for k in range(rounds + 1):
                if not any(r["round"] == k for r in self.rows):
                    self._round(k)
        return sorted(self.rows, key=lambda r: r["round"])

    def _open_folder(self) -> None:
        """Check the folder against these settings and verify its finished rounds (a torn last
        line is dropped and the file rewritten, so the next row starts on a line of its own)."""
        out, stored = self.out, self.out / "settings.json"
        started = self.rounds_path.exists() or any(out.glob("round_*"))
        if started and not self.resume:
            raise InputError(f"{out} already holds an iteration; use --resume to continue it or choose another folder")
        wanted = json.loads(strict_json({"seed": self.seed, "settings": asdict(self.settings)}))  # tuples as lists
        before = read_settings(out)
        if started and before is None:
            raise InputError(f"{out} holds rounds but no settings.json: they cannot be matched to these settings; "
                             "choose another folder")
        if before is not None and before != wanted:
            raise InputError(f"{out} was started with other settings: resume it with those, or choose another folder")
        atomic_write_text(stored, strict_json(wanted, indent=1))
        self.rows = _read_rounds(self.rounds_path, self.settings.evaluation_trials)
        for row in self.rows:
            self._verify(row)
        if self.rounds_path.exists():
            atomic_write_text(self.rounds_path, "".join(strict_json(r) + "\n" for r in self.rows))

    def _verify(self, row: dict) -> None:
        """A stored round must be what its folder's trials say (a hand-edited row is refused)."""
        k = row["round"]
        trials = read_rows(self.out / f"round_{k}" / "evaluation" / "trials.jsonl")
        policy = np.array([r["policy"] for r in trials])
        baseline = np.array([r["baseline"] for r in trials])
        if (len(trials) != self.settings.evaluation_trials or not (self.out / f"round_{k}" / "policy.yaml").exists()
                or not np.isclose(policy.mean(), row["mean_policy"], rtol=0, atol=1e-9)
                or int((policy > baseline).sum()) != row["wins_vs_default"]):
            raise InputError(f"{self.rounds_path}: round {k} does not match round_{k}/'s policy and trials; remove "
                             "its line and the ones after it to run them again, or choose another folder")

    def _round(self, k: int) -> None:
        start = time.perf_counter()
        folder = self.out / f"round_{k}"
        folder.mkdir(exist_ok=True)
        demos_so_far, planned = self._demonstrations(k, folder)
        policy = folder / "policy.yaml"
        if not policy.exists():
            self._train(k, folder, policy)
        row = self._measure(k, folder, policy, demos_so_far, planned)
        row["seconds"] = round(time.perf_counter() - start, 1)
        self.rows.append(row)
        with open(self.rounds_path, "a", encoding="utf-8") as handle:
            handle.write(strict_json(row) + "\n")
        self.say(f"round {k}: learned {row['mean_policy']:.3f} (wins {row['wins_vs_default']}), planner "
                 f"{row['mean_expert'] if row['mean_expert'] is None else round(row['mean_expert'], 3)}, "
                 f"default {row['mean_default']:.3f}, {row['demonstrations']} demonstrations, "
                 f"{row['seconds']:.0f} s")
        draw_rounds(self.rows, {r["round"]: self._learned_values(r["round"]) for r in self.rows},
                    self.evaluation_seed, self.out / "rounds.png")

    def _learned_values(self, k: int) -> np.ndarray:
        """Round k's policy's values on the evaluation trials, in trial order."""
        rows = read_rows(self.out / f"round_{k}" / "evaluation" / "trials.jsonl")
        return np.array([r["policy"] for r in sorted(rows, key=lambda r: r["trial"])])

    def _train(self, k: int, folder: Path, policy: Path) -> None:
        """Round 0 from the six scenes. Round k: the scenes and every round's labels so far,
        refining round k-1's weights (from scratch, MMP finds other weights that fit the scenes
        as well and play worse: 0.660 -> 0.637 in our runs). A label teaches its teacher's
        choice (`teach="choice"`: the fire weight and the waiting_apart interaction move) or,
        cost-sensitively as in AggreVaTe, every candidate the planner weighed by what that one
        lost in its futures (`teach="values"`: all nine weights move)."""
        settings = self.settings
        if k == 0:
            train_policy([bundled_path()], settings.iterations).policy.save(policy)
            return
        previous = load_policy(self.out / f"round_{k - 1}" / "policy.yaml", "firesim", FEATURE_NAMES,
                                     INTERACTIONS)
        if settings.teach == "choice":
            demos = [d for path in (bundled_path(), folder / "demos.yaml") for d in load_demos(path).demonstrations]
            refine_free_weights(previous, demos, settings, k).save(policy)
            return
        pricer = ScenePricer()
        examples = demonstration_examples([bundled_path()])
        for j in range(1, k + 1):
            rows = read_rows(self.out / f"round_{j}" / "labels" / "trials.jsonl")
            examples += candidate_examples(rows, pricer, settings.regret_unit)
        refine_policy(previous, examples, settings, k).save(policy)

    def _demonstrations(self, k: int, folder: Path) -> tuple[int, dict | None]:
        """Label round k's states (k >= 1) and write every round's labels so far; the count
        of demonstrations round k trains on, and the summary of round k's planner trials. These
        (on round k-1's policy, as the labels are) run beside the labelling, longest first, so
        that the labels fill the workers the last planned episode leaves idle."""
        scenes = len(load_demos(bundled_path()).demonstrations)
        if k == 0:
            return scenes, None
        previous = self.out / f"round_{k - 1}" / "policy.yaml"
        spec = LabelSpec(str(previous.resolve()), self.settings.planner, self.settings.labels_per_episode,
                         self.settings.label_every, idle_labels_per_episode=self.settings.idle_labels_per_episode)
        seeds = trial_seeds(self.label_seed + k, self.settings.label_episodes)
        log_settings = {"round": k, "policy": file_digest(previous), "spec": asdict(spec) | {"policy": "previous"}}
        runner = TrialRunner(self.executor, self.workers, self.scheduler, len(seeds) + self.settings.planner_trials)
        try:
            with self._planner_trials(k, folder) as planner:
                log = TrialLog(folder / "labels", log_settings, True, seeds)
                try:
                    labels = TrialJob(label_episodes, spec, seeds, [i for i in range(len(seeds)) if i not in log.rows])
                    self.say(f"round {k}: labelling {len(labels.missing)} episodes of round {k - 1}'s policy with its "
                             f"planner, and the planner on the first {self.settings.planner_trials} paired trials")
                    for job, row in runner.run_jobs([planner.job(), labels]):
                        (planner.add if job == 0 else log.add)(row)
                finally:
                    log.close()
                planned = planner.summary()
        finally:
            runner.close()
        demos = []
        for j in range(1, k + 1):
            demos += demonstrations_of(read_rows(self.out / f"round_{j}" / "labels" / "trials.jsonl"), j)
        save_demos(demos, folder / "demos.yaml")
        return scenes + len(demos), planned

    def _planner_trials(self, k: int, folder: Path) -> Comparison:
        """Round k's planner (on round k-1's market) against the default, on the first
        `planner_trials` of the paired trials: what the labels' teacher itself achieves."""
        base = (self.out / f"round_{k - 1}" / "policy.yaml").resolve()
        return Comparison(FireTrialSpec(PLANNER + str(base), "default", planner=self.settings.planner),
                          self.settings.planner_trials, self.evaluation_seed, folder / "planner", resume=True)

    def _measure(self, k: int, folder: Path, policy: Path, demonstrations: int, planned: dict | None) -> dict:
        settings = self.settings
        self.say(f"round {k}: {settings.evaluation_trials} paired trials against the default")
        learned = compare(FireTrialSpec(str(policy.resolve()), "default"), settings.evaluation_trials,
                          self.evaluation_seed, folder / "evaluation", self.executor, self.workers, self.scheduler,
                          resume=True)
        row = {"round": k, "demonstrations": demonstrations, "mean_policy": learned["mean_policy"],
               "mean_default": learned["mean_baseline"], "wins_vs_default": learned["wins"],
               "p_vs_default": learned["p_value"], "mean_expert": None, "planner_trials": 0}
        if planned is not None:
            row["vs_round_0"] = gain_over_first(self._learned_values(0), self._learned_values(k), self.evaluation_seed)
            same = [r["policy"] for r in read_rows(folder / "evaluation" / "trials.jsonl")
                    if r["trial"] < settings.planner_trials]
            row.update(mean_expert=planned["mean_policy"], planner_trials=settings.planner_trials,
                       mean_policy_on_planner_trials=float(np.mean(same)))
        return row


def refine_policy(previous: LinearPolicy, examples: list, settings: IterationSettings,
                  round_index: int) -> LinearPolicy:
    """Round k's policy: MMP on the examples from round k-1's weights, with the refinement's
    own step, budget and (no) regularisation (`IterationSettings`)."""
    mmp = dict(TRAINING, regularization=settings.refine_regularization, iterations=settings.refine_iterations,
               step_size=settings.refine_step)
    planner = MaxMarginPlanner(**mmp, initial_weights=previous.weights, track_agreement=False).fit(examples)
    training = dict(mmp, examples=len(examples), teach=settings.teach, round=round_index,
                    train_agreement=round(planner.train_agreement_, 4))
    return LinearPolicy("firesim", FEATURE_NAMES, planner.weights_, training)


def refine_free_weights(previous: LinearPolicy, demos: list[Demonstration], settings: IterationSettings,
                        round_index: int) -> LinearPolicy:
    """Round k's policy: MMP on the demonstrations moving only `settings.refine_features` and the
    waiting_apart interaction, from round k-1's values; the other weights' bias is held, as part
    of each example's fixed profits. While nothing burns the market spaces its awards by the
    interaction, so an idle example carries the spacing kernel between its tasks (a busy one zero)."""
    weights = np.array([previous.weights_by_name().get(n, 0.0) for n in FEATURE_NAMES])
    free = [FEATURE_NAMES.index(n) for n in settings.refine_features]
    held = [j for j in range(len(FEATURE_NAMES)) if j not in free]
    pricer = ScenePricer()
    examples = []
    for demo in demos:
        example = pricer.example(demo)
        tasks = np.flatnonzero(demo.scene.health > 0)  # the market's tasks, as the pricer orders them
        kernel = (np.zeros((len(tasks), len(tasks))) if demo.scene.burning.any() else
                  spacing_kernel(demo.scene.world)[np.ix_(tasks, tasks)])
        examples.append(InteractingExample(example.base + (example.features[:, held] @ weights[held])[None, :],
                                           example.features[:, free], example.demonstrated, name=example.name,
                                           decision=example.decision, interaction=kernel))
    start = np.append(weights[free], previous.interactions.get(WAITING_APART, 0.0))
    mmp = dict(TRAINING, regularization=settings.refine_regularization, iterations=settings.refine_iterations,
               step_size=settings.refine_step)
    planner = MaxMarginPlanner(**mmp, initial_weights=start, track_agreement=False).fit(examples)
    weights[free] = planner.weights_[:-1]
    training = dict(mmp, examples=len(examples), teach=settings.teach, round=round_index,
                    refined=list(settings.refine_features) + [WAITING_APART],
                    train_agreement=round(planner.train_agreement_, 4))
    return LinearPolicy("firesim", FEATURE_NAMES, weights, training,
                        interactions={WAITING_APART: float(planner.weights_[-1])})


def rounds_table(rows: list[dict]) -> str:
    """The rounds as a plain-text table (what `firesim iterate` prints)."""
    lines = [f"{'round':>5} {'demos':>6} {'learned':>8} {'vs round 0':>16} {'planner':>8} {'default':>8} {'wins':>5} "
             f"{'seconds':>8}"]
    for row in sorted(rows, key=lambda r: r["round"]):
        planner = "-" if row["mean_expert"] is None else f"{row['mean_expert']:.3f}"
        gain = row.get("vs_round_0")
        versus = "-" if gain is None else f"{100 * gain['mean_difference']:+.1f} (p {gain['p_value']:.2g})"
        lines.append(f"{row['round']:>5} {row['demonstrations']:>6} {row['mean_policy']:>8.3f} {versus:>16} "
                     f"{planner:>8} {row['mean_default']:>8.3f} {row['wins_vs_default']:>5} {row['seconds']:>8.0f}")
    return "\n".join(lines)


ROUND_FIELDS = {"mean_policy": (0.0, 1.0), "mean_default": (0.0, 1.0), "p_vs_default": (0.0, 1.0),
                "seconds": (0.0, 1e7)}


def _read_rounds(path: Path, trials: int) -> list[dict]:
    """The finished rounds, each checked for its fields and ranges, in order from round 0 (a last
    line torn by an interruption is dropped; any other bad line is an error naming it)."""
    if not path.exists():
        return []
    lines = path.read_text(encoding="utf-8", errors="replace").split("\n")
    rows: list[dict] = []
    for number, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line)
        except (json.JSONDecodeError, RecursionError):
            if number == len(lines):
                continue
            raise InputError(f"{path}: line {number}: not a JSON row; remove the line or use another folder") from None
        problem = _round_problem(row, len(rows), trials)
        if problem:
            raise InputError(f"{path}: line {number}: {problem}; remove the line or use another folder")
        rows.append(row)
    return rows


def _round_problem(row: object, expected: int, trials: int) -> str:
    def whole(value: object) -> bool:
        return isinstance(value, int) and not isinstance(value, bool)

    if not isinstance(row, dict) or not whole(row.get("round")):
        return "expected a row with an integer round"
    if row["round"] != expected:
        return f"round {short_repr(row['round'])} where round {expected} was expected (rounds are in order from 0)"
    for key, (low, high) in ROUND_FIELDS.items():
        value = row.get(key)
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not low <= value <= high:
            return f"{key} is {short_repr(value)}, expected a number from {low:g} to {high:g}"
    for key, high in (("wins_vs_default", trials), ("demonstrations", 10**7), ("planner_trials", trials)):
        if not whole(row.get(key)) or not 0 <= row[key] <= high:
            return f"{key} is {short_repr(row.get(key))}, expected a whole number from 0 to {high}"
    expert = row.get("mean_expert")
    if expert is not None and (not isinstance(expert, (int, float)) or isinstance(expert, bool)
                               or not 0.0 <= expert <= 1.0):
        return f"mean_expert is {short_repr(expert)}, expected null or a number from 0 to 1"
    gain = row.get("vs_round_0")
    if row["round"] >= 1 and not (isinstance(gain, dict) and all(
            isinstance(gain.get(k), (int, float)) and math.isfinite(gain[k]) for k in ("mean_difference", "p_value"))):
        return "vs_round_0 is missing or not a paired summary"
    return ""
