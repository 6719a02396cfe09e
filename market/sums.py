"""Sums in numpy's own order, for compiled code whose results must equal numpy's to the bit
(a learner's joint features, an env's rewards)."""

from __future__ import annotations

import numpy as np
from numba import njit

_BLOCK = 128  # numpy's PW_BLOCKSIZE: up to this many, eight running sums; above, halves
_DEPTH = 64  # halving a length below 2**63 to 128 takes fewer levels than this


@njit(cache=True, nogil=True)
def numpy_sum(values, start, n):  # pragma: no cover - compiled
    """values[start:start + n] summed as numpy sums a contiguous float64 array (its pairwise
    summation, `loops_utils.h`): from zero below 8, eight running sums up to 128, halves above.

    numpy recurses on the halves; this walks the same tree with its own stack, since a
    recursive compiled function crashes the process when another module's cached function
    that calls it is loaded from numba's cache."""
    if n <= _BLOCK:
        return _block_sum(values, start, n)
    starts, lengths = np.empty(_DEPTH, dtype=np.int64), np.empty(_DEPTH, dtype=np.int64)
    visits = np.zeros(_DEPTH, dtype=np.int64)  # per frame: 0 fresh, 1 left done, 2 both done
    partial = np.empty(_DEPTH)  # the sums of the finished halves, innermost last
    starts[0], lengths[0] = start, n
    top, done = 0, 0
    while top >= 0:
        s, m = starts[top], lengths[top]
        if m <= _BLOCK:
            partial[done] = _block_sum(values, s, m)
            done += 1
            top -= 1
            continue
        half = m // 2
        half -= half % 8
        if visits[top] == 2:  # both halves summed: left + right, as numpy returns them
            done -= 1
            partial[done - 1] = partial[done - 1] + partial[done]
            top -= 1
            continue
        visits[top] += 1
        child_start, child_length = (s, half) if visits[top] == 1 else (s + half, m - half)
        top += 1
        starts[top], lengths[top], visits[top] = child_start, child_length, 0
    return partial[0]


@njit(cache=True, nogil=True)
def _block_sum(values, start, n):  # pragma: no cover - compiled
    """numpy's sum of at most 128 contiguous entries."""
    if n < 8:
        total = 0.0
        for i in range(start, start + n):
            total += values[i]
        return total
    r0, r1, r2, r3 = values[start], values[start + 1], values[start + 2], values[start + 3]
    r4, r5, r6, r7 = values[start + 4], values[start + 5], values[start + 6], values[start + 7]
    i = 8
    while i < n - n % 8:
        k = start + i
        r0, r1, r2, r3 = r0 + values[k], r1 + values[k + 1], r2 + values[k + 2], r3 + values[k + 3]
        r4, r5, r6, r7 = r4 + values[k + 4], r5 + values[k + 5], r6 + values[k + 6], r7 + values[k + 7]
        i += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        total += values[start + i]
        i += 1
    return total
