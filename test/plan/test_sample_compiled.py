"""Journey.sample compiled: ``_quick_plan.sample`` and the Python reference agree to the bit.

``journey._sample_compiled`` (what Journey.sample and FourJerkJourney.sample call when the
extension is built) must return the same J, A, V, D as ``journey._sample_python`` for every
time: random journeys of both kinds at random limits, sorted times (the reference's sorted
path, >= 4096 of them) and the same times shuffled (its per-sample path), every phase
boundary and piece start +-ulps, and times far outside the journey. The C entry point also
takes any float64 tables it is given, so a fuzz of random and adversarial arguments checks it
never crashes, refuses what it cannot use with TypeError, ValueError or BufferError, and on
random tables still equals the reference.
"""

import math

import numpy as np
import pytest
from support.adversarial import adversarial_argument
from support.gil import assert_runs_without_the_gil

from lift_kinematics.plan import journey as kinematics
from lift_kinematics.plan.journey import LiftLimits, plan_journey


def _compiled_sample():
    """Return _quick_plan.sample; fail (not skip) if it was not built."""
    try:
        from lift_kinematics.plan._quick_plan import sample
    except ImportError as error:
        pytest.fail(f'lift_kinematics.plan._quick_plan is not built ({error}): run tools/setup.sh')
    return sample


SAMPLE = _compiled_sample()


def _journeys(seed, count):
    """Random one-jerk and four-jerk journeys: distances 1e-6..1e4 m, both signs, and 0."""
    rng = np.random.default_rng(seed)
    paper = LiftLimits(2.5, 1.0, 2.0)
    journeys = [plan_journey(8.0, paper), plan_journey(0.0, paper)]
    for _ in range(count):
        v, a, j = (10.0 ** rng.uniform(-2.0, 2.0, 3)).tolist()
        if rng.random() < 0.5:
            limits = LiftLimits(v, a, j)
        else:
            j1, j4, b = (10.0 ** rng.uniform(-2.0, 2.0, 3)).tolist()
            limits = LiftLimits(v, a, j, jerk_start=j1, jerk_stop=j4, max_deceleration=b)
        distance = float(rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-6.0, 4.0))
        journeys.append(plan_journey(distance, limits))
    return journeys


def _edges(journey):
    """Every phase boundary and piece start, +-3 ulps, and times far before and after."""
    boundaries, _, starts, _ = journey._pieces()
    times = []
    for edge in [*boundaries.tolist(), *starts[1:].tolist()]:
        below = above = edge
        for _ in range(3):
            below, above = math.nextafter(below, -math.inf), math.nextafter(above, math.inf)
            times += [below, above]
        times.append(edge)
    return times + [-0.0, -1e300, -5.0, 1e300, 2.0 * journey.duration + 1.0,
                    -math.ulp(0.0), math.ulp(0.0)]


def _assert_same(times, pieces):
    """Assert the compiled and the Python sample agree to the bit (as int64 views)."""
    expected = kinematics._sample_python(pieces, times)
    got = kinematics._sample_compiled(pieces, times)
    assert got.time is expected.time or np.array_equal(got.time, expected.time)
    for name in ('jerk', 'acceleration', 'velocity', 'position'):
        want, have = getattr(expected, name), getattr(got, name)
        assert have.shape == want.shape and have.dtype == np.float64
        assert np.array_equal(have.view(np.int64), want.view(np.int64)), name
    return expected.jerk.size


@pytest.mark.parametrize('seed', range(3))
def test_compiled_sample_is_the_python_sample_to_the_bit(seed):
    rng = np.random.default_rng(100 + seed)
    compared = 0
    for journey in _journeys(seed, 40):
        pieces = journey._pieces()
        edges = _edges(journey)
        grid = np.linspace(-0.5, journey.duration * 1.01 + 0.5, 5000)
        sorted_times = np.sort(np.concatenate([grid, edges]))  # the reference's sorted path
        shuffled = rng.permutation(sorted_times)  # its per-sample path
        compared += _assert_same(sorted_times, pieces)
        compared += _assert_same(shuffled, pieces)
        compared += _assert_same(np.array(edges), pieces)  # < 4096: per sample
        compared += _assert_same(np.array(edges[:7]).reshape(7, 1), pieces)  # any shape
        compared += _assert_same(edges[0], pieces)  # a scalar
        compared += _assert_same(sorted_times[::3], pieces)  # not contiguous
    assert compared > 500_000


def test_journey_sample_uses_the_compiled_sample():
    assert kinematics._sample is kinematics._sample_compiled
    journey = plan_journey(8.0, LiftLimits(2.5, 1.0, 2.0))
    sample = journey.sample([0.0, 0.5, 2.7, 6.2])
    assert sample.jerk.tolist() == [2.0, 0.0, -2.0, 0.0]
    assert sample.position.tolist()[0] == 0.0 and sample.position.tolist()[-1] == 8.0


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize('where', [0, 2000, 4999])
@pytest.mark.parametrize('order', ['sorted', 'shuffled'])
def test_a_time_that_is_not_finite_raises_the_same_error(bad, where, order):
    pieces = plan_journey(8.0, LiftLimits(2.5, 1.0, 2.0))._pieces()
    times = np.linspace(-1.0, 7.0, 5000)
    if order == 'shuffled':
        times = np.random.default_rng(1).permutation(times)
    times[where] = bad
    for sample in (kinematics._sample_python, kinematics._sample_compiled):
        with pytest.raises(ValueError, match='^sample times must be finite$'):
            sample(pieces, times)
    with pytest.raises(ValueError, match='^sample times must be finite$'):
        kinematics._sample_compiled(pieces, 10 ** 400)


