"""Trajectory knots (lift_kinematics.plan.knots) through joint_trajectory_controller's quintic.

The controller's spline (jtc_quintic.py) through the knots must reproduce the library's
closed form at >= 10,000 instants per motion, to 1e-8 m, for journeys of every condition,
both directions and the slow-lift regime (a^2 > v*j); the knots themselves are the exact
switch-time states on whole-ns times that strictly increase. The library's own spline
(``interpolate``, which check-bag uses) must agree with the test's controller spline. No ROS.
"""

import math

from support.jtc_quintic import quintic_coefficients, sample_points
from lift_kinematics import LiftLimits, plan_journey
from lift_kinematics.plan.knots import interpolate, Knots, NS_PER_S, trajectory_knots
import numpy as np
import pytest
from support.nodes import report

PAPER = LiftLimits(2.5, 1.0, 2.0)  # v, a, j of Peters' section 3.3
SLOW = LiftLimits(0.5, 1.0, 1.0)  # a^2 > v*j: A has t2 = t1 and t6 = t5
POSITION_ATOL = 1e-8  # m, the bound
# Velocity and acceleration follow from the same exact ends; their bounds are looser only by
# the < 1 ns stretch of each segment's time base divided into it.
VELOCITY_ATOL = 1e-7  # m/s
ACCELERATION_ATOL = 1e-6  # m/s^2
INSTANTS = 10_000

# (name, distance m, limits, start position m, condition, knots: start + distinct switch times)
CASES = [
    ('A-paper', 8.0, PAPER, 0.0, 'A', 8),
    ('B', 3.0, PAPER, 0.0, 'B', 7),
    ('C', 0.4, PAPER, 0.0, 'C', 5),
    ('A-down', -8.0, PAPER, 8.0, 'A', 8),
    ('B-down', -3.0, PAPER, 12.5, 'B', 7),
    ('C-down', -0.4, PAPER, -2.0, 'C', 5),
    ('slow-A', 5.0, SLOW, 0.0, 'A', 6),
    ('slow-A-down', -5.0, SLOW, 30.0, 'A', 6),
    ('slow-C', 0.3, SLOW, 0.0, 'C', 5),
    ('A-long', 200.0, PAPER, 0.0, 'A', 8),
]


def instants_ns(knots):
    """Return >= INSTANTS sample times (ns): a uniform grid, every knot and +-1 ns of it."""
    end = int(knots.time_ns[-1])
    grid = np.rint(np.linspace(0, end, INSTANTS)).astype(np.int64)
    around = (knots.time_ns[:, None] + np.array([-1, 0, 1])).ravel()
    extra = np.array([end + 1, end + NS_PER_S])  # after the end the controller holds it
    return np.unique(np.concatenate((grid, np.clip(around, 0, None), extra)))


def interpolation_errors(knots, journey, start_position):
    """Return the max |error| of P, V, A of the controller's spline against the closed form."""
    t_ns = instants_ns(knots)
    assert t_ns.size >= INSTANTS
    p, v, a = sample_points(*knots, t_ns)
    exact = journey.sample(t_ns * 1e-9)
    return (np.max(np.abs(p - (start_position + exact.position))),
            np.max(np.abs(v - exact.velocity)), np.max(np.abs(a - exact.acceleration)))


@pytest.mark.parametrize('name, distance, limits, start, condition, count', CASES,
                         ids=[case[0] for case in CASES])
def test_knots_are_exact_switch_states(name, distance, limits, start, condition, count):
    """Start and each distinct switch time; states exact; ns times strictly increasing."""
    journey = plan_journey(distance, limits)
    assert journey.condition == condition
    knots = trajectory_knots(journey, start)
    assert isinstance(knots, Knots) and knots.time_ns.dtype == np.int64
    assert len(knots.time_ns) == count
    assert knots.time_ns[0] == 0
    assert np.all(np.diff(knots.time_ns) > 0)
    assert knots.time_ns[-1] == round(journey.duration * 1e9)
    switch = np.unique(np.concatenate(([0.0], journey.switch_times)))
    assert switch.size == count  # here every kept knot is one distinct switch time
    np.testing.assert_array_equal(knots.time_ns, np.rint(switch * 1e9).astype(np.int64))
    exact = journey.sample(switch)
    np.testing.assert_array_equal(knots.position, start + exact.position)
    np.testing.assert_array_equal(knots.velocity, exact.velocity)
    np.testing.assert_array_equal(knots.acceleration, exact.acceleration)
    assert (knots.position[-1], knots.velocity[-1], knots.acceleration[-1]) == \
        (start + distance, 0.0, 0.0)
    assert (knots.position[0], knots.velocity[0], knots.acceleration[0]) == (start, 0.0, 0.0)


@pytest.mark.parametrize('name, distance, limits, start, condition, count', CASES,
                         ids=[case[0] for case in CASES])
def test_controller_spline_reproduces_closed_form(capsys, name, distance, limits, start,
                                                  condition, count):
    """The controller's quintic through the knots is the closed form, to 1e-8 m."""
    journey = plan_journey(distance, limits)
    errors = interpolation_errors(trajectory_knots(journey, start), journey, start)
    report(capsys, f'quintic vs closed form, {name} ({journey.duration:.4g} s): max error '
                   f'P {errors[0]:.2e} m, V {errors[1]:.2e} m/s, A {errors[2]:.2e} m/s^2')
    assert errors[0] <= POSITION_ATOL
    assert errors[1] <= VELOCITY_ATOL
    assert errors[2] <= ACCELERATION_ATOL


