"""Four jerks and a deceleration limit, rest to rest (issue 24): against an independent reference.

The reference (support/four_jerk_reference.py) integrates the template from its jerks and
finds the peak speed by bisection on distance; it shares nothing with the library's cases,
thresholds or closed forms. Over 2000 seeded random limit sets (slow and fast lifts, equal
and unequal jerks, b apart from a or not) and more than 100,000 distances, each threshold
exactly and one float step either side among them: durations, journey_time and phase
lengths to 1e-12 relative, samples (every tenth journey) to 1e-10 in SI units, the end state
exactly (d, 0, 0), no limit exceeded. bench/bench_four_jerks.py runs the same, larger.
"""

import math

from lift_kinematics import flight_time_table, journey_time, LiftLimits, plan_journey
from lift_kinematics.plan.four_jerks import (CASE_BOTH_FLAT, CASE_BOTH_RAMPS, CASE_FULL_SPEED,
                                             CASE_MIXED)
import numpy as np
import pytest

from support.four_jerk_reference import (compare, distance_at, four_jerk_limits, library_cases,
                                         random_limit_sets, thresholds)
from support.motion_cases import GL_NODES, GL_WEIGHTS

EPS = np.finfo(float).eps
DURATION_RTOL = 1e-12
SAMPLE_ATOL = 1e-10  # m, m/s, m/s^2
ROUNDING = 8.0 * EPS  # a sample's excess over a limit, relative (as test_thresholds)
FIELDS = ('jerk_start', 'jerk_end_accel', 'jerk_start_decel', 'jerk_stop', 'max_deceleration')
# A drive tuned as the note's Gefran ADL300 defaults: a gentle start jerk.
GEFRAN = LiftLimits(1.6, 0.6, 1.4, jerk_start=0.5, jerk_end_accel=1.4, jerk_start_decel=1.4,
                    jerk_stop=0.8, max_deceleration=0.5)


def test_against_the_reference_over_100000_cases():
    """Durations, phases, samples, limits and the end state of >= 100,000 cases."""
    cases = library_cases(seed=2024, limit_sets=2000, random_distances=42,
                          samples_per_journey=4, sample_every=10)
    errors = compare(cases)
    assert errors.cases >= 100_000
    assert np.count_nonzero(cases.at_threshold) >= 10_000
    assert errors.duration <= DURATION_RTOL
    assert errors.journey_time <= DURATION_RTOL
    assert errors.phases <= DURATION_RTOL
    assert errors.jerk_mismatches == 0
    assert max(errors.acceleration, errors.velocity, errors.position) <= SAMPLE_ATOL
    assert errors.peak_excess <= 0.0  # four jerks: the peaks never pass a limit
    assert errors.one_jerk_peak_excess <= ROUNDING
    assert errors.sample_excess <= ROUNDING
    assert errors.end_state == 0.0


@pytest.mark.parametrize('seed', range(40))
def test_each_threshold_and_a_float_step_either_side(seed):
    """The case changes exactly at each threshold, which the reference's integration matches."""
    rng = np.random.default_rng(seed)
    row = random_limit_sets(rng, 1)[0]
    row[3:] = rng.permutation(row[3:])
    limits = four_jerk_limits(row)
    if limits.one_jerk:
        return
    template = limits._template
    v, a, b, j1, j2, j3, j4 = row
    # The thresholds as the reference integrates them, at w = l^2 (1/ja + 1/jb)/2 capped at v.
    w = sorted([min(a * a * (0.5 / j1 + 0.5 / j2), v), min(b * b * (0.5 / j4 + 0.5 / j3), v)])
    expected = distance_at(np.array([w[0], w[1], v]), tuple(np.full(3, x) for x in row))
    np.testing.assert_allclose(thresholds(limits), expected, rtol=1e-13)
    above = {template.both_ramps_below: CASE_MIXED, template.both_flat_from: CASE_BOTH_FLAT,
             template.full_speed_distance: CASE_FULL_SPEED}
    cases = [CASE_BOTH_RAMPS, CASE_MIXED, CASE_BOTH_FLAT, CASE_FULL_SPEED]
    for value in thresholds(limits):
        below = math.nextafter(value, -math.inf)
        for d, case_at_least in ((below, None), (value, above[value]),
                                 (math.nextafter(value, math.inf), above[value])):
            journey = plan_journey(d, limits)
            if case_at_least is not None:
                assert cases.index(journey.case) >= cases.index(case_at_least)
            else:
                assert cases.index(journey.case) < cases.index(above[value])
            t1, t2, t3, t4, t5, t6, t7 = journey.phase_times
            assert min(journey.phase_times) >= 0.0
            assert (t4 > 0.0) <= (journey.case == CASE_FULL_SPEED)
            assert journey.peak_velocity <= v and journey.peak_acceleration <= a
            assert journey.peak_deceleration <= b
            if journey.case == CASE_BOTH_RAMPS:
                assert t2 == t6 == 0.0
            end = journey.sample(journey.duration)
            assert (end.position, end.velocity, end.acceleration) == (d, 0.0, 0.0)
            grid = np.concatenate([np.linspace(0.0, journey.duration, 2001),
                                   journey.switch_times])
            s = journey.sample(grid)
            assert np.all(np.abs(s.velocity) <= v * (1.0 + ROUNDING))
            assert np.all(s.acceleration <= a * (1.0 + ROUNDING))
            assert np.all(-s.acceleration <= b * (1.0 + ROUNDING))
            assert set(np.unique(s.jerk)) <= {0.0, j1, -j2, -j3, j4}


