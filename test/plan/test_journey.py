"""Tests of the closed-form kinematics against the paper and independent computation."""

import dataclasses
import math

import numpy as np
import pytest
import ruckig  # a pinned test dependency: missing, this module fails rather than skips

from lift_kinematics import journey_time, LiftLimits, plan_journey
from support.constants import PAPER_LIMITS
from support.motion_cases import GL_NODES, GL_WEIGHTS


def random_cases(count, seed):
    """Yield (distance, limits) spread over conditions A, B, C and the a^2 > v*j regime."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        limits = LiftLimits(rng.uniform(0.1, 10.0), rng.uniform(0.1, 2.5), rng.uniform(0.1, 4.0))
        distance = 10.0 ** rng.uniform(-3.0, 2.7) * rng.choice([-1.0, 1.0])
        yield distance, limits


def test_paper_worked_example():
    """Section 3.3: d=8, v=2.5, a=1, j=2 gives t1..t7 = 0.5, 2.5, 3, 3.2, 3.7, 5.7, 6.2 s."""
    journey = plan_journey(8.0, PAPER_LIMITS)
    assert journey.condition == 'A'
    np.testing.assert_allclose(journey.switch_times, [0.5, 2.5, 3.0, 3.2, 3.7, 5.7, 6.2],
                               rtol=0, atol=1e-12)
    assert journey.duration == pytest.approx(6.2, abs=1e-12)
    assert journey.peak_velocity == 2.5
    assert journey.peak_acceleration == 1.0
    assert journey_time(8.0, PAPER_LIMITS) == pytest.approx(6.2, abs=1e-12)


def appendix_a(t, d, v, a, j):
    """Appendix A's global-time A(t), V(t), D(t) for the first four phases (corrected)."""
    t1, t2, t3 = a / j, v / a, a / j + v / a
    if t <= t1:
        return j * t, j * t ** 2 / 2, j * t ** 3 / 6
    if t <= t2:
        return (a, -a ** 2 / (2 * j) + a * t,
                a ** 3 / (6 * j ** 2) - a ** 2 * t / (2 * j) + a * t ** 2 / 2)
    if t <= t3:
        acc = a - j * t + v * j / a
        vel = (-a ** 2 / (2 * j) + a * t - j * t ** 2 / 2 + t * v * j / a
               - v ** 2 * j / (2 * a ** 2))
        pos = (a ** 3 / (6 * j ** 2) - t * a ** 2 / (2 * j) - j * t ** 3 / 6 + a * t ** 2 / 2
               + j * v * t ** 2 / (2 * a) - j * v ** 2 * t / (2 * a ** 2)
               + v ** 3 * j / (6 * a ** 3))
        return acc, vel, pos
    return 0.0, v, -a * v / (2 * j) - v ** 2 / (2 * a) + v * t


def appendix_c(t, d, j):
    """Appendix C's global-time A(t), V(t), D(t) (its t2..t3 line labelled J is A: README)."""
    k = (4 * j * j * d) ** (1 / 3)  # j^(2/3) * 2^(2/3) * d^(1/3)
    m = (2 * j * d * d) ** (1 / 3)  # j^(1/3) * 2^(1/3) * d^(2/3)
    t1, t2, t3 = (0.5 * d / j) ** (1 / 3), (4 * d / j) ** (1 / 3), (13.5 * d / j) ** (1 / 3)
    if t <= t1:
        return j * t, j * t ** 2 / 2, j * t ** 3 / 6
    if t <= t3:
        return (k - j * t, -m / 2 - j * t ** 2 / 2 + k * t,
                d / 6 - m * t / 2 + k * t ** 2 / 2 - j * t ** 3 / 6)
    assert t >= t2
    return (-2 * k + j * t, 4 * m - 2 * k * t + j * t ** 2 / 2,
            -13 * d / 3 - k * t ** 2 + 4 * m * t + j * t ** 3 / 6)


