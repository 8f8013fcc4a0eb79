"""joint_trajectory_controller's spline sampling, re-written in numpy for the tests.

ros2_controllers (jazzy) ``joint_trajectory_controller/src/trajectory.cpp``,
``Trajectory::interpolate_between_points``: for two points that both carry position, velocity
and acceleration it fits the quintic with those six values at the segment's ends and
evaluates it at the time since the first point. Times are rclcpp times (whole ns); the
controller turns durations into seconds with ``rclcpp::Duration::seconds()`` (ns / 1e9).
A sample at or after the last point's time is the last point (the controller holds it).

Used by test_trajectory.py (against the library) and test_sim_loop.py (the published
JointTrajectory), so both check the same interpolation.
"""

import numpy as np


def quintic_coefficients(p0, v0, a0, p1, v1, a1, duration):
    """Return c0..c5 of p(t) = sum c_k t^k with the given ends over ``duration`` (s).

    The controller's formulae (arrays broadcast), with its powers of 1/T.
    """
    i_t = 1.0 / duration
    i_t2, i_t3 = i_t * i_t, i_t * i_t * i_t
    i_t4, i_t5 = i_t3 * i_t, i_t3 * i_t2
    c3 = ((-20.0 * p0 + 20.0 * p1) * 0.5 * i_t3 + (-12.0 * v0 - 8.0 * v1) * 0.5 * i_t2
          + (-3.0 * a0 + a1) * 0.5 * i_t)
    c4 = ((30.0 * p0 - 30.0 * p1) * 0.5 * i_t4 + (16.0 * v0 + 14.0 * v1) * 0.5 * i_t3
          + (3.0 * a0 - 2.0 * a1) * 0.5 * i_t2)
    c5 = ((-12.0 * p0 + 12.0 * p1) * 0.5 * i_t5 + (-6.0 * v0 - 6.0 * v1) * 0.5 * i_t4
          + (-a0 + a1) * 0.5 * i_t3)
    return p0, v0, 0.5 * a0, c3, c4, c5


def sample_points(time_ns, position, velocity, acceleration, t_ns):
    """Sample a trajectory of points (P, V, A at ``time_ns``) at ``t_ns`` as the controller does.

    :param time_ns: the points' time_from_start, whole ns, strictly increasing, from 0
    :param t_ns: sample times since the trajectory start, whole ns (array, >= 0)
    :return: position, velocity, acceleration arrays at ``t_ns``
    """
    time_ns = np.asarray(time_ns, dtype=np.int64)
    t_ns = np.asarray(t_ns, dtype=np.int64)
    position, velocity, acceleration = (np.asarray(x, dtype=np.float64)
                                        for x in (position, velocity, acceleration))
    if time_ns.size == 1:
        return tuple(np.full(t_ns.shape, x[0]) for x in (position, velocity, acceleration))
    segment = np.clip(np.searchsorted(time_ns, t_ns, side='right') - 1, 0, time_ns.size - 2)
    a, b = segment, segment + 1
    duration = (time_ns[b] - time_ns[a]) / 1e9
    t = (t_ns - time_ns[a]) / 1e9
    c = quintic_coefficients(position[a], velocity[a], acceleration[a],
                             position[b], velocity[b], acceleration[b], duration)
    # As the controller: sums of powers of t times the coefficients (not Horner's scheme).
    t2, t3 = t * t, t * t * t
    t4, t5 = t3 * t, t3 * t2
    p = c[0] + t * c[1] + t2 * c[2] + t3 * c[3] + t4 * c[4] + t5 * c[5]
    v = c[1] + t * 2.0 * c[2] + t2 * 3.0 * c[3] + t3 * 4.0 * c[4] + t4 * 5.0 * c[5]
    acc = 2.0 * c[2] + t * 6.0 * c[3] + t2 * 12.0 * c[4] + t3 * 20.0 * c[5]
    held = t_ns >= time_ns[-1]
    p[held], v[held], acc[held] = position[-1], velocity[-1], acceleration[-1]
    return p, v, acc
