"""Signals with known ride-quality answers: a closed-form journey sampled, four-jerk profiles.

Built here from the library's closed form (``plan_journey``) or by integrating a piecewise
jerk directly, never from lift_kinematics.ride.
"""

import math

import numpy as np
from scipy.integrate import quad

G = 9.81
REST_S = 3.0  # s at rest before and after the motion
# The motion channel's smoothing of a jerk-limited acceleration: after a ramp of slope j ends
# at a plateau, a filter with step response s(t) overshoots by j * the integral from t* to
# infinity of (s(t) - 1) dt, t* its step response's first crossing of 1; for the two-pole
# Butterworth at 10 Hz (w = 2 pi 10, sigma = w_d = w / sqrt(2): s = 1 - exp(-sigma t)
# (cos w_d t + sin w_d t)) evaluated with scipy.integrate.quad. In s: times j, in m/s^2.
_SIGMA = 2 * math.pi * 10.0 / math.sqrt(2)
OVERSHOOT = quad(lambda t: math.exp(-_SIGMA * t) * -(math.cos(_SIGMA * t) + math.sin(_SIGMA * t)),
                 3 * math.pi / 4 / _SIGMA, math.inf)[0]


def journey_signal(journey, rate=1000.0, rest_s=REST_S):
    """Return (t s, (n, 3) specific force m/s^2, position m, start s) of ``journey`` at rest.

    The accelerometer of a car that rests ``rest_s``, makes the journey from 0 m, rests again.
    """
    t = np.arange(0.0, rest_s + journey.duration + rest_s, 1.0 / rate)
    moving = (t >= rest_s) & (t <= rest_s + journey.duration)
    sample = journey.sample(np.clip(t - rest_s, 0.0, journey.duration))
    force = np.zeros((t.size, 3))
    force[:, 2] = np.where(moving, sample.acceleration, 0.0) + G
    return t, force, sample.position, rest_s


def four_jerk_signal(jerks, a, v, rate=1000.0, rest_s=REST_S):
    """Return (t, (n, 3) specific force, position, start, duration) of a four-jerk run up.

    Phases: jerk j1 up to a, constant a, -j2 down to 0 at speed v, cruise 2 s, -j3 down to
    -a, constant -a, +j4 back to 0 at rest; the constant-a phases last 1 s each, so the speed
    reached is v = a (a/j1 + a/j2) / 2 + a (the caller's v is checked against it).
    """
    j1, j2, j3, j4 = jerks
    assert abs(1 / j1 + 1 / j2 - 1 / j3 - 1 / j4) < 1e-12, 'the slow-down must end at rest'
    phases = [(j1, a / j1), (0.0, 1.0), (-j2, a / j2), (0.0, 2.0), (-j3, a / j3),
              (0.0, 1.0), (j4, a / j4)]
    reached = a * (a / j1 + a / j2) / 2 + a * 1.0
    assert abs(reached - v) < 1e-12, (reached, v)
    edges = np.concatenate(([0.0], np.cumsum([d for _, d in phases])))
    duration = edges[-1]
    t = np.arange(0.0, rest_s + duration + rest_s, 1.0 / rate)
    tau = np.clip(t - rest_s, 0.0, duration)
    acc = np.zeros_like(t)
    base = 0.0
    for (j, d), t0 in zip(phases, edges[:-1]):
        inside = (tau >= t0) & (tau < t0 + d)
        acc[inside] = base + j * (tau[inside] - t0)
        base += j * d
    force = np.zeros((t.size, 3))
    force[:, 2] = acc + G
    return t, force, None, rest_s, duration


def journeys_signal(journeys, rests, rate=1000.0):
    """Return (t s, (n, 3) specific force m/s^2, starts s) of ``journeys`` one after another.

    ``rests`` (s) come before each journey and after the last (one more than the journeys):
    a rest of a sample or two is a car that leaves again the instant it stopped.
    """
    assert len(rests) == len(journeys) + 1
    edges = np.concatenate(([0.0], np.cumsum([r + j.duration for r, j in zip(
        rests, journeys)]) + 0.0))
    starts = [edge + rest for edge, rest in zip(edges[:-1], rests)]
    t = np.arange(0.0, edges[-1] + rests[-1], 1.0 / rate)
    force = np.zeros((t.size, 3))
    force[:, 2] = G
    for journey, start in zip(journeys, starts):
        moving = (t >= start) & (t <= start + journey.duration)
        force[moving, 2] += journey.sample(t[moving] - start).acceleration
    return t, force, starts