@pytest.mark.parametrize('distance', [8.0, 30.0, 250.0])
def test_matches_appendix_a(distance):
    """The phase-local evaluation equals the paper's global polynomials (condition A)."""
    v, a, j = 2.5, 1.0, 2.0
    journey = plan_journey(distance, LiftLimits(v, a, j))
    times = np.linspace(0.0, journey.switch_times[3], 41)
    got = journey.sample(times)
    expected = np.array([appendix_a(t, distance, v, a, j) for t in times])
    np.testing.assert_allclose(got.acceleration, expected[:, 0], atol=1e-12)
    np.testing.assert_allclose(got.velocity, expected[:, 1], atol=1e-12)
    np.testing.assert_allclose(got.position, expected[:, 2], atol=1e-9 * distance)


@pytest.mark.parametrize('distance', [0.01, 0.3, 0.49])
def test_matches_appendix_c(distance):
    """Condition C against the paper's Appendix C formulas over the whole journey."""
    j = 2.0
    journey = plan_journey(distance, PAPER_LIMITS)
    assert journey.condition == 'C'
    times = np.linspace(0.0, journey.duration, 57)
    got = journey.sample(times)
    expected = np.array([appendix_c(t, distance, j) for t in times])
    np.testing.assert_allclose(got.acceleration, expected[:, 0], atol=1e-12)
    np.testing.assert_allclose(got.velocity, expected[:, 1], atol=1e-12)
    np.testing.assert_allclose(got.position, expected[:, 2], atol=1e-12)


def test_condition_b_switch_times_match_appendix_b():
    """Appendix B's t1..t6 (with t5, t6 denominators corrected to j*sqrt(a))."""
    d, a, j = 3.0, 1.0, 2.0
    s = math.sqrt(a ** 3 + 4 * d * j * j)
    half = s / (2 * j * math.sqrt(a))
    expected = [a / j, -a / (2 * j) + half, a / (2 * j) + half, 3 * a / (2 * j) + half,
                s / (j * math.sqrt(a)), a / j + s / (j * math.sqrt(a))]
    journey = plan_journey(d, PAPER_LIMITS)
    assert journey.condition == 'B'
    np.testing.assert_allclose(journey.switch_times, expected, rtol=1e-13)


@pytest.mark.parametrize('limits', [PAPER_LIMITS, LiftLimits(1.6, 0.8, 1.2),
                                    LiftLimits(6.0, 1.2, 1.5)])
def test_condition_thresholds(limits):
    """Conditions change at d = (a^2 v + v^2 j)/(j a) and d = 2a^3/j^2; time is continuous."""
    v, a, j = limits.max_velocity, limits.max_acceleration, limits.max_jerk
    for threshold, below, above in [((a * a * v + v * v * j) / (j * a), 'B', 'A'),
                                    (2 * a ** 3 / j ** 2, 'C', 'B')]:
        lower, upper = threshold * (1 - 1e-9), threshold * (1 + 1e-9)
        assert plan_journey(lower, limits).condition == below
        assert plan_journey(upper, limits).condition == above
        times = journey_time([lower, threshold, upper], limits)
        assert np.ptp(times) < 1e-7
        assert plan_journey(lower, limits).duration == pytest.approx(times[0], rel=1e-12)
        assert plan_journey(upper, limits).duration == pytest.approx(times[2], rel=1e-12)


def test_slow_lift_regime_is_time_optimal():
    """a^2 > v j (v=0.5, a=1, j=1): speed reached with acceleration peaking at sqrt(v j)."""
    limits = LiftLimits(0.5, 1.0, 1.0)
    journey = plan_journey(10.0, limits)
    assert journey.condition == 'A'
    assert journey.duration == pytest.approx(20.0 + 2.0 * math.sqrt(0.5), rel=1e-14)
    assert journey.peak_acceleration == pytest.approx(math.sqrt(0.5), rel=1e-14)
    assert journey.switch_times[0] == journey.switch_times[1]
    short = plan_journey(0.5, limits)
    assert short.condition == 'C' and short.peak_velocity < 0.5
    for d in np.linspace(0.01, 3.0, 300):
        assert plan_journey(d, limits).condition != 'B'


