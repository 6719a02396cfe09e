"""One thread pool per process for compiled kernels that release the GIL (rollouts, navigation
fields): independent pieces of work spread over the cores, each computed exactly as alone."""

from __future__ import annotations

import os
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


def _forget_pool() -> None:
    """A forked worker process has the pool but not its threads: it makes its own."""
    global _POOL
    _POOL = None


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
    """work(*job) for every job, in order: the first on the calling thread, the others on the pool's."""
    if len(jobs) <= 1:  # (one job: no frame of a comprehension around it, a tick of one episode pays for it)
        return [work(*jobs[0])] if jobs else []
    others = [_pool().submit(work, *job) for job in jobs[1:]]
    first = work(*jobs[0])
    return [first] + [future.result() for future in others]
