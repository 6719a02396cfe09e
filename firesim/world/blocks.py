"""A generated town's blocks filled with buildings in compiled code, drawing from the town's own
generator: the same numbers `Generator.uniform` would draw (its bit generator's `next_double`,
as `firesim.core.streams` calls it), so the same town, without a Python loop over the
rejection sampler's thousands of tries.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from firesim.core.streams import Streams, call_next_double

_CROWDED_ATTEMPTS = 20_000  # draws before a full block lets its buildings shrink below min_side
_SMALLEST_SIDE = 1.0  # metres
_PLACED, _CROWDED, _TOO_SMALL = 0, 1, 2  # how filling a block ended


def fill_block(x0: float, y0: float, side: float, count: int, rng: np.random.Generator, max_side: float,
               min_side: float, min_gap: float) -> tuple[np.ndarray, str | None]:
    """(count, 4) non-overlapping rectangles (x0, y0, x1, y1), at least min_gap apart, placed in
    a square block by rejection sampling: each try draws a size, then a place. With them, why
    the block could not be filled (None when it was; else the rectangles are those placed
    before it gave up), which the town raises as a `WorldError`."""
    stream = Streams((rng,))
    placed, status = _fill(stream.next_double[0], stream.states[0], float(x0), float(y0), float(side), int(count),
                           float(max_side), float(min_side), float(min_gap))
    if status == _CROWDED:
        return placed, f"cannot place {count} buildings in a block of {side:.0f} m"
    if status == _TOO_SMALL:
        return placed, f"a block of {side:.1f} m is narrower than its buildings (up to {max_side:g} m)"
    return placed, None


@njit(cache=True, nogil=True)
def _fill(next_double, state, x0, y0, side, count, max_side, min_side, gap):  # pragma: no cover - compiled
    """The rejection sampler: `rng.uniform(min_side, max_side, 2)` for the size, then
    `rng.uniform(x0, x0 + side - w)` and the same for y, each `low + (high - low) * u` as numpy
    computes it. A crowded block shrinks its largest side every 200 tries, and its smallest
    every 20,000 (down to a metre); returns the rectangles and how it ended (`_PLACED`, else
    `_CROWDED`, or `_TOO_SMALL` where a building drawn is wider than the block: numpy refuses
    a range below zero before drawing the place)."""
    placed = np.empty((count, 4))
    n, attempts = 0, 0
    while n < count:
        attempts += 1
        if attempts % 200 == 0:
            max_side = max(min_side, max_side * 0.8)
        if attempts % _CROWDED_ATTEMPTS == 0:
            min_side = max(min_side * 0.5, _SMALLEST_SIDE)
            if min_side == _SMALLEST_SIDE and attempts > 4 * _CROWDED_ATTEMPTS:
                return placed[:n], _CROWDED
        size_range = max_side - min_side
        w = min_side + size_range * call_next_double(next_double, state)
        h = min_side + size_range * call_next_double(next_double, state)
        x_range = (x0 + side - w) - x0
        if x_range < 0.0:
            return placed[:n], _TOO_SMALL
        x = x0 + x_range * call_next_double(next_double, state)
        y_range = (y0 + side - h) - y0
        if y_range < 0.0:
            return placed[:n], _TOO_SMALL
        y = y0 + y_range * call_next_double(next_double, state)
        x1, y1 = x + w, y + h
        apart = True
        for o in range(n):
            if not (x >= placed[o, 2] + gap or x1 <= placed[o, 0] - gap or y >= placed[o, 3] + gap
                    or y1 <= placed[o, 1] - gap):
                apart = False
                break
        if apart:
            placed[n, 0], placed[n, 1], placed[n, 2], placed[n, 3] = x, y, x1, y1
            n += 1
    return placed, _PLACED
