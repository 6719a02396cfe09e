"""Trials of several kinds sharing one runner's workers (`TrialRunner.run_jobs`)."""

import pytest

from learner.evaluation import TrialJob, TrialRunner, trial_seeds


def squares(batch: list[int], seeds: list[int], spec: str) -> list[dict]:
    return [{"trial": i, "seed": s, "kind": spec, "value": s * s % 997} for i, s in zip(batch, seeds, strict=True)]


def halves(batch: list[int], seeds: list[int], spec: str) -> list[dict]:
    return [{"trial": i, "seed": s, "kind": spec, "value": s // 2} for i, s in zip(batch, seeds, strict=True)]


def _jobs() -> list[TrialJob]:
    return [TrialJob(squares, "long", trial_seeds(1, 5), [0, 2, 3, 4]),
            TrialJob(halves, "short", trial_seeds(2, 7), list(range(7)), batch_size=3)]


def _by_job(pairs) -> dict[int, list[dict]]:
    found: dict[int, list[dict]] = {0: [], 1: []}
    for job, row in pairs:
        found[job].append(row)
    return {job: sorted(rows, key=lambda r: r["trial"]) for job, rows in found.items()}


@pytest.mark.parametrize("workers", [1, 2])
def test_every_row_comes_back_once_with_its_job(workers):
    runner = TrialRunner("local", workers, trials=11)
    try:
        found = _by_job(runner.run_jobs(_jobs()))
    finally:
        runner.close()
    for job, (kind, function) in enumerate((("long", squares), ("short", halves))):
        wanted = _jobs()[job]
        assert found[job] == function(wanted.missing, [wanted.seeds[i] for i in wanted.missing], kind)


def test_one_worker_runs_the_jobs_in_the_order_given():
    runner = TrialRunner("local", 1, trials=11)
    jobs = [job for job, _ in runner.run_jobs(_jobs())]
    assert jobs == [0] * 4 + [1] * 7


def test_a_job_is_cut_into_batches_but_never_fewer_than_workers():
    job = TrialJob(squares, "x", trial_seeds(3, 10), list(range(10)), batch_size=50)
    assert job.batches(2) == [list(range(5)), list(range(5, 10))]
    assert TrialJob(squares, "x", [], [], 4).batches(2) == []


def test_dask_gives_the_rows_the_local_pool_gives():
    pytest.importorskip("dask.distributed")
    local = TrialRunner("local", 2, trials=11)
    cluster = TrialRunner("dask", 2, trials=11)
    try:
        assert _by_job(cluster.run_jobs(_jobs())) == _by_job(local.run_jobs(_jobs()))
    finally:
        local.close()
        cluster.close()


@pytest.mark.parametrize("executor, workers", [("local", 1), ("local", 2), ("dask", 2)])
def test_meanwhile_runs_once_with_every_batch_handed_out_and_no_row_yet(executor, workers):
    """`meanwhile` (the caller's work the trials need not wait for) runs once, before the first
    row comes back, whatever runs the trials; the rows are the same as without it."""
    if executor == "dask":
        pytest.importorskip("dask.distributed")
    runner = TrialRunner(executor, workers, trials=11)
    calls: list[int] = []
    try:
        rows = []
        for pair in runner.run_jobs(_jobs(), meanwhile=lambda: calls.append(len(rows))):
            rows.append(pair)
        assert calls == [0]
        assert _by_job(rows) == _by_job(runner.run_jobs(_jobs()))
    finally:
        runner.close()
