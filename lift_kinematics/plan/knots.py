"""Trajectory knots of a motion, for ros2_control's joint_trajectory_controller (no ROS import).

A motion is a :class:`~lift_kinematics.plan.motion.Trajectory`: ``switch_times`` (s,
increasing, the last one its end) and ``sample(t)`` returning position, velocity and
acceleration at times t (s since its start): a :class:`~lift_kinematics.plan.journey.Journey`
(positions relative to its start, so pass the car's start position as ``position_offset``) or
a motion with absolute positions (``position_offset`` 0).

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

:func:`interpolate` samples the controller's quintic spline through knots (check-bag compares
a recorded ~/joint_trajectory's spline with the set-points of its motion).
"""

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from lift_kinematics.plan.motion import Trajectory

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


def trajectory_knots(motion: Trajectory, position_offset: float = 0.0) -> Knots:
    """Return the :class:`Knots` of ``motion``: its start and every switch time.

    :param motion: its start is t = 0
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


def interpolate(knots: Knots, t_ns: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sample the quintic spline through ``knots`` at ``t_ns``, as joint_trajectory_controller.

    Between two knots the spline is the polynomial of degree <= 5 with both knots' position,
    velocity and acceleration at its ends (the controller's ``splines`` interpolation of points
    that carry all three); from the last knot on it is the last knot (the controller holds
    it), before the first the first, exactly. Written in the segment's normalised time
    tau = (t - t_k) / (t_k+1 - t_k) with the quintic Hermite residuals, evaluated by Horner's
    scheme: a formulation of its own, not the controller's power sums (test/support/jtc_quintic.py
    keeps those, as the tests' independent reference).

    :param knots: :class:`Knots` (or any with ``time_ns`` strictly increasing, whole ns, and
        ``position``, ``velocity``, ``acceleration`` of the same length >= 1)
    :param t_ns: time(s) since the trajectory's start, whole ns (int or int array)
    :return: position (m), velocity (m/s), acceleration (m/s^2) at ``t_ns``, float64 arrays
        of its shape
    """
    time_ns = np.asarray(knots.time_ns, dtype=np.int64)
    t_ns = np.asarray(t_ns, dtype=np.int64)
    p, v, a = (np.asarray(x, dtype=np.float64)
               for x in (knots.position, knots.velocity, knots.acceleration))
    if time_ns.size == 1:
        held = [np.full(t_ns.shape, x[0]) for x in (p, v, a)]
        return held[0], held[1], held[2]
    k = np.clip(np.searchsorted(time_ns, t_ns, side='right') - 1, 0, time_ns.size - 2)
    span_ns = time_ns[k + 1] - time_ns[k]
    T = span_ns / NS_PER_S  # segment length, s
    tau = (t_ns - time_ns[k]) / span_ns
    p0, v0, a0, p1, v1, a1 = p[k], v[k], a[k], p[k + 1], v[k + 1], a[k + 1]
    # What the quadratic from the first end misses at the second, in position units.
    d_p = p1 - p0 - T * (v0 + 0.5 * a0 * T)
    d_v = T * (v1 - v0 - a0 * T)
    d_a = T * T * (a1 - a0)
    c3 = 10.0 * d_p - 4.0 * d_v + 0.5 * d_a
    c4 = -15.0 * d_p + 7.0 * d_v - d_a
    c5 = 6.0 * d_p - 3.0 * d_v + 0.5 * d_a
    b1, b2 = T * v0, 0.5 * a0 * T * T
    position = p0 + tau * (b1 + tau * (b2 + tau * (c3 + tau * (c4 + tau * c5))))
    velocity = (b1 + tau * (2.0 * b2 + tau * (3.0 * c3 + tau * (4.0 * c4 + tau * 5.0 * c5)))) / T
    acceleration = (2.0 * b2 + tau * (6.0 * c3 + tau * (12.0 * c4 + tau * 20.0 * c5))) / (T * T)
    # Outside the knots: the end knot itself, exactly.
    end = np.where(t_ns <= time_ns[0], 0, np.where(t_ns >= time_ns[-1], -1, -2))
    held = end != -2
    for sampled, knot in ((position, p), (velocity, v), (acceleration, a)):
        sampled[held] = knot[end[held]]
    return position, velocity, acceleration