def test_each_phase_uses_its_jerk_and_limit():
    """Upward: +j1, 0, -j2, cruise, -j3, 0, +j4 at a and -b; downward the mirror."""
    journey = plan_journey(20.0, GEFRAN)
    assert journey.case == CASE_FULL_SPEED
    j1, j2, j3, j4 = GEFRAN.jerks
    mids = np.array(journey.switch_times) - 0.5 * np.array(journey.phase_times)
    for sign in (1.0, -1.0):
        s = plan_journey(sign * 20.0, GEFRAN).sample(mids)
        np.testing.assert_array_equal(s.jerk, sign * np.array([j1, 0.0, -j2, 0.0, -j3, 0.0,
                                                               j4]))
        np.testing.assert_array_equal(s.acceleration[[1, 3, 5]],
                                      sign * np.array([0.6, 0.0, -0.5]))
        assert s.velocity[3] == sign * 1.6
    down = plan_journey(-20.0, GEFRAN)
    t = np.linspace(-1.0, down.duration + 1.0, 5001)
    up_s, down_s = journey.sample(t), down.sample(t)
    for name in ('jerk', 'acceleration', 'velocity', 'position'):
        np.testing.assert_array_equal(getattr(down_s, name), -getattr(up_s, name))


def test_sorted_grid_and_single_times_agree_to_the_bit():
    """FourJerkJourney.sample's sorted-grid path and per-sample path: the same floats."""
    for d in (0.3, 2.0, 7.5, 40.0):
        journey = plan_journey(d, GEFRAN)
        grid = np.linspace(-0.5, journey.duration + 0.5, 9000)
        whole = journey.sample(grid)
        one_by_one = journey.sample(grid[::-1])
        for a, b in zip(whole, one_by_one):
            np.testing.assert_array_equal(a, b[::-1])


def test_switch_times_are_the_ends_of_the_phases_that_exist():
    """Switch times increase strictly; the last is the duration."""
    for d in (0.05, 1.0, 3.0, 30.0):
        journey = plan_journey(d, GEFRAN)
        times = journey.switch_times
        assert np.all(np.diff(times) > 0.0) and times[-1] == journey.duration
        assert times.size == sum(length > 0.0 for length in journey.phase_times)


def test_equal_jerks_apart_from_max_jerk_match_peters():
    """Four equal jerks j' (max_jerk another value) and b = a: Peters' journey of j'."""
    rng = np.random.default_rng(7)
    for _ in range(50):
        v, a, j = rng.uniform(0.3, 8.0), rng.uniform(0.2, 2.0), rng.uniform(0.2, 3.0)
        four = LiftLimits(v, a, 2.0 * j, jerk_start=j, jerk_end_accel=j, jerk_start_decel=j,
                          jerk_stop=j)
        one = LiftLimits(v, a, j)
        assert not four.one_jerk
        np.testing.assert_allclose(four.full_speed_distance, one.full_speed_distance,
                                   rtol=4 * EPS)
        d = np.concatenate([one.full_speed_distance * 10.0 ** rng.uniform(-3.0, 1.0, 30)])
        np.testing.assert_allclose(journey_time(d, four), journey_time(d, one), rtol=1e-14)
        for x in d[:5].tolist():
            f, o = plan_journey(x, four), plan_journey(x, one)
            t = np.linspace(0.0, o.duration, 101)
            for got, want in zip(f.sample(t)[2:], o.sample(t)[2:]):  # A, V, D
                np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-12)