def integrate_phases(journey, steps_per_phase=4):
    """Integrate J -> A -> V -> D by Gauss-Legendre on a grid through every switch time.

    Returns the grid and the integrated A, V, D on it (independent of the closed form's
    own A, V, D except for the jerk values fed in).
    """
    boundaries = np.concatenate(([0.0], journey.switch_times))
    edges = np.unique(np.concatenate([np.linspace(lo, hi, steps_per_phase + 1)
                                      for lo, hi in zip(boundaries[:-1], boundaries[1:])]))
    widths = np.diff(edges)
    nodes = edges[:-1, None] + widths[:, None] * GL_NODES
    acc = np.zeros(edges.size)
    vel = np.zeros(edges.size)
    pos = np.zeros(edges.size)
    # Within one interval the jerk is constant, so each quantity is an exact polynomial of the
    # interval's start values: integrate the closed form's jerk, and nothing else.
    jerk = journey.sample(nodes).jerk @ GL_WEIGHTS
    for i, h in enumerate(widths):
        acc[i + 1] = acc[i] + jerk[i] * h
        vel[i + 1] = vel[i] + acc[i] * h + jerk[i] * h * h / 2
        pos[i + 1] = pos[i] + vel[i] * h + acc[i] * h * h / 2 + jerk[i] * h ** 3 / 6
    return edges, acc, vel, pos


def test_random_cases_are_consistent():
    """Thousands of cases: continuity, integration, end state, limits, monotone D, symmetry."""
    conditions = {'A': 0, 'B': 0, 'C': 0, 'slow': 0}
    for distance, limits in random_cases(3000, seed=20261213):
        journey = plan_journey(distance, limits)
        v, a, j = limits.max_velocity, limits.max_acceleration, limits.max_jerk
        conditions[journey.condition] += 1
        conditions['slow'] += a * a > v * j
        T, sign = journey.duration, journey.direction
        scale = abs(distance)

        # End state exactly (d, 0, 0), rest before and after.
        end = journey.sample([-1.0, 0.0, T, T + 1.0])
        assert end.position.tolist() == [0.0, 0.0, distance, distance]
        assert end.velocity.tolist() == [0.0] * 4 and end.acceleration.tolist() == [0.0] * 4

        # Continuity of A, V, D at every boundary (one-sided values 1e-10 T apart).
        eps = 1e-10 * T
        left = journey.sample(np.maximum(journey.switch_times - eps, 0.0))
        right = journey.sample(journey.switch_times + eps)
        assert np.all(np.abs(right.acceleration - left.acceleration) <= 2 * j * eps + 1e-12 * a)
        assert np.all(np.abs(right.velocity - left.velocity) <= 2 * a * eps + 1e-12 * v)
        assert np.all(np.abs(right.position - left.position) <= 2 * v * eps + 1e-12 * scale)

        # Integrating the jerk reproduces A, V and D.
        grid, acc, vel, pos = integrate_phases(journey)
        state = journey.sample(grid)
        np.testing.assert_allclose(state.acceleration, acc, rtol=0, atol=1e-9 * a)
        np.testing.assert_allclose(state.velocity, vel, rtol=0, atol=1e-9 * v)
        np.testing.assert_allclose(state.position, pos, rtol=0, atol=1e-9 * max(scale, 1e-3))

        # Limits never exceeded; D monotone; V symmetric about the mid-time.
        times = np.linspace(0.0, T, 201)
        s = journey.sample(times)
        assert np.all(np.abs(s.jerk) <= j)
        assert np.all(np.abs(s.acceleration) <= a * (1 + 1e-9))
        assert np.all(np.abs(s.velocity) <= v * (1 + 1e-9))
        assert np.all(sign * np.diff(s.position) >= -1e-12 * scale)
        np.testing.assert_allclose(s.velocity, s.velocity[::-1], rtol=0, atol=1e-9 * v)
        assert np.max(np.abs(s.velocity)) <= journey.peak_velocity * (1 + 1e-12)
    assert min(conditions.values()) > 100, conditions