def _random_tables(rng):
    """Random but valid tables: sorted boundaries and starts, any floats in the pieces."""
    n_boundaries, n_pieces = int(rng.integers(0, 12)), int(rng.integers(1, 12))
    scale = 10.0 ** rng.uniform(-3, 3)
    boundaries = np.sort(rng.normal(0.0, scale, n_boundaries))
    starts = np.sort(rng.normal(0.0, scale, n_pieces))
    if rng.random() < 0.5:
        starts[0] = -math.inf
    if n_pieces > 2 and rng.random() < 0.3:
        starts[1] = starts[2]  # a zero-length piece
    if n_boundaries > 2 and rng.random() < 0.3:
        boundaries[-1] = boundaries[-2] = math.inf
    jerks = rng.normal(0.0, 1.0, n_boundaries + 1)
    pieces = rng.normal(0.0, 1.0, (12, n_pieces))
    pieces[0] = rng.choice([-1.0, 1.0, 0.5], n_pieces)
    times = np.concatenate([rng.normal(0.0, 2.0 * scale, int(rng.integers(0, 300))),
                            boundaries[np.isfinite(boundaries)], starts[1:]])
    if rng.random() < 0.5:
        times = np.sort(times)
    return (boundaries, jerks, starts, pieces), times


def test_compiled_sample_on_random_tables_is_the_reference_per_sample_path():
    rng = np.random.default_rng(7)
    for _ in range(3000):
        pieces, times = _random_tables(rng)
        with np.errstate(all='ignore'):
            _assert_same(times, pieces)


def _adversarial(rng):
    """Return an argument for _quick_plan.sample: any shape, dtype, order, or not an array."""
    return adversarial_argument(rng, [0, 1, 2, 12, 13, 24, 100, 4097], extra=(
        lambda rng, size: rng.normal(size=(size, 3)),
        lambda rng, size: np.sort(rng.normal(size=size))[::-1].copy(),  # decreasing
        lambda rng, size: rng.normal(size=size), lambda rng, size: rng.normal(size=size)))


def test_fuzz_compiled_sample_never_crashes():
    rng = np.random.default_rng(11)
    outcomes = set()
    for _ in range(20000):
        n = int(rng.integers(0, 8))
        args = [_adversarial(rng) for _ in range(n)]
        if n == 6 and rng.random() < 0.5:  # mostly valid: sizes that fit, sorted tables
            pieces, times = _random_tables(rng)
            args[:5] = [times, *pieces[:3], np.ascontiguousarray(pieces[3].T)]
            if rng.random() < 0.7:
                args[5] = np.empty(4 * times.size)
        try:
            with np.errstate(all='ignore'):
                result = SAMPLE(*args)
        except (TypeError, ValueError, BufferError) as error:
            outcomes.add(type(error).__name__)
        else:
            assert result is None
            outcomes.add('written')
    assert outcomes == {'TypeError', 'ValueError', 'BufferError', 'written'}


@pytest.mark.parametrize('args, error, message', [
    ((), TypeError, 'sample expected 6 arguments, got 0'),
    ((np.zeros(1),) * 5 + (np.zeros(4, np.float32),), TypeError, 'out must hold float64'),
    ((np.zeros(2), np.zeros(1), np.zeros(2), np.zeros(1), np.zeros(12), np.zeros(7)),
     ValueError, 'out = 4 x times'),
    ((np.zeros(1), np.array([1.0, 0.0]), np.zeros(3), np.zeros(1), np.zeros(12), np.zeros(4)),
     ValueError, 'must not decrease'),
    ((np.zeros(1), np.zeros(1), np.zeros(2), np.array([math.nan]), np.zeros(12), np.zeros(4)),
     ValueError, 'must not decrease'),
])
def test_compiled_sample_refuses_wrong_arguments(args, error, message):
    with pytest.raises(error, match=message):
        SAMPLE(*args)
    out = np.zeros(4)
    readonly = out.copy()
    readonly.flags.writeable = False
    with pytest.raises((BufferError, ValueError)):
        SAMPLE(np.zeros(1), np.zeros(1), np.zeros(2), np.zeros(1), np.zeros(12), readonly)


def test_a_big_sample_runs_without_the_gil():
    """Another thread runs while _quick_plan.sample evaluates 4 million times (> 4096).

    The node's stream thread is that other thread while a 100,000-sample response is
    computed. The entry point is called with its arrays made beforehand: numpy's own loops
    release the GIL too.
    """
    journey = plan_journey(8.0, LiftLimits(2.5, 1.0, 2.0))
    times = np.linspace(0.0, 6.2, 4_000_000)
    boundaries, jerks, starts, table = journey._pieces()
    table, values = np.ascontiguousarray(table.T), np.empty((4, times.size))
    assert_runs_without_the_gil(lambda: SAMPLE(times, boundaries, jerks, starts, table, values))
    every = slice(None, None, 9973)  # a spread of the times, against the reference
    expected = kinematics._sample_python(journey._pieces(), times[every])
    for row, name in enumerate(('jerk', 'acceleration', 'velocity', 'position')):
        assert np.array_equal(values[row, every].view(np.int64),
                              getattr(expected, name).view(np.int64)), name
