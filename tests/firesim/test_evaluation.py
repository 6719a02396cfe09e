import json
import os

import pytest

from firesim.control.episode import SimConfig, make_simulation, run_episode
from firesim.learning.evaluation import BATCH_TRIALS, FireTrialSpec, batch_size, compare, fire_trials, record_trial
from learner.evaluation import read_rows, trial_seeds
from plumbing.inputs import InputError

SPEC = FireTrialSpec("expert", "default", ticks=60)


def rows_of(folder):
    return sorted((r["trial"], r["seed"], r["policy"], r["baseline"]) for r in read_rows(folder / "trials.jsonl"))


def test_a_trial_is_both_policies_on_the_same_episode():
    seed = trial_seeds(3, 1)[0]
    [row] = fire_trials([0], [seed], FireTrialSpec("default", "default", ticks=80))
    assert row["policy"] == row["baseline"]  # same world, same streams: identical runs
    alone = run_episode(make_simulation(seed, SimConfig()), 80)
    assert row["policy"] == alone  # `firesim run --seed SEED` replays the trial


def test_results_do_not_depend_on_workers_or_executor(tmp_path):
    one = compare(SPEC, 4, 5, tmp_path / "one", workers=1)
    two = compare(SPEC, 4, 5, tmp_path / "two", workers=2)
    assert rows_of(tmp_path / "one") == rows_of(tmp_path / "two")
    assert one["wins"] == two["wins"] and one["p_value"] == two["p_value"]


def test_dask_matches_the_local_pool_row_for_row(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None)
    try:
        compare(SPEC, 3, 9, tmp_path / "dask", executor="dask", scheduler=cluster.scheduler_address)
    finally:
        cluster.close()
    compare(SPEC, 3, 9, tmp_path / "local", workers=1)
    assert rows_of(tmp_path / "dask") == rows_of(tmp_path / "local")


def test_resume_runs_only_the_missing_trials(tmp_path):
    folder = tmp_path / "cmp"
    compare(SPEC, 3, 2, folder, workers=1)
    full = rows_of(folder)
    lines = (folder / "trials.jsonl").read_text().splitlines()
    (folder / "trials.jsonl").write_text(lines[0] + "\n" + lines[1][:10])  # interrupted mid-row
    seen = []
    summary = compare(SPEC, 3, 2, folder, workers=1, resume=True, on_row=seen.append)
    assert rows_of(folder) == full and summary["trials"] == 3
    assert seen == [1, 1, 1]  # one row kept, two run again
    with pytest.raises(InputError, match="--resume"):
        compare(SPEC, 3, 2, folder, workers=1)  # not without --resume
    with pytest.raises(InputError, match="other settings"):
        compare(FireTrialSpec("expert", "default", ticks=61), 3, 2, folder, workers=1, resume=True)


def test_outputs_summary_histogram_and_recording(tmp_path):
    folder = tmp_path / "cmp"
    summary = compare(SPEC, 3, 4, folder, workers=1)
    on_disk = json.loads((folder / "summary.json").read_text())
    assert on_disk["wins"] == summary["wins"]
    for key in ("trials", "wins", "losses", "ties", "mean_policy", "mean_baseline", "p_value", "policy", "baseline",
                "median_policy", "difference_ci95", "sign_test_p_value"):
        assert key in summary
    assert (folder / "histogram.png").read_bytes()[:4] == b"\x89PNG"
    path = folder / "trial_000.rrd"
    values = record_trial(SPEC, 0, trial_seeds(4, 1)[0], path)
    assert path.exists() and set(values) == {"expert", "default"}
    row = next(r for r in read_rows(folder / "trials.jsonl") if r["trial"] == 0)
    assert values["expert"] == row["policy"] and values["default"] == row["baseline"]


# ------------------------------------------------------------------ a folder two commands could share


def test_a_folder_in_use_is_refused_and_nothing_is_done_twice(tmp_path):
    from learner.evaluation import TrialFolderError, TrialLog

    seeds = trial_seeds(5, 3)
    holder = TrialLog(tmp_path / "cmp", {"a": 1}, resume=False, seeds=seeds)
    try:
        with pytest.raises(TrialFolderError, match="in use"):
            compare(SPEC, 3, 5, tmp_path / "cmp", workers=1, resume=True)
    finally:
        holder.close()
    assert (tmp_path / "cmp" / "trials.jsonl").read_text() == ""


