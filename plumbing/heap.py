"""Freed memory kept in the process while trials run, where the environment asks glibc to give
it back at once.

A Dask worker's nanny starts it with MALLOC_TRIM_THRESHOLD_=65536 (distributed's
`nanny.pre-spawn-environ`, to return unmanaged memory to the system). Setting it also fixes
glibc's mmap threshold at 128 KiB (it otherwise grows to the sizes a process frees), so every
array over 128 KiB is a fresh mapping, its pages zeroed by the kernel when first touched. A
batch of futures makes and frees arrays of megabytes every tick: a planner's episodes ran 37%
slower (20.2-20.6 s against 14.7-15.0 s, the same three episodes). While a trial runs, both
thresholds are raised; afterwards the environment's trim threshold and glibc's default mmap
threshold are set again.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
import threading
from collections.abc import Iterator

KEPT = 256 * 2**20  # bytes of free heap glibc keeps while trials run
MAPPED_FROM = 32 * 2**20  # bytes from which an allocation is its own mapping while trials run (glibc's most)
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # glibc's mallopt parameters
_MMAP_DEFAULT = 128 * 2**10
_lock = threading.Lock()
_inside = 0  # trials running in this process under `heap_kept` (a worker may run several at once)


def _asked_threshold() -> int | None:
    """The environment's MALLOC_TRIM_THRESHOLD_, if it is set to a number below KEPT."""
    asked = os.environ.get("MALLOC_TRIM_THRESHOLD_", "").strip()
    return int(asked) if asked.isdigit() and int(asked) < KEPT else None


def _mallopt(trim: int, mapped_from: int) -> None:
    with contextlib.suppress(OSError, AttributeError):
        libc = ctypes.CDLL("libc.so.6")
        libc.mallopt(_M_TRIM_THRESHOLD, ctypes.c_int(trim))
        libc.mallopt(_M_MMAP_THRESHOLD, ctypes.c_int(mapped_from))


@contextlib.contextmanager
def heap_kept() -> Iterator[None]:
    """Inside: glibc keeps up to KEPT bytes of freed heap and maps only allocations from
    MAPPED_FROM bytes on their own (on Linux, where the environment set a lower trim threshold;
    elsewhere nothing changes). The last trial to leave sets the thresholds back."""
    global _inside
    asked = _asked_threshold() if sys.platform.startswith("linux") else None
    if asked is None:
        yield
        return
    with _lock:
        if _inside == 0:
            _mallopt(KEPT, MAPPED_FROM)
        _inside += 1
    try:
        yield
    finally:
        with _lock:
            _inside -= 1
            if _inside == 0:
                _mallopt(asked, _MMAP_DEFAULT)
