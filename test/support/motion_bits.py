"""Results and Motions as int64 bit patterns, for the tests of compiled twins of the planner.

Two results are the same to the bit when their lists here are equal: every float by its bit
pattern (signed zeros and NaN payloads apart), the shapes of tuples and lists, bools, None.
"""

import math

import numpy as np

from lift_kinematics.plan import move


def steps(x, count):
    """Return ``x`` moved ``count`` floats up (negative: down), by np.nextafter."""
    for _ in range(abs(count)):
        x = float(np.nextafter(x, math.copysign(math.inf, count)))
    return x


def bits(value):
    """Return a result (floats, tuples and lists of them, bools, None) as int64 bit patterns.

    A float of a result from float arguments is a float; the fuzz's other arguments make
    numpy scalars and arrays of the reference, listed here by their values.
    """
    flat = []

    def walk(item):
        if isinstance(item, (tuple, list)):
            flat.append(len(item) + 0.5)  # the shape, as a float no result holds
            for part in item:
                walk(part)
        elif item is None:
            flat.append(-7.25)
        elif isinstance(item, bool):
            flat.append(float(item) + 0.125)
        elif isinstance(item, np.ndarray):  # the fuzz's 0-d arrays, as the reference makes
            flat.extend([len(item.shape) + 0.75, *item.ravel().tolist()])
        else:
            flat.append(float(item))
    walk(value)
    return np.array(flat, dtype=np.float64).view(np.int64).tolist()


def journey_bits(journey, limits):
    """Return a Motion's journey from rest (None, or plan_journey's) as bits.

    Its type, its strings (condition, case), whether it keeps ``limits`` (the Motion's), its
    other fields.
    """
    if journey is None:
        return None
    return (type(journey), [field for field in journey if type(field) is str],
            journey.limits is limits, bits([field for field in journey
                                            if type(field) is not str and field is not limits]))


def motion_bits(motion):
    """Return what a Motion holds (but its state and limits) as int64 bit patterns.

    Its end, duration, phases and boundaries; its condition; its journey from rest
    (:func:`journey_bits`).
    """
    _, end, _, condition, duration = motion._record
    assert type(motion) is move.Motion and condition is None or type(condition) is str
    boundaries = motion._boundaries  # from rest, the journey
    if not isinstance(boundaries, list):
        boundaries = boundaries.switch_times.tolist()
    return (bits([end, duration, motion._phases, boundaries]), condition,
            journey_bits(motion.journey, motion.limits))
