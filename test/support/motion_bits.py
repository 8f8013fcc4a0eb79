"""Results and Motions as int64 bit patterns, for the tests of compiled twins of the planner.

Two results are the same to the bit when their lists here are equal: every float by its bit
pattern (signed zeros and NaN payloads apart), the shapes of tuples and lists, bools, None.
"""

import math

import numpy as np

from lift_kinematics import LiftLimits, MotionState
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


def motion_bits(motion, answers=True):
    """Return all a Motion holds and answers as int64 bit patterns (its condition a string).

    What it holds: its state, end, duration, phases (the compiled path's unpacked) and
    journey (from rest: :func:`journey_bits`). With ``answers``, what it
    answers too: switch times, extent, repr, ``sample`` at every phase boundary and a float
    step either side, midway between them, before and after the motion, ``stream_values``
    there and ``state_at`` midway through the first phase.
    """
    assert type(motion) is move.Motion
    condition = motion.condition
    assert condition is None or type(condition) is str
    assert type(motion.state) is MotionState and type(motion.limits) is LiftLimits
    held = (condition, journey_bits(motion.journey, motion.limits))
    values = [*motion.state, motion.end_position, motion.duration, motion._phase_list()]
    if answers:
        switch_times = motion.switch_times.tolist()
        starts = [0.0] + switch_times[:-1]
        times = [-1.0, -0.0, motion.duration + 1.0] + [
            0.5 * (start + end) for start, end in zip(starts, switch_times)]
        times += [steps(t, n) for t in switch_times for n in (-1, 0, 1)]
        times = np.array([t for t in times if math.isfinite(t)])
        values += [switch_times, motion.extent, motion.sample(times), motion.stream_values(times),
                   motion.state_at(0.5 * switch_times[0] if switch_times else 0.0)]
        held += (repr(motion),)
    return bits(values), held
