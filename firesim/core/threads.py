"""One thread pool per process for compiled kernels that release the GIL (rollouts, navigation
fields): independent pieces of work spread over the cores, each computed exactly as alone.

`run_all`, which every tick of a batch calls, hands its jobs to a crew of threads kept for it
through two locks each (`_Crew`), where the pool's futures, queue and condition variables
had cost the vector env of 64 about 50 µs of its ~830 µs step; the pool serves everything else
(and `run_all` whenever the crew is busy: a call from another thread, or from one of its jobs).
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

THREADS = max(1, min(4, os.cpu_count() or 1))  # the calling thread and THREADS - 1 of the pool
_POOL: ThreadPoolExecutor | None = None


def _pool() -> ThreadPoolExecutor:
    global _POOL
    if _POOL is None:
        _POOL = ThreadPoolExecutor(max_workers=max(1, THREADS - 1), thread_name_prefix="kernels")
    return _POOL


class _Helper:
    """A thread that runs one job at a time, handed over and given back through two locks."""

    def __init__(self) -> None:
        self._go, self._done = threading.Lock(), threading.Lock()
        self._go.acquire()
        self._done.acquire()
        self._job: tuple | None = None
        self._outcome: tuple[Any, BaseException | None] = (None, None)
        threading.Thread(target=self._serve, name="kernels-crew", daemon=True).start()

    def _serve(self) -> None:
        while True:
            self._go.acquire()
            work, job = self._job
            try:
                self._outcome = (work(*job), None)
            except BaseException as error:  # noqa: BLE001 - given back to the caller, raised there
                self._outcome = (None, error)
            self._job = None
            self._done.release()

    def hand(self, work: Callable[..., Any], job: tuple) -> None:
        self._job = (work, job)
        self._go.release()

    def collect(self) -> tuple[Any, BaseException | None]:
        self._done.acquire()
        return self._outcome


class _Crew:
    """THREADS - 1 helpers and the lock that says whether a call is using them."""

    def __init__(self, size: int) -> None:
        self.busy = threading.Lock()
        self.helpers = [_Helper() for _ in range(size)]
        self.abandoned = False  # a call ended while a helper may still be at work

    def run(self, work: Callable[..., Any], jobs: Sequence[tuple]) -> list:
        handed = self.helpers[: len(jobs) - 1]
        for helper, job in zip(handed, jobs[1:], strict=True):
            helper.hand(work, job)
        try:
            first = work(*jobs[0])
            outcomes = [helper.collect() for helper in handed]
        except BaseException:  # the caller's job failed, or an interrupt came while waiting
            self.abandoned = True
            raise
        for _, error in outcomes:
            if error is not None:
                raise error
        return [first] + [result for result, _ in outcomes]


_CREW: _Crew | None = None
_MAKING = threading.Lock()  # two threads asking at once get one crew


def _crew() -> _Crew:
    global _CREW
    with _MAKING:
        if _CREW is None:
            _CREW = _Crew(THREADS - 1)
        return _CREW


def _forget_pool() -> None:
    """A forked worker process has the pool and the crew but not their threads: it makes its own."""
    global _POOL, _CREW, _MAKING
    _POOL = _CREW = None
    _MAKING = threading.Lock()


os.register_at_fork(after_in_child=_forget_pool)


class Started:
    """Jobs handed to the pool while the calling thread does other work; `join` then runs on
    the calling thread, from the last, every job no pool thread has begun, and waits for the
    rest: the two ends of the list meet wherever the work happens to balance."""

    def __init__(self, work: Callable[..., Any], jobs: Sequence[tuple]) -> None:
        self._work, self._jobs = work, list(jobs)
        self._futures = [_pool().submit(work, *job) for job in self._jobs]

    def join(self) -> list:
        results: list = [None] * len(self._jobs)
        mine = [False] * len(self._jobs)
        for k in range(len(self._jobs) - 1, -1, -1):
            if self._futures[k].cancel():  # not begun: ours
                results[k], mine[k] = self._work(*self._jobs[k]), True
        for k, future in enumerate(self._futures):
            if not mine[k]:
                results[k] = future.result()
        return results


def run_all(work: Callable[..., Any], jobs: Sequence[tuple]) -> list:
    """work(*job) for every job, in order: the first on the calling thread, the others on the
    crew's threads (the pool's while the crew is busy, or for more jobs than it has threads)."""
    if len(jobs) <= 1:  # (one job: no frame of a comprehension around it, a tick of one episode pays for it)
        return [work(*jobs[0])] if jobs else []
    global _CREW
    crew = _crew()
    if len(jobs) - 1 <= len(crew.helpers) and crew.busy.acquire(blocking=False):
        try:
            return crew.run(work, jobs)
        finally:
            if crew.abandoned:  # its threads finish their jobs and wait, idle; the next call makes another crew
                _CREW = None
            crew.busy.release()
    others = [_pool().submit(work, *job) for job in jobs[1:]]
    first = work(*jobs[0])
    return [first] + [future.result() for future in others]
