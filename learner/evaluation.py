"""Paired trials, run locally in a process pool or on Dask, written as they finish (DESIGN §7).

Trial i of a comparison gets its own seed from `numpy.random.SeedSequence(seed).spawn`, and
both policies of the trial run with it, so the difference is the policy's. A domain supplies
a picklable `trial(index, seed, spec) -> row` function; every finished row is appended to
`trials.jsonl` at once, so an interrupted batch loses nothing and `resume` runs only the
missing trials. The rows do not depend on the executor or the number of workers.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import logging
import math
import os
import re
import signal
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from plumbing.heap import heap_kept
from plumbing.inputs import InputError, atomic_write_text, short_repr, short_text, strict_json

# Runs a batch of trials: (trial indices, their seeds, spec) -> one row per trial.
TrialFunction = Callable[[list[int], list[int], Any], list[dict]]


def trial_seeds(seed: int, trials: int) -> list[int]:
    """One seed per trial, each usable on its own (e.g. `firesim run --seed S` replays trial i)."""
    children = np.random.SeedSequence(seed).spawn(trials)
    return [int(child.generate_state(1, dtype=np.uint32)[0]) for child in children]


class TrialFolderError(InputError):
    """The output folder of a comparison cannot be used as it is (in use, other settings, bad rows)."""


class SchedulerError(InputError):
    """The Dask scheduler cannot be reached, or was lost during the batch."""


def read_rows(path: Path, seeds: list[int] | None = None, ranges: dict[str, tuple[float, float]] | None = None,
              ) -> list[dict]:
    """The rows of a trials file. A last line torn by an interruption is dropped; any other
    line that is not a valid row (given `seeds`: trial in range, its seed, finite numbers; given
    `ranges`: each named key present and inside its range) is a TrialFolderError naming the line,
    so a corrupt or edited file is never counted."""
    rows: dict[int, dict] = {}
    if not path.exists():
        return []
    text = path.read_text(encoding="utf-8")
    lines = text.split("\n")
    for number, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            row = json.loads(line, parse_constant=_refuse_constant)
        except (json.JSONDecodeError, ValueError, RecursionError):
            if number == len(lines):  # no newline after it: the write was interrupted
                continue
            raise TrialFolderError(f"{path}: line {number}: not a JSON row; remove the line or use another "
                                   "folder") from None
        problem = _row_problem(row, seeds) or _range_problem(row, ranges or {})
        if problem:
            raise TrialFolderError(f"{path}: line {number}: {problem}; remove the line or use another folder")
        if row["trial"] in rows and rows[row["trial"]] != row:
            raise TrialFolderError(f"{path}: line {number}: trial {row['trial']} appears twice with different "
                                   "results")
        rows[row["trial"]] = row
    return [rows[k] for k in sorted(rows)]


def _refuse_constant(name: str):
    raise ValueError(name)


def _row_problem(row: Any, seeds: list[int] | None) -> str:
    if not isinstance(row, dict) or not isinstance(row.get("trial"), int) or isinstance(row.get("trial"), bool):
        return "expected a row with an integer trial"
    if seeds is not None:
        if not 0 <= row["trial"] < len(seeds):
            return f"trial {row['trial']} is outside 0..{len(seeds) - 1}"
        if row.get("seed") != seeds[row["trial"]]:
            return f"trial {row['trial']} has seed {short_repr(row.get('seed'))}, expected {seeds[row['trial']]}"
    for key, value in row.items():
        if not _finite(value):
            return f"{short_repr(key)} is {short_repr(value)}, expected a finite number (or lists of them)"
    return ""


def _range_problem(row: dict, ranges: dict[str, tuple[float, float]]) -> str:
    for key, (low, high) in ranges.items():
        value = row.get(key)
        if not _finite(value) or isinstance(value, (list, dict)) or not low <= value <= high:
            return f"{key} is {short_repr(value)}, expected a number from {low:g} to {high:g}"
    return ""


def _finite(value: Any) -> bool:
    """A finite number, or a list or mapping of them (rows may carry structured results)."""
    if isinstance(value, list):
        return all(_finite(v) for v in value)
    if isinstance(value, dict):
        return all(_finite(v) for v in value.values())
    return not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)


def read_settings(folder: Path) -> dict | None:
    path = folder / "settings.json"
    if not path.exists():
        return None
    try:
        settings = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError, ValueError):
        raise TrialFolderError(f"{path}: is not valid JSON; use another folder") from None
    if not isinstance(settings, dict):
        raise TrialFolderError(f"{path}: expected a JSON object of settings; use another folder")
    return settings


class TrialLog:
    """trials.jsonl plus settings.json in an output folder, appended row by row.

    The folder is locked while the log is open, so two comparisons never write into it at
    once; the second is refused. Nothing is written before every check has passed.
    """

    def __init__(self, folder: Path, settings: dict, resume: bool, seeds: list[int],
                 ranges: dict[str, tuple[float, float]] | None = None) -> None:
        self.folder, self.path = folder, folder / "trials.jsonl"
        if self.path.exists() and not resume:
            raise TrialFolderError(f"{folder} already holds trials.jsonl; use --resume to continue it or choose "
                                   "another folder")
        created = not folder.exists()
        folder.mkdir(parents=True, exist_ok=True)
        self._lock = os.open(folder, os.O_RDONLY)
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(self._lock)
            raise TrialFolderError(f"{folder} is in use by another comparison running now; wait for it or "
                                   "choose another folder") from None
        try:
            before = read_settings(folder) if resume else None
            if resume and before is None and self.path.exists():
                raise TrialFolderError(f"{folder} holds trials but no settings.json: its rows cannot be matched to "
                                       "these settings; choose another folder")
            if before is not None and before != settings:
                changed = sorted(k for k in set(before) | set(settings) if before.get(k) != settings.get(k))
                raise TrialFolderError(f"{folder} was started with other settings ({', '.join(changed)}): "
                                       "resume it with those, or choose another folder")
            self.rows = {row["trial"]: row for row in read_rows(self.path, seeds, ranges)}
        except BaseException:
            self._release(remove=created)
            raise
        atomic_write_text(folder / "settings.json", strict_json(settings, indent=1))
        atomic_write_text(self.path, "".join(strict_json(r) + "\n" for r in self.rows.values()))  # drop torn lines
        self._handle = open(self.path, "a", encoding="utf-8")  # noqa: SIM115 - closed in close()

    def add(self, row: dict) -> bool:
        """Append a finished trial's row; False if that trial is in already (a retried task)."""
        if row["trial"] in self.rows:
            return False
        self.rows[row["trial"]] = row
        self._handle.write(strict_json(row) + "\n")
        self._handle.flush()
        os.fsync(self._handle.fileno())
        return True

    def _release(self, remove: bool = False) -> None:
        os.close(self._lock)
        if remove:
            try:
                self.folder.rmdir()  # only if we made it and it is still empty
            except OSError:
                pass

    def close(self) -> None:
        self._handle.close()
        self._release()


