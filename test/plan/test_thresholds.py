"""The condition thresholds, exactly and a few float steps either side (issue 8, part 1).

A threshold is a float computed one way; the journey on either side of it is another
formula. For every threshold (the library's own, and the paper's formulas computed here
independently) and its float64 neighbours (``np.nextafter``), in both regimes (a^2 <= v*j
and the slow lift a^2 > v*j) and at the regime switch a^2 = v*j itself, over seeded random
limit sets, each journey must keep |J| <= j, |A| <= a, |V| <= v (to rounding) in every
sample of a dense grid through its switch times, be continuous at every switch time, end
exactly at (d, 0, 0), and have ``journey_time`` equal to its duration to 1e-15 relative.
A hypothesis property test covers the whole parameter space the same way.
"""

import math

from hypothesis import given, HealthCheck, settings
from hypothesis import strategies as st
from lift_kinematics import journey_time, LiftLimits, plan_journey
import numpy as np
import pytest

ULPS = 4  # float64 neighbours tested on each side of every threshold
# "To rounding": a few float steps of the limit (and of the scale for continuity).
LIMIT_SLACK = 1.0 + 8.0 * np.finfo(float).eps
CONTINUITY_RTOL = 1e-13
DURATION_RTOL = 1e-15
GRID_POINTS = 400
RANDOM_LIMIT_SETS = 30  # per regime
PROPERTY_EXAMPLES = 300
REGIME_SWITCH_SETS = 8  # each with v = a^2/j and 3 float steps either side


def neighbours(value, count=ULPS):
    """Return ``value`` and its ``count`` float64 neighbours on each side, ascending."""
    below, above = [value], [value]
    for _ in range(count):
        below.append(float(np.nextafter(below[-1], -math.inf)))
        above.append(float(np.nextafter(above[-1], math.inf)))
    return below[:0:-1] + above


def thresholds(limits):
    """Every distance where a condition could change: the library's and the paper's (m)."""
    v, a, j = limits.max_velocity, limits.max_acceleration, limits.max_jerk
    return [limits.full_speed_distance, limits.full_acceleration_distance,
            (a * a * v + v * v * j) / (j * a),  # A/B (paper, section 3.1)
            v * (a / j + v / a),  # the same, another rounding
            2.0 * a ** 3 / j ** 2,  # B/C (paper)
            2.0 * v * math.sqrt(v / j)]  # A/C of the slow lift


def threshold_distances(limits, sign=1.0):
    """Each threshold and its float neighbours, times ``sign`` (-1: downward journeys)."""
    return [sign * d for d in sorted({d for t in thresholds(limits) for d in neighbours(t)})]


def check_journey(distance, limits):
    """Assert every invariant of one journey; return its condition."""
    v, a, j = limits.max_velocity, limits.max_acceleration, limits.max_jerk
    journey = plan_journey(distance, limits)
    context = f'd={distance!r}, v={v!r}, a={a!r}, j={j!r}: condition {journey.condition}'
    if a * a > v * j:
        assert journey.condition != 'B', context  # the slow lift never reaches a
    assert journey.peak_velocity <= v * LIMIT_SLACK, context
    assert journey.peak_acceleration <= a * LIMIT_SLACK, context

    # One evaluation: a uniform grid; each switch time and the mirror seam T/2 with the
    # float steps either side; the end and after it.
    duration = journey.duration
    marks = np.array([*journey.switch_times, 0.5 * duration])
    sides = np.stack((np.maximum(np.nextafter(marks, -math.inf), 0.0), marks,
                      np.nextafter(marks, math.inf)), axis=1)
    grid = np.linspace(0.0, duration, GRID_POINTS)
    state = journey.sample(np.concatenate((grid, sides.ravel(), [duration, duration + 1.0])))

    # Limits in every sample.
    assert np.all(np.abs(state.jerk) <= j), context
    assert np.max(np.abs(state.acceleration)) <= a * LIMIT_SLACK, context
    assert np.max(np.abs(state.velocity)) <= v * LIMIT_SLACK, context
    assert np.max(np.abs(state.velocity)) <= journey.peak_velocity * LIMIT_SLACK, context

    # End state exactly (d, 0, 0).
    assert state.position[-2:].tolist() == [distance, distance], context
    assert state.velocity[-2:].tolist() == [0.0, 0.0], context
    assert state.acceleration[-2:].tolist() == [0.0, 0.0], context

    # Continuity at every switch time and at T/2: across the float steps either side, a
    # value changes by no more than its rate over that time, plus rounding (the second
    # half is evaluated at T - t, which carries float steps of T).
    step = sides[:, 2] - sides[:, 0] + 2.0 * np.spacing(duration)
    for values, scale, rate in ((state.acceleration, a, j), (state.velocity, v, a),
                                (state.position, max(abs(distance), 1e-300), v)):
        jumps = np.ptp(values[GRID_POINTS:-2].reshape(-1, 3), axis=1)
        bound = rate * step + CONTINUITY_RTOL * scale
        assert np.all(jumps <= bound), (context, marks[jumps > bound], jumps[jumps > bound])

    # The vectorised traffic formula is the planned duration, to a few float steps.
    assert journey_time(distance, limits) == pytest.approx(duration, rel=DURATION_RTOL,
                                                           abs=0), context
    return journey.condition