def test_sub_nanosecond_phase_is_dropped():
    """A B journey just above the B/C boundary: T2 < 0.5 ns, t2 rounds onto t1 and goes."""
    threshold = PAPER.full_acceleration_distance
    journey = plan_journey(threshold * (1 + 1e-12), PAPER)
    assert journey.condition == 'B' and 0.0 < journey.constant_acceleration_time < 0.5e-9
    knots = trajectory_knots(journey)
    assert len(knots.time_ns) == 5  # t1 = t2 and t4 = t5 in ns: 7 - 2
    assert np.all(np.diff(knots.time_ns) > 0)
    assert max(interpolation_errors(knots, journey, 0.0)[:1]) <= POSITION_ATOL


def test_random_journeys_through_the_spline():
    """100 seeded random journeys over every condition and both regimes: within 1e-8 m."""
    rng = np.random.default_rng(20261216)
    worst = 0.0
    for _ in range(100):
        limits = LiftLimits(*rng.uniform([0.3, 0.3, 0.3], [10.0, 3.0, 5.0]))
        distance = float(rng.choice([-1, 1]) * 10 ** rng.uniform(-2, 2.3))
        journey = plan_journey(distance, limits)
        start = float(rng.uniform(-50, 50))
        knots = trajectory_knots(journey, start)
        assert np.all(np.diff(knots.time_ns) > 0)
        t_ns = np.rint(np.linspace(0, knots.time_ns[-1], 1000)).astype(np.int64)
        p, _, _ = sample_points(*knots, t_ns)
        worst = max(worst, np.max(np.abs(p - start - journey.sample(t_ns * 1e-9).position)))
    assert worst <= POSITION_ATOL


def test_zero_distance_is_one_point_at_rest():
    """A journey of d = 0: every switch time is 0, so one knot: the start, at rest."""
    knots = trajectory_knots(plan_journey(0.0, PAPER), 4.5)
    assert [x.tolist() for x in knots] == [[0], [4.5], [0.0], [0.0]]


class _Ramp:
    """A 'motion' that ends moving: v = 1 m/s throughout 1 s."""

    switch_times = np.array([1.0])

    @staticmethod
    def sample(t):
        from types import SimpleNamespace
        t = np.asarray(t)
        return SimpleNamespace(position=t.copy(), velocity=np.ones_like(t),
                               acceleration=np.zeros_like(t))


def test_motion_not_ending_at_rest_is_refused():
    with pytest.raises(ValueError, match='does not end at rest'):
        trajectory_knots(_Ramp())


def test_spline_helper_matches_its_ends_and_reproduces_a_quintic():
    """The test's own spline: end values exact; a degree-5 polynomial comes back unchanged."""
    coefficients = np.array([0.3, -1.2, 0.7, 0.25, -0.11, 0.031])
    duration = 2.7

    def poly(t, order):
        c = np.polynomial.polynomial.polyder(coefficients, order) if order else coefficients
        return np.polynomial.polynomial.polyval(t, c)
    ends = [poly(t, k) for t in (0.0, duration) for k in range(3)]
    got = quintic_coefficients(*ends, duration)
    np.testing.assert_allclose(got, coefficients, rtol=0, atol=1e-13)
    t_ns = np.arange(0, int(duration * 1e9) + 1, 10_000_000)
    p, v, a = sample_points([0, int(duration * 1e9)], ends[0::3], ends[1::3], ends[2::3], t_ns)
    t = t_ns / 1e9
    for got_k, k in ((p, 0), (v, 1), (a, 2)):
        np.testing.assert_allclose(got_k, poly(t, k), rtol=0, atol=1e-12)
    assert math.isclose(p[-1], ends[3])


def test_library_spline_equals_the_controllers():
    """The library's spline (Horner, normalised time) against the controller's; its holds.

    Seeded random journeys of every condition: positions agree to 1e-12 m, velocities to
    1e-9 m/s; before the first knot and from the last one on it is that knot, exactly.
    """
    rng = np.random.default_rng(20261217)
    worst_p = worst_v = 0.0
    for _ in range(100):
        limits = LiftLimits(*rng.uniform([0.3, 0.3, 0.3], [10.0, 3.0, 5.0]))
        journey = plan_journey(float(rng.choice([-1, 1]) * 10 ** rng.uniform(-2, 2.3)), limits)
        knots = trajectory_knots(journey, float(rng.uniform(-50, 50)))
        t_ns = instants_ns(knots)
        ours = interpolate(knots, t_ns)
        theirs = sample_points(*knots, t_ns)
        worst_p = max(worst_p, np.max(np.abs(ours[0] - theirs[0])))
        worst_v = max(worst_v, np.max(np.abs(ours[1] - theirs[1])))
        end = knots.time_ns[-1]
        for sampled, values in zip(interpolate(knots, [end, end + NS_PER_S]), knots[1:]):
            assert sampled.tolist() == [values[-1]] * 2
        for sampled, values in zip(interpolate(knots, [-1, 0]), knots[1:]):
            assert sampled.tolist() == [values[0]] * 2
    assert worst_p <= 1e-12 and worst_v <= 1e-9, (worst_p, worst_v)
    one = Knots(np.array([0]), np.array([4.5]), np.array([0.0]), np.array([0.0]))
    assert [x.tolist() for x in interpolate(one, [0, 5])] == [
        [4.5, 4.5], [0.0, 0.0], [0.0, 0.0]]
