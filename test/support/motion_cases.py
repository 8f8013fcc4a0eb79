"""States and limits the motion tests draw, and the quadrature that integrates a profile.

Seeded draws of moving states (interior, on a journey, on a motion, at the edge of what is
valid), random limits, an extreme finder by refined sampling, the shaft bound at which an
extreme is exactly SHAFT_SLACK_M inside (to the float), and 3-point Gauss-Legendre nodes and
weights on [0, 1].
"""

import math

from lift_kinematics import LiftLimits, MotionState, plan_journey, plan_move, plan_stop
from lift_kinematics.plan.floors import SHAFT_SLACK_M
import numpy as np


def edge_velocity(limits, a0, direction=1.0):
    """v0 with v0 + a0|a0|/(2j) = direction * v exactly as computed."""
    return direction * limits.max_velocity - a0 * abs(a0) / (2.0 * limits.max_jerk)


def random_limits(rng):
    """Limits spread over a^2 <= v*j and a^2 > v*j (slow lifts)."""
    return LiftLimits(rng.uniform(0.1, 10.0), rng.uniform(0.1, 2.5), rng.uniform(0.1, 4.0))


def interior_states(rng, limits, count):
    """Random states from which the limits can be kept (uniform in v0, a0)."""
    v, a, j = limits.max_velocity, limits.max_acceleration, limits.max_jerk
    states = []
    while len(states) < count:
        v0, a0 = rng.uniform(-v, v, 2 * count), rng.uniform(-a, a, 2 * count)
        keep = np.abs(v0 + a0 * np.abs(a0) / (2.0 * j)) < v
        positions = rng.uniform(-50.0, 50.0, 2 * count)
        states += [MotionState(*x) for x in zip(positions[keep].tolist(), v0[keep].tolist(),
                                                a0[keep].tolist())]
    return states[:count]


def running_states(motion, rng, count, start=0.0):
    """States of ``motion`` (mid-phase and at switch times), each with the time left."""
    times = rng.uniform(0.0, motion.duration, count)
    at_switch = rng.random(count) < 0.4
    times[at_switch] = rng.choice(motion.switch_times, np.count_nonzero(at_switch))
    s = motion.sample(times)
    return [(MotionState(start + p, v, a), motion.duration - t) for p, v, a, t in zip(
        s.position.tolist(), s.velocity.tolist(), s.acceleration.tolist(), times.tolist())]


def journey_states(rng, limits, count):
    """States of one running journey, each with the journey's target and the time left."""
    journey = plan_journey(rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-2.0, 2.3), limits)
    start = rng.uniform(-50.0, 50.0)
    return [(state, start + journey.distance, left)
            for state, left in running_states(journey, rng, count, start)]


def motion_states(rng, limits, count):
    """States of one running motion or stop, each with its end position and the time left."""
    (first,) = interior_states(rng, limits, 1)
    if rng.random() < 0.8:
        motion = plan_move(first, first.position + rng.uniform(-60.0, 60.0), limits)
    else:
        motion = plan_stop(first, limits)
    return [(state, motion.end_position, left)
            for state, left in running_states(motion, rng, count)]


def edge_states(rng, limits, count):
    """States on the edge of the limits: at +-v or +-a, or with v0 + a0|a0|/(2j) = +-v."""
    v, a, j = limits.max_velocity, limits.max_acceleration, limits.max_jerk
    states = []
    while len(states) < count:
        a0 = float(rng.choice([a, -a, 0.0, rng.uniform(-a, a)]))
        v0 = float(rng.choice([v, -v])) - a0 * abs(a0) / (2.0 * j)
        if abs(v0) <= v:
            states.append(MotionState(rng.uniform(-50.0, 50.0), v0, a0))
    return states


def refined_extremes(motion, count=2001, zooms=4):
    """Lowest and highest position of ``motion`` found without Motion.extent (m).

    Dense samples, then ``zooms`` times ``count`` samples between the neighbours of the
    sampled extreme: the extreme's instant to ~1e-20 of the duration, its position (where V
    is 0, or at an end) to rounding.
    """
    found = []
    for side in (-1.0, 1.0):
        lo, hi = 0.0, motion.duration
        for _ in range(zooms + 1):
            times = np.linspace(lo, hi, count)
            positions = side * motion.sample(times).position
            index = int(np.argmax(positions))
            lo, hi = times[max(index - 1, 0)], times[min(index + 1, count - 1)]
        found.append(side * float(positions[index]))
    return tuple(found)


# Gauss-Legendre 3-point rule on [0, 1]: exact for polynomials up to degree 5 and, having
# only interior nodes, blind to the one-sided values at phase boundaries.
GL_NODES = 0.5 + 0.5 * np.array([-math.sqrt(0.6), 0.0, math.sqrt(0.6)])


GL_WEIGHTS = np.array([5.0, 8.0, 5.0]) / 18.0


def threshold_bound(value, side):
    """Return b with b -+ SHAFT_SLACK_M == value as float64 rounds it (side -1: low, +1: high)."""
    bound = value - side * SHAFT_SLACK_M
    while bound + side * SHAFT_SLACK_M != value:
        bound = float(np.nextafter(bound, (value - (bound + side * SHAFT_SLACK_M)) * math.inf))
    return bound
