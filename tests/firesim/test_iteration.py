"""Beyond the paper's learner: the rollout planner, expert iteration, the learning curve and the
boosted model, at small scale (the full-scale figures are in the README and `firesim iterate`)."""

import json
import re
from dataclasses import replace

import numpy as np
import pytest

from firesim.cli.main import main
from firesim.control.episode import SimConfig, make_simulation
from firesim.control.names import load_firesim_policy
from firesim.control.planner import PlannerSettings, RolloutPlanner
from firesim.control.spacing import WAITING_APART
from firesim.core.features import FEATURE_NAMES
from firesim.learning import curve as curve_module
from firesim.learning.demos import Demonstration, ScenePricer, bundled_path, load_demos
from firesim.learning.iteration import (
    Iteration,
    IterationSettings,
    LabelSpec,
    demonstrations_of,
    label_episodes,
    refine_policy,
    rounds_table,
)
from firesim.learning.training import train_policy
from learner.boosting import BoostedPolicy
from learner.policy_file import load_policy
from plumbing.inputs import InputError, locked_folder

QUICK = PlannerSettings(horizon=20, commit=5, samples=2, swaps=1)


@pytest.fixture(scope="module")
def learned(tmp_path_factory):
    path = tmp_path_factory.mktemp("policy") / "learned.yaml"
    train_policy().policy.save(path)
    return path


def test_a_planner_that_never_deviates_plays_its_base_policys_episode(learned):
    policy = load_policy(learned, "firesim")
    planned = make_simulation(3, SimConfig(), policy=RolloutPlanner(policy, replace(QUICK, min_gain=np.inf)))
    alone = make_simulation(3, SimConfig(), policy=policy)
    for _ in range(80):
        planned.step()
        alone.step()
        assert np.array_equal(planned.targets, alone.targets)
    assert planned.value_remaining == alone.value_remaining


def test_planning_leaves_the_episode_as_it_was(learned):
    """Futures have their own streams and bodies: planning at a state changes nothing of it."""
    policy = load_policy(learned, "firesim")
    sim = make_simulation(5, SimConfig(), policy=policy)
    twin = make_simulation(5, SimConfig(), policy=policy)
    for _ in range(30):
        sim.step()
        twin.step()
    planner = RolloutPlanner(policy, QUICK)
    candidates = planner.candidates(sim.layout, 0, planner.plan(sim.layout, sim.state, 0))
    assert len({tuple(c) for c in candidates}) == len(candidates)  # distinct, the base allocation first
    assert np.array_equal(candidates[0], planner.last_base)
    for _ in range(40):
        sim.step()
        twin.step()
    assert sim.value_remaining == twin.value_remaining


def test_the_planners_futures_decide_inside_the_tick_as_outside_it(learned, monkeypatch):
    """Once every future follows the base market, it decides inside the compiled tick: the
    futures' values are those of deciding, then stepping, to the bit."""
    from firesim.control.market import MarketController

    policy = load_policy(learned, "firesim")
    sim = make_simulation(5, SimConfig(), policy=policy)
    for _ in range(30):
        sim.step()
    settings = replace(QUICK, horizon=40, samples=3)
    fused_calls = []
    fused_step = MarketController.decide_and_step

    def counted(self, layout, state):
        fused_calls.append(layout.n_episodes)
        return fused_step(self, layout, state)

    monkeypatch.setattr(MarketController, "decide_and_step", counted)
    fused = RolloutPlanner(policy, settings)
    fused.plan(sim.layout, sim.state, 0)
    monkeypatch.setattr(MarketController, "decide_and_step", lambda self, layout, state: None)
    plain = RolloutPlanner(policy, settings)
    plain.plan(sim.layout, sim.state, 0)
    assert fused.last_values is not None and len(fused.last_values) > 1
    assert len(fused_calls) >= settings.horizon - settings.commit - 10  # the futures went through it
    np.testing.assert_array_equal(fused.last_values, plain.last_values)