def file_digest(path: str | Path) -> str:
    """sha256 of a file's bytes: a policy edited between runs must not be mixed into one batch."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass(frozen=True)
class TrialJob:
    """Trials of one kind for a runner: `trials(batch, seeds, spec)` over the `missing` indices
    of `seeds`, in batches of at most `batch_size` (a batch steps its episodes in lockstep)."""

    trials: TrialFunction
    spec: Any
    seeds: list[int]
    missing: list[int]
    batch_size: int = 1

    def batches(self, workers: int) -> list[list[int]]:
        """Never fewer batches than workers while there are trials for them."""
        size = max(1, min(self.batch_size, -(-len(self.missing) // workers)))
        return [self.missing[i:i + size] for i in range(0, len(self.missing), size)]


class TrialRunner:
    """Where the trials run: a local process pool or a Dask cluster, connected before any file is
    written (an unreachable scheduler leaves nothing behind)."""

    def __init__(self, executor: str = "local", workers: int | None = None, scheduler: str | None = None,
                 trials: int = 1) -> None:
        self.executor, self.scheduler = executor, scheduler
        self.workers = max(1, min(workers or os.cpu_count() or 1, trials))  # never more workers than trials
        self._client = self._cluster = None
        if executor == "dask":
            self._client, self._cluster = _dask_client(scheduler, self.workers)

    def run(self, trials: TrialFunction, spec: Any, seeds: list[int], missing: list[int],
            batch_size: int = 1) -> Iterator[dict]:
        """Yield the rows of the `missing` trials as their batches finish (`TrialJob`)."""
        for _, row in self.run_jobs([TrialJob(trials, spec, seeds, missing, batch_size)]):
            yield row

    def run_jobs(self, jobs: list[TrialJob], meanwhile: Callable[[], None] | None = None) -> Iterator[tuple[int, dict]]:
        """Yield (the job's index, a row) as the batches of all the jobs finish. The jobs share
        the workers, their batches handed out in the order given: put the longest kind first,
        and the short ones fill the workers that free up while the last long batch runs.
        `meanwhile()` is called once every batch is handed out (the workers forked), for work
        of the caller's that the trials need not wait for (imports for the summary)."""
        tasks = [(j, batch) for j, job in enumerate(jobs) for batch in job.batches(self.workers)]
        if not tasks:
            return
        meanwhile = meanwhile or (lambda: None)
        if self._client is not None:
            yield from _run_dask(self._client, self.scheduler, jobs, tasks, meanwhile)
            return
        if self.workers == 1 or len(tasks) == 1:
            meanwhile()
            for j, batch in tasks:
                job = jobs[j]
                for row in job.trials(batch, [job.seeds[i] for i in batch], job.spec):
                    yield j, row
            return
        from concurrent.futures import ProcessPoolExecutor, as_completed

        with ProcessPoolExecutor(max_workers=min(self.workers, len(tasks)), initializer=_die_with_parent,
                                 initargs=(os.getpid(),)) as pool:
            futures = {pool.submit(run_trials, *_task_arguments(jobs[j], batch)): j for j, batch in tasks}
            meanwhile()
            try:
                for future in as_completed(futures):
                    for row in future.result():
                        yield futures[future], row
            finally:
                for future in futures:
                    future.cancel()

    def close(self) -> None:
        if self._client is not None:
            with contextlib.suppress(Exception):
                self._client.close(timeout=5)
        if self._cluster is not None:
            with contextlib.suppress(Exception):
                self._cluster.close(timeout=10)


def _task_arguments(job: TrialJob, batch: list[int]) -> tuple:
    """`run_trials`'s arguments for one batch of a job."""
    return job.trials, batch, [job.seeds[i] for i in batch], job.spec


def run_trials(trials: TrialFunction, batch: list[int], seeds: list[int], spec: Any) -> list[dict]:
    """A worker's task: trials(batch, seeds, spec) with freed memory kept in the process
    (`plumbing.heap`: a Dask worker is started asking glibc to hand it back at once)."""
    with heap_kept():
        return trials(batch, seeds, spec)


def _die_with_parent(parent: int) -> None:
    """In a pool worker: end when the comparison that started it ends, even by SIGKILL."""
    with contextlib.suppress(Exception):  # Linux: the kernel sends SIGKILL when the parent dies
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if os.getppid() != parent:  # it died before the line above ran
        os._exit(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle

    def watch() -> None:  # elsewhere: poll for the parent
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


_ADDRESS = re.compile(r"^(?:(?:tcp|tls|ws|wss|ucx)://)?[\w.\-\[\]:]+:\d{1,5}$|^inproc://\S+$")


def _dask_client(scheduler: str | None, workers: int):
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise SchedulerError("dask.distributed is not installed (pip install 'dask[distributed]')") from None
    logging.getLogger("distributed").setLevel(logging.ERROR)  # quiet unless something fails
    if scheduler is not None:
        if not _ADDRESS.match(scheduler):
            raise SchedulerError(f"expected a scheduler address like tcp://host:8786, got {short_repr(scheduler)}")
        try:
            return Client(scheduler, timeout="20s"), None
        except Exception as exc:  # noqa: BLE001 - OSError, TimeoutError, ValueError: all mean unreachable
            raise SchedulerError(f"cannot reach {scheduler} ({type(exc).__name__}: {short_text(str(exc), 120)})") \
                from None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.ERROR)
    return Client(cluster), cluster


_LOST_AFTER = 60.0  # seconds without a scheduler before the batch gives up


def _run_dask(client, scheduler: str | None, jobs: list[TrialJob], tasks: list[tuple[int, list[int]]],
              meanwhile: Callable[[], None]) -> Iterator[tuple[int, dict]]:
    """Submit one task per batch of trials (a lost worker costs one batch's work: Dask runs it
    again elsewhere) and yield (job, row) as they finish; a lost scheduler is a SchedulerError."""
    from dask.distributed import wait

    job_of = {client.submit(run_trials, *_task_arguments(jobs[j], batch), pure=False): j for j, batch in tasks}
    meanwhile()
    pending = set(job_of)
    lost_since = None
    try:
        while pending:
            try:
                done, pending = wait(pending, timeout=5, return_when="FIRST_COMPLETED")
            except Exception:  # noqa: BLE001 - TimeoutError, or a comm error while the scheduler is gone
                done = set()
            finished = [f for f in done if f.status == "finished"]
            for future in finished:
                for row in future.result():
                    yield job_of[future], row
            failed = [f for f in done if f.status == "error"]
            if failed:
                failed[0].result()  # the trial's own exception: a bug, not a fault of the cluster
            if client.status == "running" and (finished or not done):
                lost_since = None
                continue
            lost_since = lost_since or time.monotonic()
            if time.monotonic() - lost_since > _LOST_AFTER or (done and not finished and not failed):
                raise SchedulerError(f"lost the scheduler{' at ' + scheduler if scheduler else ''}; the finished "
                                     "trials are kept: run again with --resume (locally or on another cluster)")
    finally:
        for future in pending:
            with contextlib.suppress(Exception):
                future.cancel()