def test_against_ruckig():
    """Durations and sampled A, V, D agree with ruckig (1 DOF, rest to rest)."""
    generator = ruckig.Ruckig(1)
    parameters = ruckig.InputParameter(1)
    trajectory = ruckig.Trajectory(1)
    checked = 0
    for distance, limits in random_cases(1500, seed=7):
        v, a, j = limits.max_velocity, limits.max_acceleration, limits.max_jerk
        if a * a <= v * j and abs(abs(distance) / (2 * a ** 3 / j ** 2) - 1) < 1e-12:
            continue  # ruckig reports an error within ~1e-15 relative of 2a^3/j^2
        parameters.current_position, parameters.target_position = [0.0], [distance]
        parameters.max_velocity, parameters.max_acceleration = [v], [a]
        parameters.max_jerk = [j]
        assert generator.calculate(parameters, trajectory) == ruckig.Result.Working
        journey = plan_journey(distance, limits)
        assert journey.duration == pytest.approx(trajectory.duration, rel=1e-9)
        times = np.linspace(0.0, journey.duration, 23)
        s = journey.sample(times)
        theirs = np.array([[x[0] for x in trajectory.at_time(t)] for t in times])
        np.testing.assert_allclose(s.position, theirs[:, 0], rtol=0, atol=1e-6)
        np.testing.assert_allclose(s.velocity, theirs[:, 1], rtol=0, atol=1e-6)
        np.testing.assert_allclose(s.acceleration, theirs[:, 2], rtol=0, atol=1e-6)
        checked += 1
    assert checked >= 1000


def test_journey_time_matches_plans():
    """The vectorised section 4.2 formulae equal the planned durations, case by case."""
    for seed in range(5):
        rng = np.random.default_rng(seed)
        limits = LiftLimits(rng.uniform(0.2, 8), rng.uniform(0.2, 2), rng.uniform(0.2, 3))
        distances = 10.0 ** rng.uniform(-3, 2.5, 400) * rng.choice([-1, 1], 400)
        expected = [plan_journey(d, limits).duration for d in distances]
        np.testing.assert_allclose(journey_time(distances, limits), expected, rtol=1e-15)
        np.testing.assert_allclose(journey_time(distances, limits, start_delay=0.3),
                                   np.add(expected, 0.3), rtol=1e-15)
    assert isinstance(journey_time(8.0, PAPER_LIMITS), float)
    assert journey_time(0.0, PAPER_LIMITS, start_delay=0.5) == 0.0
    assert journey_time(np.zeros((2, 3)), PAPER_LIMITS).shape == (2, 3)


def test_sorted_grids_and_scattered_times_agree_to_the_bit():
    """A sorted grid (evaluated piece by piece) and scattered times give the same floats."""
    for distance, limits in random_cases(60, seed=11):
        journey = plan_journey(distance, limits)
        marks = np.array([*journey.switch_times, 0.5 * journey.duration])
        times = np.sort(np.concatenate((
            np.linspace(-0.5, journey.duration + 0.5, 5000), marks,
            np.nextafter(marks, -math.inf), np.nextafter(marks, math.inf))))
        order = np.random.default_rng(0).permutation(times.size)
        grid, scattered = journey.sample(times), journey.sample(times[order])
        for on_grid, one_by_one in zip(grid[1:], scattered[1:]):
            np.testing.assert_array_equal(on_grid[order], one_by_one)


@pytest.mark.parametrize('distance, jerks', [
    (8.0, [0, -1, 0, -1, 0, 1, 0]),  # A
    (3.0, [0, -1, -1, 0, 1, 0]),  # B
    (-0.3, [1, 1, -1, 0]),  # C, downward
])
def test_jerk_at_switch_times_is_the_next_phases(distance, jerks):
    """J is right-continuous: at t1..tn it is the jerk of the phase that starts there."""
    journey = plan_journey(distance, PAPER_LIMITS)
    expected = [2.0 * sign for sign in jerks]
    assert journey.sample(journey.switch_times).jerk.tolist() == expected
    grid = np.sort(np.concatenate((np.linspace(0.0, journey.duration, 5000),
                                   journey.switch_times)))
    at_switches = np.searchsorted(grid, journey.switch_times)
    assert journey.sample(grid).jerk[at_switches].tolist() == expected


