"""`market.sums.numpy_sum` adds as numpy adds, to the bit."""

import numpy as np

from market.sums import numpy_sum


def test_sums_are_numpys_for_every_length_and_offset():
    rng = np.random.default_rng(0)
    for n in [*range(0, 300), 511, 1024, 2049]:
        start = int(rng.integers(0, 5))
        values = rng.random(start + n + 3) * 10.0 ** rng.integers(-8, 8, size=start + n + 3)
        assert numpy_sum(values, start, n) == np.add.reduce(values[start:start + n]), n
