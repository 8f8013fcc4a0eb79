"""Random and adversarial arguments for the fuzz tests of the compiled entry points."""

import math

import numpy as np


def adversarial_argument(rng, sizes, extra=()):
    """Return an argument: an array of any size, dtype or order, read-only, or not an array.

    :param sizes: the lengths to draw from
    :param extra: more kinds, each a function ``(rng, size)`` returning an argument, drawn
        as often as each of the kinds here
    """
    size = int(rng.choice(sizes))
    kinds = [
        lambda: rng.normal(size=size).astype(rng.choice([np.float32, np.int64, np.complex128])),
        lambda: rng.normal(size=2 * size + 1)[::2],  # not contiguous
        lambda: None,
        lambda: [1.0] * size,
        lambda: np.full(size, rng.choice([math.nan, math.inf, -math.inf, 0.0, -0.0, 1e308])),
        lambda: _read_only(rng.normal(size=size)),
        lambda: bytes(8 * size),
        *(lambda maker=maker: maker(rng, size) for maker in extra),
        lambda: rng.normal(size=size),
    ]
    return kinds[int(rng.integers(0, len(kinds)))]()


def _read_only(array):
    """Return ``array`` made read-only."""
    array.flags.writeable = False
    return array
