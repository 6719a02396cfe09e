"""One thread pool per process for compiled kernels that release the GIL (rollouts, navigation
fields): independent pieces of work spread over the cores, each computed exactly as alone."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

THREADS = max(1, min(4, os.cpu_count() or 1))
_POOL: ThreadPoolExecutor | None = None


def _pool() -> ThreadPoolExecutor:
    global _POOL
    if _POOL is None:
        _POOL = ThreadPoolExecutor(max_workers=THREADS, thread_name_prefix="kernels")
    return _POOL


def _forget_pool() -> None:
    """A forked worker process has the pool but not its threads: it makes its own."""
    global _POOL
    _POOL = None


os.register_at_fork(after_in_child=_forget_pool)


def run_all(work: Callable[..., Any], jobs: Sequence[tuple]) -> list:
    """work(*job) for every job, on the pool's threads when there is more than one job."""
    if len(jobs) <= 1:
        return [work(*job) for job in jobs]
    return list(_pool().map(lambda job: work(*job), jobs))