def test_the_futures_streams_are_reseeded_in_place(learned):
    """Each branch's futures begin the streams fresh generators of their seeds would, on the
    same generator objects from decision to decision (so the compiled tick's context is kept)."""
    from firesim.control.planner import _Futures

    sim = make_simulation(5, SimConfig(), policy=load_policy(learned, "firesim"))
    for _ in range(20):
        sim.step()
    futures = _Futures(sim.layout.model(0), 6)
    contexts = []
    for first in (3, 11):
        pairs = [np.array([first + k // 2, 100 + k // 2], dtype=np.uint32) for k in range(0, 6, 2)]
        seeds = [pairs[k // 2] for k in range(6)]
        branch = futures.branch(sim.layout, sim.state, 0, seeds)
        for k, (fire, after) in enumerate(zip(branch.fire_rngs, branch.aftershock_rngs, strict=True)):
            assert fire.bit_generator.state == np.random.default_rng(seeds[k][0]).bit_generator.state
            assert after.bit_generator.state == np.random.default_rng(seeds[k][1]).bit_generator.state
        assert branch.fire_rngs is futures.fire_rngs
        contexts.append(futures.layout.tick_context(branch))
        branch.fire_rngs[0].random(5)  # a future's stream moves on; the next branch begins it afresh
    assert contexts[0] is contexts[1]


def test_labels_become_demonstrations_in_their_episodes_worlds(learned):
    spec = LabelSpec(str(learned), QUICK, labels_per_episode=2, label_every=20)
    rows = label_episodes([0, 1], [11, 12], spec)
    assert json.loads(json.dumps(rows)) == rows  # plain JSON rows, as trial logs hold them
    demos = demonstrations_of(rows, 1)
    assert 1 <= len(demos) <= 4
    world = make_simulation(11, SimConfig()).world
    first = next(d for d in demos if "trial0" in d.name)
    assert [b.id for b in first.scene.world.buildings] == [b.id for b in world.buildings]
    assert (first.scene.health[first.allocation] > 0).all()


def small_iteration(out, resume=False, teach="choice"):
    settings = IterationSettings(label_episodes=2, labels_per_episode=2, label_every=30, evaluation_trials=4,
                                 planner_trials=1, iterations=50, refine_iterations=20, planner=QUICK, teach=teach)
    return Iteration(out, 3, settings, workers=1, resume=resume)


def test_iteration_writes_every_round_and_resumes_without_redoing_them(tmp_path):
    rows = small_iteration(tmp_path).run(1)
    assert [r["round"] for r in rows] == [0, 1]
    for key in ("demonstrations", "mean_policy", "mean_expert", "mean_default", "wins_vs_default", "seconds"):
        assert key in rows[1]
    assert rows[0]["mean_expert"] is None and rows[1]["planner_trials"] == 1
    assert rows[1]["demonstrations"] > rows[0]["demonstrations"] == 6
    for name in ("policy.yaml", "demos.yaml"):
        assert (tmp_path / "round_1" / name).exists()
    refined = load_firesim_policy(tmp_path / "round_1" / "policy.yaml")
    first = load_firesim_policy(tmp_path / "round_0" / "policy.yaml")
    assert WAITING_APART in refined.interactions and not first.interactions
    moved = [n for n, w in refined.weights_by_name().items() if w != first.weights_by_name()[n]]
    assert set(moved) <= {"fire"}  # only the weights the labels determine move; the rest stay round 0's
    gain = rows[1]["vs_round_0"]  # paired on the same trials, so the gain is the difference of the means
    assert gain["mean_difference"] == pytest.approx(rows[1]["mean_policy"] - rows[0]["mean_policy"])
    assert gain["difference_ci95"][0] <= gain["mean_difference"] <= gain["difference_ci95"][1]
    assert "vs_round_0" not in rows[0]
    assert (tmp_path / "rounds.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    table = rounds_table(rows).splitlines()
    assert "vs round 0" in table[0] and table[1].split()[:2] == ["0", "6"]
    assert f"{100 * gain['mean_difference']:+.1f} (p {gain['p_value']:.2g})" in table[2]
    written = (tmp_path / "rounds.jsonl").read_text()
    with pytest.raises(InputError, match="--resume"):
        small_iteration(tmp_path).run(1)
    assert small_iteration(tmp_path, resume=True).run(1) == rows
    assert (tmp_path / "rounds.jsonl").read_text() == written


def _rows_of(text: str) -> list[dict]:
    return [json.loads(line) for line in text.splitlines() if line.strip()]


def _damaged_rounds(written: str):
    """Members of the class "a rounds file someone else wrote": each with what the refusal names."""
    rows = _rows_of(written)
    line = lambda row: json.dumps(row) + "\n"  # noqa: E731
    yield "not JSON", written + "not json\n" + line(rows[1]), "line 3: not a JSON row"
    yield "a string", line(rows[0]) + '"abc"\n', "line 2: expected a row with an integer round"
    yield "a duplicate", written + line(rows[1]), "line 3: round 1 where round 2"
    yield "out of order", line(rows[1]) + line(rows[0]), "line 1: round 1 where round 0"
    yield "a later round", line(rows[0]) + line(dict(rows[1], round=5)), "line 2: round 5 where round 1"
    for key, bad in (("mean_policy", 7.0), ("mean_policy", -0.5), ("mean_policy", "abc"), ("wins_vs_default", 10**6),
                     ("wins_vs_default", 2.5), ("p_vs_default", None), ("demonstrations", -1), ("seconds", True)):
        yield f"{key}={bad!r}", line(rows[0]) + line(dict(rows[1], **{key: bad})), f"line 2: {key} is"
    yield "vs_round_0 missing", line(rows[0]) + line({k: v for k, v in rows[1].items() if k != "vs_round_0"}), \
        "vs_round_0 is missing"
    edited = dict(rows[1], mean_policy=round(1 - rows[1]["mean_policy"], 6))
    yield "an edited value in range", line(rows[0]) + line(edited), "round 1 does not match round_1/"
    yield "an edited count in range", line(rows[0]) + line(dict(rows[1], wins_vs_default=(rows[1][
        "wins_vs_default"] + 1) % 5)), "round 1 does not match"


def test_a_resumed_iteration_verifies_its_rounds_file(tmp_path):
    first = small_iteration(tmp_path / "it").run(1)
    written = (tmp_path / "it" / "rounds.jsonl").read_text()
    for name, text, message in _damaged_rounds(written):
        (tmp_path / "it" / "rounds.jsonl").write_text(text)
        with pytest.raises(InputError, match=re.escape(message)):
            small_iteration(tmp_path / "it", resume=True).run(1)
        assert (tmp_path / "it" / "rounds.jsonl").read_text() == text, name  # refused before anything is written
    # a last line torn by an interruption is dropped, and the next row starts on a line of its own
    (tmp_path / "it" / "rounds.jsonl").write_text(written.splitlines(keepends=True)[0] + '{"round": 1, "mea')
    def timeless(rows):
        return [{k: v for k, v in r.items() if k != "seconds"} for r in rows]

    assert timeless(small_iteration(tmp_path / "it", resume=True).run(1)) == timeless(first)
    assert timeless(_rows_of((tmp_path / "it" / "rounds.jsonl").read_text())) == timeless(_rows_of(written))
    (tmp_path / "it" / "settings.json").unlink()  # rounds without their settings cannot be matched to any
    with pytest.raises(InputError, match="no settings.json"):
        small_iteration(tmp_path / "it", resume=True).run(1)


def test_an_iteration_folder_moves_and_is_held_while_it_runs(tmp_path):
    first = small_iteration(tmp_path / "here").run(0)
    (tmp_path / "here").rename(tmp_path / "there")  # paths inside are relative to the folder
    rows = small_iteration(tmp_path / "there", resume=True).run(1)
    assert rows[0] == first[0] and [r["round"] for r in rows] == [0, 1]
    with locked_folder(tmp_path / "there", "test"), pytest.raises(InputError, match="in use"):
        small_iteration(tmp_path / "there", resume=True).run(1)


def test_the_learning_curve_draws_its_points(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(curve_module, "POINTS", ((1, "scenes"), (2, "expert")))
    assert main(["learning-curve", "--out", str(tmp_path), "--trials", "3", "--workers", "1", "--json",
                 "--quiet"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert [p["demonstrations"] for p in result["points"]] == [1, 2]
    for point in result["points"]:
        assert {"demonstrations", "source", "wins", "mean_policy", "ci95"} <= set(point)
        assert point["ci95"][0] <= point["mean_policy"] <= point["ci95"][1]
    assert (tmp_path / "learning_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["learning-curve", "--out", str(tmp_path), "--trials", "3", "--quiet"]) == 2  # not over it
    assert main(["learning-curve", "--out", str(tmp_path), "--trials", "3", "--workers", "1", "--resume", "--json",
                 "--quiet"]) == 0
    assert json.loads(capsys.readouterr().out)["points"] == result["points"]


def test_train_boosted_writes_trees_that_run_and_describe_themselves(tmp_path, capsys):
    out = tmp_path / "boosted.yaml"
    assert main(["train", "--model", "boosted", "--out", str(out), "--json", "--quiet"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["model"] == "boosted" and report["trees"] >= 1 and report["train_agreement"] == 1.0
    policy = load_policy(out, "firesim")
    assert isinstance(policy, BoostedPolicy) and len(policy.trees) == report["trees"]
    assert main(["run", "--policy", str(out), "--ticks", "30", "--json", "--quiet"]) == 0
    assert 0 <= json.loads(capsys.readouterr().out)["value_remaining"] <= 1
    assert main(["policy", str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["trees"] == report["trees"]


def test_a_planner_policy_by_name_plays_in_compare(tmp_path, learned, capsys):
    assert main(["compare", "--policy", f"planner:{learned}", "--trials", "1", "--ticks", "40", "--workers", "1",
                 "--out", str(tmp_path / "cmp"), "--json", "--quiet"]) == 0
    assert json.loads(capsys.readouterr().out)["trials"] == 1
    assert main(["compare", "--policy", "planner:nowhere.yaml", "--trials", "1", "--out",
                 str(tmp_path / "cmp2"), "--quiet"]) == 2


def test_labels_can_teach_the_values_of_every_candidate(tmp_path):
    rows = small_iteration(tmp_path, teach="values").run(1)
    policy = load_policy(tmp_path / "round_1" / "policy.yaml", "firesim")
    assert policy.training["teach"] == "values" and rows[1]["round"] == 1


def test_a_refinement_follows_labels_that_leave_a_fire_for_an_intact_building(learned):
    """The planner's firebreaks need a fire weight that nearly cancels fire_reward; the
    refinement must be able to reach it (100 steps of 2 s at lambda 0.001 could not)."""
    six = load_policy(learned, "firesim")
    pricer = ScenePricer()
    old = IterationSettings(refine_iterations=100, refine_step=2.0, refine_regularization=0.001)
    for demo in load_demos(bundled_path()).demonstrations:
        if len(demo.allocation) != 1:
            continue
        intact = np.flatnonzero(~demo.scene.burning & (demo.scene.health > 0))
        label = pricer.example(Demonstration(demo.scene, np.array([intact[-1]]), name="firebreak"))
        assert label.agreement(label.predict(six.weights)) == 0.0
        refined = refine_policy(six, [label], IterationSettings(), 1)
        assert label.agreement(label.predict(refined.weights)) == 1.0
        assert refined.weights[FEATURE_NAMES.index("fire")] < -500
        assert refined.training["regularization"] == 0.0 and refined.training["round"] == 1
        assert label.agreement(label.predict(refine_policy(six, [label], old, 1).weights)) == 0.0


def test_idle_states_are_labelled_by_the_coverage_teacher(learned):
    spec = LabelSpec(str(learned), QUICK, labels_per_episode=0, label_every=25, idle_labels_per_episode=3)
    rows = label_episodes([0, 1], [4, 5], spec)
    labels = [label for row in rows for label in row["labels"]]
    assert labels and all(label["coverage"] == 1 and not any(label["burning"]) for label in labels)
    assert all(len(set(label["allocation"])) == len(label["allocation"]) for label in labels)
    demos = demonstrations_of(rows, 1)
    assert len(demos) == len(labels) and all("coverage" in d.note for d in demos)


def test_an_iteration_on_a_dask_cluster_makes_the_same_rounds_to_the_byte(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    settings = IterationSettings(label_episodes=3, labels_per_episode=2, label_every=30, evaluation_trials=4,
                                 planner_trials=1, iterations=50, refine_iterations=20, planner=QUICK)
    Iteration(tmp_path / "local", 5, settings, workers=1).run(1)
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None)
    with cluster:
        Iteration(tmp_path / "dask", 5, settings, executor="dask", scheduler=cluster.scheduler_address).run(1)
    for k, name in ((0, "policy.yaml"), (1, "demos.yaml"), (1, "policy.yaml")):
        assert (tmp_path / "dask" / f"round_{k}" / name).read_bytes() == \
                (tmp_path / "local" / f"round_{k}" / name).read_bytes(), (k, name)


def test_an_iteration_whose_scheduler_cannot_be_reached_leaves_nothing(tmp_path):
    pytest.importorskip("dask.distributed")
    with pytest.raises(InputError, match="scheduler address"):
        Iteration(tmp_path / "it", 5, IterationSettings(), executor="dask", scheduler="notanaddress").run(1)
    assert not (tmp_path / "it").exists()