def test_downward_is_mirror_image():
    """A downward journey is the upward one with every signed quantity negated."""
    up, down = plan_journey(5.0, PAPER_LIMITS), plan_journey(-5.0, PAPER_LIMITS)
    assert down.condition == up.condition and down.duration == up.duration
    times = np.linspace(-1.0, up.duration + 1.0, 101)
    for mine, mirrored in zip(up.sample(times)[1:], down.sample(times)[1:]):
        np.testing.assert_array_equal(mirrored, -mine + 0.0)


def test_zero_distance():
    """Zero distance is a zero-length, zero-duration journey at rest."""
    journey = plan_journey(0.0, PAPER_LIMITS)
    assert journey.duration == 0.0 and journey.direction == 0
    s = journey.sample_uniform(0.01)
    assert s.time.tolist() == [0.0] and s.position.tolist() == [0.0]


def test_uniform_sampling_grid():
    """Times are 0, p, 2p, ..., duration exactly; strictly increasing; count known beforehand."""
    journey = plan_journey(8.0, PAPER_LIMITS)
    for period in (0.01, 0.1, 0.2, 0.3, 1.0, 6.2, 10.0):
        s = journey.sample_uniform(period)
        assert s.time.size == journey.sample_count(period)
        assert s.time[0] == 0.0 and s.time[-1] == journey.duration
        gaps = np.diff(s.time)
        np.testing.assert_allclose(gaps[:-1], period, rtol=1e-9)
        assert 1e-9 * period < gaps[-1] <= period * (1 + 1e-9)
    assert journey.sample_count(0.01) == 621
    with pytest.raises(ValueError, match='exceed the cap of 100'):
        journey.sample_uniform(0.01, max_samples=100)


def test_journey_is_immutable():
    """Neither the journey nor its switch times can be changed in place."""
    journey = plan_journey(8.0, PAPER_LIMITS)
    with pytest.raises(AttributeError):
        journey.distance = 3.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        journey.limits.max_velocity = 5.0
    with pytest.raises(ValueError):
        journey.switch_times[0] = 1.0


@pytest.mark.parametrize('field', ['max_velocity', 'max_acceleration', 'max_jerk'])
@pytest.mark.parametrize('value', [0.0, -1.0, math.nan, math.inf, -math.inf, '2', None, True])
def test_bad_limits_name_the_field(field, value):
    """Each limit must be a finite number > 0; the error names the field and the value."""
    values = {'max_velocity': 2.5, 'max_acceleration': 1.0, 'max_jerk': 2.0, field: value}
    with pytest.raises(ValueError, match=field) as error:
        LiftLimits(**values)
    assert repr(value) in str(error.value)


@pytest.mark.parametrize('distance', [math.nan, math.inf, -math.inf, 'up', None])
def test_bad_distance(distance):
    """A non-finite or non-numeric distance is a ValueError naming the distance."""
    with pytest.raises(ValueError, match='distance'):
        plan_journey(distance, PAPER_LIMITS)
    with pytest.raises(ValueError, match='distances'):
        journey_time([1.0, distance], PAPER_LIMITS)


def test_bad_sampling_arguments():
    """Non-finite sample times and bad periods are ValueErrors, not garbage."""
    journey = plan_journey(8.0, PAPER_LIMITS)
    with pytest.raises(ValueError, match='finite'):
        journey.sample([0.0, math.nan])
    for period in (0.0, -0.1, math.nan, math.inf):
        with pytest.raises(ValueError, match='sample_period'):
            journey.sample_count(period)
    with pytest.raises(ValueError, match='too many samples'):
        plan_journey(1e300, LiftLimits(1.0, 1.0, 1.0)).sample_count(1e-300)
    with pytest.raises(ValueError, match='start_delay'):
        journey_time(1.0, PAPER_LIMITS, start_delay=-0.1)


def test_overlong_journey_is_refused():
    """A journey whose time overflows float64 is a clear ValueError."""
    with pytest.raises(ValueError, match='longer than float64'):
        plan_journey(1e300, LiftLimits(1e-300, 1.0, 1.0))
