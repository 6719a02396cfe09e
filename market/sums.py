"""Sums in numpy's own order, for compiled code whose results must equal numpy's to the bit
(a learner's joint features, an env's rewards)."""

from __future__ import annotations

from numba import njit


@njit(cache=True, nogil=True)
def numpy_sum(values, start, n):  # pragma: no cover - compiled
    """values[start:start + n] summed as numpy sums a contiguous float64 array (its pairwise
    summation, `loops_utils.h`): from zero below 8, eight running sums up to 128, halves above."""
    if n < 8:
        total = 0.0
        for i in range(start, start + n):
            total += values[i]
        return total
    if n <= 128:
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
    half = n // 2
    half -= half % 8
    return numpy_sum(values, start, half) + numpy_sum(values, start + half, n - half)