@pytest.mark.parametrize("bad_row, message", [
    ({"trial": 1, "seed": None, "policy": 0.5, "baseline": 0.5}, "seed"),
    ({"trial": 7, "seed": 1, "policy": 0.5, "baseline": 0.5}, "outside"),
    ({"trial": 0, "seed": 0, "policy": "0.5", "baseline": 0.5}, "finite number"),
])
def test_rows_that_are_not_the_batchs_own_are_refused_on_resume(tmp_path, bad_row, message):
    folder = tmp_path / "cmp"
    compare(SPEC, 3, 5, folder, workers=1)
    seeds = trial_seeds(5, 3)
    row = dict(bad_row, seed=seeds[bad_row["trial"] % 3] if bad_row["seed"] is not None and
               bad_row["trial"] < 3 else bad_row["seed"])
    with open(folder / "trials.jsonl", "a") as handle:
        handle.write(json.dumps(row) + "\n")
    with pytest.raises(InputError, match=message):
        compare(SPEC, 3, 5, folder, workers=1, resume=True)


def test_a_torn_last_line_is_dropped_and_a_corrupt_settings_file_refused(tmp_path):
    folder = tmp_path / "cmp"
    compare(SPEC, 2, 5, folder, workers=1)
    with open(folder / "trials.jsonl", "a") as handle:
        handle.write('{"trial": 1, "se')  # an interrupted write
    assert len(read_rows(folder / "trials.jsonl", trial_seeds(5, 2))) == 2
    (folder / "settings.json").write_text("{not json")
    with pytest.raises(InputError, match="settings.json: is not valid JSON"):
        compare(SPEC, 2, 5, folder, workers=1, resume=True)


def test_a_policy_edited_between_runs_is_not_mixed_into_the_batch(tmp_path):
    from firesim.learning.demos import bundled_path
    from firesim.learning.training import train_policy

    policy = tmp_path / "p.yaml"
    train_policy([bundled_path()], iterations=20).policy.save(policy)
    spec = FireTrialSpec(str(policy), "default", ticks=40)
    compare(spec, 2, 5, tmp_path / "cmp", workers=1)
    train_policy([bundled_path()], iterations=30).policy.save(policy)
    with pytest.raises(InputError, match="digests"):
        compare(spec, 4, 5, tmp_path / "cmp", workers=1, resume=True)


def test_an_unreachable_scheduler_leaves_nothing_behind(tmp_path):
    from learner.evaluation import SchedulerError

    with pytest.raises(SchedulerError):
        compare(SPEC, 2, 5, tmp_path / "cmp", executor="dask", scheduler="notanaddress")
    assert not (tmp_path / "cmp").exists()


def test_files_follow_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        compare(SPEC, 1, 5, tmp_path / "cmp", workers=1)
    finally:
        os.umask(old)
    assert all((p.stat().st_mode & 0o777) == 0o644 for p in (tmp_path / "cmp").iterdir())


def test_a_batch_on_dask_survives_a_killed_worker_with_every_trial_once(tmp_path):
    import logging
    import signal

    distributed = pytest.importorskip("dask.distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                       silence_logs=logging.ERROR)
    client = distributed.Client(cluster)
    try:
        pids = list(client.run(os.getpid).values())
        spec = FireTrialSpec("default", "default", ticks=120)
        finished = []

        def on_row(count):
            finished.append(count)
            if len(finished) == 2:  # the first rows are in: a worker dies, as a machine can
                os.kill(pids[0], signal.SIGKILL)

        compare(spec, 24, 11, tmp_path / "cluster", executor="dask", scheduler=cluster.scheduler_address,
                on_row=on_row)
    finally:
        client.close()
        cluster.close()
    compare(spec, 24, 11, tmp_path / "local", workers=1)
    assert rows_of(tmp_path / "cluster") == rows_of(tmp_path / "local")
    assert len(rows_of(tmp_path / "cluster")) == 24


def test_a_folder_stores_policy_files_relative_to_itself_and_names_as_they_are(tmp_path):
    from firesim.learning.evaluation import portable

    out = tmp_path / "results"
    assert portable(f"planner:{tmp_path / 'p.yaml'}", out) == "planner:../p.yaml"
    assert portable(str(out / "round_1" / "policy.yaml"), out) == "round_1/policy.yaml"
    for name in ("default", "expert", "iterated", "planner:iterated"):
        assert portable(name, out) == name


def test_trials_of_a_planning_policy_go_to_the_workers_one_at_a_time():
    """Lockstep speeds up markets, not planners: a comparison with the expert or a planner hands
    out single trials (a long one then holds back no other), any other batches of 50."""
    assert batch_size(FireTrialSpec("expert", "default")) == 1
    assert batch_size(FireTrialSpec("default", "planner:learned.yaml")) == 1
    assert batch_size(FireTrialSpec("learned.yaml", "default")) == BATCH_TRIALS == 50
