"""Trajectory knots of a motion, for ros2_control's joint_trajectory_controller (no ROS import).

A motion is anything with ``switch_times`` (s, increasing, the last one its end) and
``sample(t)`` returning position, velocity and acceleration at times t (s since its start):
a :class:`~lift_kinematics.kinematics.Journey` (positions relative to its start, so pass the
car's start position as ``position_offset``) or a planner's motion with absolute positions
(``position_offset`` 0).

Between two switch times the motion's position is a polynomial of degree <= 3 (the jerk is
constant), and joint_trajectory_controller's quintic spline through two points' position,
velocity and acceleration reproduces any polynomial of degree <= 5 exactly. So knots at the
start and at every switch time let the controller follow the closed form.

``time_from_start`` is whole nanoseconds: each knot time is its switch time rounded to the
nearest ns, and carries the motion's exact state at the (unrounded) switch time, so the
spline's ends are exact and only its time base is stretched by < 1 ns per segment (a position
error below v * 1 ns, 2.5e-9 m at 2.5 m/s). Switch times that round to the same ns (a
zero-length phase, e.g. t2 = t1 of a slow lift with a^2 > v*j) give one knot, the state at
the later one, so ``time_ns`` strictly increases as the controller requires.
"""

from typing import NamedTuple

import numpy as np

NS_PER_S = 1_000_000_000
# A motion must end at rest: |V| and |A| at its end at most this (m/s, m/s^2) are planner
# rounding, written as exact zeros; more is refused (the controller would reject the points).
END_AT_REST_TOLERANCE = 1e-9


class Knots(NamedTuple):
    """Trajectory points of one motion: arrays of the same length, in time order.

    :ivar time_ns: time_from_start of each point, whole ns (int64), strictly increasing,
        the first 0
    :ivar position: absolute position, m
    :ivar velocity: velocity, m/s (0 at the last point)
    :ivar acceleration: acceleration, m/s^2 (0 at the last point)
    """

    time_ns: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


def trajectory_knots(motion, position_offset=0.0):
    """Return the :class:`Knots` of ``motion``: its start and every switch time.

    :param motion: has ``switch_times`` (s) and ``sample(t)`` (``.position``, ``.velocity``,
        ``.acceleration``); its start is t = 0
    :param position_offset: added to every sampled position (m): the start position of a
        Journey, 0 for a motion that gives absolute positions
    :raises ValueError: if the motion does not end at rest (within END_AT_REST_TOLERANCE)
    """
    times = np.concatenate(([0.0], np.asarray(motion.switch_times, dtype=np.float64)))
    time_ns = np.rint(times * NS_PER_S).astype(np.int64)
    # Keep the last of each run of equal ns times (a zero-length phase), so the end stays;
    # but of the times that round to 0, the start itself.
    keep = np.append(time_ns[1:] > time_ns[:-1], True)
    keep[time_ns == 0] = False
    keep[0] = True
    times, time_ns = times[keep], time_ns[keep]
    state = motion.sample(times)
    position = np.asarray(state.position, dtype=np.float64) + position_offset
    velocity = np.array(state.velocity, dtype=np.float64)
    acceleration = np.array(state.acceleration, dtype=np.float64)
    if max(abs(velocity[-1]), abs(acceleration[-1])) > END_AT_REST_TOLERANCE:
        raise ValueError(f'the motion does not end at rest: velocity {velocity[-1]!r} m/s, '
                         f'acceleration {acceleration[-1]!r} m/s^2 at its end')
    velocity[-1] = acceleration[-1] = 0.0
    return Knots(time_ns, position, velocity, acceleration)