def check_thresholds(limits, sign=1.0):
    """Check every threshold distance of ``limits``; return the journeys and conditions."""
    distances = threshold_distances(limits, sign)
    conditions = [check_journey(d, limits) for d in distances]
    durations = [plan_journey(d, limits).duration for d in distances]
    np.testing.assert_allclose(journey_time(distances, limits), durations, rtol=DURATION_RTOL,
                               atol=0)
    return conditions


def random_limits(rng, slow):
    """Random limits spanning decades; ``slow`` picks a^2 > v*j, else a^2 <= v*j."""
    a, j = 10.0 ** rng.uniform(-1.5, 1.5), 10.0 ** rng.uniform(-1.5, 1.5)
    ratio = 10.0 ** (rng.uniform(-2.0, -1e-3) if slow else rng.uniform(1e-3, 2.0))
    limits = LiftLimits(ratio * a * a / j, a, j)
    assert (a * a > limits.max_velocity * j) == slow
    return limits


def test_issue_8_slow_lift_reproducer():
    """Issue 8: at this distance a slow lift took condition B and reached 4.19 m/s of 1.67."""
    limits = LiftLimits(1.6700961711011402, 2.8478729069462765, 1.2054922892958162)
    distance = 3.9315155503748964
    journey = plan_journey(distance, limits)
    assert journey.condition != 'B'
    assert journey.peak_velocity <= limits.max_velocity * LIMIT_SLACK
    check_journey(distance, limits)


def test_thresholds_and_neighbours_in_both_regimes():
    """Random limit sets (a^2 <= v*j and a^2 > v*j) and three fixed ones: every threshold."""
    rng = np.random.default_rng(8)
    fixed = [(LiftLimits(2.5, 1.0, 2.0), False), (LiftLimits(0.5, 1.0, 1.0), True),
             (LiftLimits(6.0, 1.2, 1.5), False)]
    cases = fixed + [(random_limits(rng, slow), slow)
                     for slow in (False, True) for _ in range(RANDOM_LIMIT_SETS)]
    seen = {False: set(), True: set()}
    for number, (limits, slow) in enumerate(cases):
        seen[slow].update(check_thresholds(limits, sign=(-1.0) ** number))
    assert seen == {False: {'A', 'B', 'C'}, True: {'A', 'C'}}


def test_thresholds_never_cross():
    """B's range of distances is never inverted and is empty for a slow lift.

    B is [full_acceleration_distance, full_speed_distance); both are positive, so a journey
    of no length is condition C.
    """
    rng = np.random.default_rng(88)
    for slow in (False, True) * 500:
        limits = random_limits(rng, slow)
        assert 0.0 < limits.full_acceleration_distance <= limits.full_speed_distance
        if slow:
            assert limits.full_acceleration_distance == limits.full_speed_distance
    assert plan_journey(0.0, LiftLimits(1e-300, 1.0, 1.0)).condition == 'C'


def test_regime_switch():
    """At a^2 = v*j exactly and a few float steps of v either side: every threshold."""
    rng = np.random.default_rng(89)
    regimes = set()
    for number in range(REGIME_SWITCH_SETS):
        a, j = 10.0 ** rng.uniform(-1.0, 1.0), 10.0 ** rng.uniform(-1.0, 1.0)
        for v in neighbours(a * a / j, 3):
            limits = LiftLimits(v, a, j)
            regimes.add(a * a > v * j)
            check_thresholds(limits, sign=(-1.0) ** number)
    assert regimes == {False, True}


@st.composite
def limits_and_distance(draw):
    """Limits over many decades and a distance that is often a threshold or its neighbour."""
    exponent = st.floats(-4.0, 4.0)
    v, a, j = (10.0 ** draw(exponent) for _ in range(3))
    limits = LiftLimits(v, a, j)
    if draw(st.integers(0, 3)):  # 3 times in 4: a threshold, a few float steps off
        distance = draw(st.sampled_from(thresholds(limits)))
        steps = draw(st.integers(-ULPS, ULPS))
        for _ in range(abs(steps)):
            distance = float(np.nextafter(distance, math.copysign(math.inf, steps)))
    else:
        distance = draw(st.floats(0.0, 1e4, allow_subnormal=False))
    return limits, distance * draw(st.sampled_from([-1.0, 1.0]))


@settings(max_examples=PROPERTY_EXAMPLES, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow], print_blob=False)
@given(case=limits_and_distance())
def test_property_every_journey_keeps_its_limits(case):
    """Hypothesis: any limits, any distance (thresholds often): all invariants hold."""
    limits, distance = case
    check_journey(distance, limits)