def test_journey_time_and_the_table_with_four_jerks():
    """journey_time is plan_journey's duration to the float step; the table rows from both."""
    d = np.concatenate([10.0 ** np.linspace(-4.0, 2.5, 2000), thresholds(GEFRAN)])
    planned = np.array([plan_journey(x, GEFRAN).duration for x in d.tolist()])
    np.testing.assert_allclose(journey_time(d, GEFRAN), planned, rtol=4 * EPS)
    assert journey_time(-2.0, GEFRAN, start_delay=0.3) == plan_journey(2.0, GEFRAN).duration + 0.3
    rows = flight_time_table(GEFRAN, interfloor_height=3.3, floors=12, start_delay=0.2,
                             door_close=2.0, door_open=1.5, advance_opening=0.3)
    for row in rows:
        journey = plan_journey(row.distance, GEFRAN)
        assert row.journey_time == pytest.approx(journey.duration + 0.2, rel=4 * EPS)
        assert row.condition == journey.condition
        assert row.performance_time == pytest.approx(2.0 + row.journey_time - 0.3 + 1.5)
    assert {row.condition for row in rows} >= {'A', 'B'}


def test_gentle_start_jerk_slows_a_journey():
    """A gentler j1 and a lower b never make a journey quicker."""
    base = LiftLimits(1.6, 0.6, 1.4)
    for d in (0.5, 3.0, 20.0):
        assert plan_journey(d, GEFRAN).duration >= plan_journey(d, base).duration


def test_full_speed_time_is_distance_over_speed_plus_the_centroid_times():
    """T = d/v + (start to the acceleration pulse's centroid) + (decel centroid to the end).

    The note's form, the centroid of A over time integrated by 3-point Gauss-Legendre
    (exact: t*A(t) is a quadratic on each phase) from the journey's own samples.
    """
    d = 20.0
    journey = plan_journey(d, GEFRAN)
    starts = np.concatenate([[0.0], journey.switch_times[:-1]])
    moment_up = moment_down = 0.0
    for k, (start, length) in enumerate(zip(starts, journey.phase_times)):
        t = start + length * GL_NODES
        acceleration = journey.sample(t).acceleration
        if k < 3:
            moment_up += length * float(np.dot(GL_WEIGHTS, t * acceleration))
        elif k > 3:
            moment_down -= length * float(np.dot(GL_WEIGHTS, (journey.duration - t)
                                                 * acceleration))
    v = GEFRAN.max_velocity
    assert journey.duration == pytest.approx(d / v + moment_up / v + moment_down / v,
                                             rel=1e-13)


@pytest.mark.parametrize('name', FIELDS)
@pytest.mark.parametrize('value', [0.0, -1.0, math.nan, math.inf, -math.inf, True, '1.0',
                                   10 ** 400])
def test_bad_values_are_refused_by_name(name, value):
    """A jerk or deceleration of 0, negative, NaN, inf or not a number: ValueError naming it."""
    with pytest.raises(ValueError, match=name):
        LiftLimits(2.5, 1.0, 2.0, **{name: value})


def test_far_apart_limits_are_refused():
    """Limits whose phases underflow or overflow float64 are refused, naming them."""
    with pytest.raises(ValueError, match='too far apart'):
        LiftLimits(1.0, 1.0, 1.0, jerk_start=1e-300, jerk_stop=1e300)


def test_fields_equal_to_the_single_values_are_unset():
    """A field set to max_jerk (max_acceleration) is the same limits: stored None, equal."""
    limits = LiftLimits(2.5, 1.0, 2.0, jerk_start=2, max_deceleration=1)
    assert limits == LiftLimits(2.5, 1.0, 2.0) and limits.one_jerk
    assert limits.jerk_start is None and limits.max_deceleration is None
    assert hash(limits) == hash(LiftLimits(2.5, 1.0, 2.0))
    assert GEFRAN.jerks == (0.5, 1.4, 1.4, 0.8) and GEFRAN.deceleration == 0.5
    assert LiftLimits(2.5, 1.0, 2.0).jerks == (2.0,) * 4
