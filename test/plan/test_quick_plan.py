"""plan_journey's quick path: the compiled one, its Python twin and the full path agree.

``lift_kinematics.plan._quick_plan.full_speed_journey`` (C, built by setup.py) and
``kinematics._full_speed_journey_python`` must return the same Journey to the bit, or both
None, for every input; and a journey either returns must equal the full path's
(``kinematics._plan_any``, which classifies by the thresholds and computes T4 its own way).
The same for four jerks: ``four_jerk_journey`` and its twin, a FourJerkJourney of any case.
"""

import math
import os
import sys
import time

import numpy as np
import pytest

from lift_kinematics.plan import journey as kinematics
from lift_kinematics.plan.journey import FourJerkJourney, Journey, LiftLimits


def _compiled(name):
    """Return the compiled _quick_plan function ``name``; fail (not skip) if it was not built."""
    try:
        from lift_kinematics.plan import _quick_plan
    except ImportError as error:
        pytest.fail(f'lift_kinematics.plan._quick_plan is not built ({error}): run tools/setup.sh')
    return getattr(_quick_plan, name)


QUICK = _compiled('full_speed_journey')
TWIN = kinematics._full_speed_journey_python


def _bits(journey):
    """Every field of a Journey (or None) in a form where -0.0 != 0.0 and nan == nan.

    Also checks that the journey is a Journey and hashes as a tuple of its fields does.
    """
    if journey is None:
        return None
    assert type(journey) is Journey
    assert hash(journey) == hash(tuple(journey))
    return tuple(value.hex() if type(value) is float else value for value in journey)


def _limit_sets(count, seed):
    """Random limit sets over wide scales, both regimes (a^2 < vj and a^2 > vj) included."""
    rng = np.random.default_rng(seed)
    sets = [LiftLimits(2.5, 1.0, 2.0), LiftLimits(1.0, 2.0, 1.0), LiftLimits(1.0, 1.0, 1.0),
            # full_speed_distance underflows, raised to the smallest float, so it is not the
            # speed-change distance (0.0); and a journey time too long for any quick path
            LiftLimits(1e-300, 1.0, 1.0), LiftLimits(1.0, 2e-308, 1.0)]
    for v, a, j in 10.0 ** rng.uniform(-3.0, 3.0, (count, 3)):
        sets.append(LiftLimits(float(v), float(a), float(j)))
    return sets


def _distances(limits, rng):
    """Distances in m around every edge of the quick path, both signs, plus random ones."""
    quick = limits._quick_full_speed
    edges = [limits.full_speed_distance, limits.full_acceleration_distance, quick[1],
             limits._speed_change_distance]
    near = []
    for edge in edges:
        below = above = edge
        for _ in range(3):
            below, above = math.nextafter(below, -math.inf), math.nextafter(above, math.inf)
            near += [below, above]
        near.append(edge)
    with np.errstate(over='ignore'):  # beyond the largest float: inf, declined by both
        random = (limits.full_speed_distance * 10.0 ** rng.uniform(-3.0, 6.0, 200)).tolist()
    specials = [0.0, math.ulp(0.0), 1e-300, 1e300, sys.float_info.max, math.inf, math.nan]
    values = near + random + specials
    return values + [-value for value in values]


@pytest.mark.parametrize('seed', range(4))
def test_compiled_and_python_quick_paths_agree_to_the_bit(seed):
    rng = np.random.default_rng(100 + seed)
    taken = declined = 0
    for limits in _limit_sets(50, seed):
        for distance in _distances(limits, rng):
            compiled_journey = QUICK(Journey, distance, limits)
            assert _bits(compiled_journey) == _bits(TWIN(Journey, distance, limits)), (
                limits, distance)
            if compiled_journey is None:
                declined += 1
                continue
            taken += 1
            # The journey holds the very objects it was given, not copies.
            assert compiled_journey.distance is distance
            assert compiled_journey.limits is limits
    assert taken > 10_000 and declined > 5_000, (taken, declined)


@pytest.mark.parametrize('seed', range(4))
def test_a_quick_journey_is_the_full_paths_journey(seed):
    rng = np.random.default_rng(200 + seed)
    compared = 0
    for limits in _limit_sets(50, seed):
        full_speed, longest = limits.full_speed_distance, limits._quick_full_speed[1]
        for distance in _distances(limits, rng):
            journey = QUICK(Journey, distance, limits)
            on_quick_path = full_speed <= abs(distance) <= longest
            assert (journey is not None) == on_quick_path, (limits, distance)
            if journey is not None:
                assert _bits(journey) == _bits(kinematics._plan_any(distance, limits))
                assert journey.condition == 'A'
                compared += 1
    assert compared > 10_000


def test_plan_journey_uses_the_compiled_quick_path():
    assert kinematics._rest_journey is _compiled('rest_journey')
    assert kinematics.plan_journey is _compiled('plan_journey')
    assert kinematics._plan_journey_python.__name__ == 'plan_journey'


def test_compiled_plan_journey_is_the_python_one_to_the_bit_and_in_its_errors():
    """One jerk and four, every threshold +-3 ulps, bad inputs, keywords, wrong counts."""
    rng = np.random.default_rng(11)
    cases = [(limits, distance) for limits in _limit_sets(10, 5)
             for distance in _distances(limits, rng)]
    cases += [(limits, distance) for limits in _four_jerk_limit_sets(10, 5)
              for distance in _four_jerk_distances(limits, rng)]
    one = LiftLimits(2.5, 1.0, 2.0)
    cases += [(limits, distance) for limits in (one, None, _NoQuick(), 8.0)
              for distance in (8, True, np.float64(8.0), _FloatSubclass(8.0), '8', None, 8.0)]
    compiled, python = kinematics.plan_journey, kinematics._plan_journey_python
    errors = 0
    for limits, distance in cases:
        outcome = _outcome(compiled, distance, limits)
        assert outcome == _outcome(python, distance, limits), (limits, distance)
        errors += outcome[0] == 'error'
    assert errors > 100
    for args, kwargs in [((8.0,), {}), ((), {}), ((8.0, one, 1), {}),
                         ((), {'distance': 8.0, 'limits': one}), ((8.0,), {'limits': one}),
                         ((8.0,), {'distance': 8.0}), ((8.0, one), {'other': 1})]:
        assert _outcome(compiled, *args, **kwargs) == _outcome(python, *args, **kwargs), (
            args, kwargs)
    assert _bits(compiled(limits=one, distance=8.0)) == _bits(python(8.0, one))


def test_plan_journey_is_the_same_with_the_python_quick_path(monkeypatch):
    limits = LiftLimits(2.5, 1.0, 2.0)
    distances = np.random.default_rng(7).uniform(-100.0, 100.0, 2_000).tolist()
    distances += [8.0, -8.0, 7.5, 8, np.float64(8.0), 1.0, 0.0]
    with_compiled = [_bits(kinematics.plan_journey(d, limits)) for d in distances]
    monkeypatch.setattr(kinematics, '_rest_journey', kinematics._rest_journey_python)
    assert [_bits(kinematics._plan_journey_python(d, limits))
            for d in distances] == with_compiled
    # The paper's example, through the quick path (condition A).
    assert kinematics.plan_journey(8.0, limits).switch_times.tolist() == pytest.approx(
        [0.5, 2.5, 3.0, 3.2, 3.7, 5.7, 6.2], abs=1e-12)


class _FloatSubclass(float):
    """A float that is not exactly a float: the quick path leaves it to the full path."""


class _NoQuick:
    """Limits-like object without the quick tuple."""


class _WrongQuick:
    """An object whose quick tuple has the wrong length or item types."""

    def __init__(self, quick):
        self._quick_full_speed = quick


class _Raising:
    """An object whose attributes raise something other than AttributeError."""

    def __getattr__(self, name):
        raise RuntimeError(f'no {name} here')


@pytest.mark.parametrize('distance', [8, True, np.float64(8.0), _FloatSubclass(8.0), '8', None])
def test_a_distance_that_is_not_exactly_a_float_is_declined(distance):
    limits = LiftLimits(2.5, 1.0, 2.0)
    assert QUICK(Journey, distance, limits) is None
    assert TWIN(Journey, distance, limits) is None


@pytest.mark.parametrize('limits', [
    None, _NoQuick(), _WrongQuick((1.0,) * 7), _WrongQuick([1.0] * 8), _WrongQuick((1.0,) * 9),
])
def test_limits_without_a_quick_tuple_are_declined(limits):
    assert QUICK(Journey, 8.0, limits) is None
    assert TWIN(Journey, 8.0, limits) is None


def test_compiled_quick_path_reads_only_floats():
    """A quick tuple with an int where a float is read is declined, not misread as a double.

    (LiftLimits only ever stores floats there; the Python twin, which does not read raw
    doubles, has no such check.)
    """
    for position in (0, 1, 2, 3, 5, 6, 7):
        quick = [1.0, 100.0, 1.0, 1.0, 'A', 1.0, 1.0, 1.0]
        quick[position] = 1
        assert QUICK(Journey, 8.0, _WrongQuick(tuple(quick))) is None, position
    # Every item in its place: a swap of two would show in the journey's fields.
    valid = _WrongQuick((1.0, 100.0, 0.5, 4.0, 'A', 0.25, 0.75, 3.0))
    journey = QUICK(Journey, 8.0, valid)
    assert _bits(journey) == _bits(TWIN(Journey, 8.0, valid))
    assert tuple(journey)[2:] == ('A', 0.25, 0.75, (8.0 - 0.5) / 4.0, 3.0, 4.0)


def test_an_error_other_than_attribute_error_propagates():
    with pytest.raises(RuntimeError, match='no _quick_full_speed here'):
        QUICK(Journey, 8.0, _Raising())
    with pytest.raises(RuntimeError, match='no _quick_full_speed here'):
        TWIN(Journey, 8.0, _Raising())


@pytest.mark.parametrize('args, message', [
    ((Journey, 8.0), r'takes 3 arguments \(2 given\)'),
    ((Journey, 8.0, LiftLimits(2.5, 1.0, 2.0), None), r'takes 3 arguments \(4 given\)'),
    ((list, 8.0, LiftLimits(2.5, 1.0, 2.0)), 'journey_type must be a subclass of tuple'),
    ((None, 8.0, LiftLimits(2.5, 1.0, 2.0)), 'journey_type must be a subclass of tuple'),
    # A tuple of another layout, which tuple.__new__ refuses too (made here, it would crash
    # the interpreter when freed).
    ((time.struct_time, 8.0, LiftLimits(2.5, 1.0, 2.0)), 'is not safe'),
    ((os.stat_result, 8.0, LiftLimits(2.5, 1.0, 2.0)), 'is not safe'),
])
def test_compiled_quick_path_refuses_wrong_arguments(args, message):
    with pytest.raises(TypeError, match=message):
        QUICK(*args)


def test_compiled_quick_path_keeps_reference_counts():
    """A leak or a missing reference shows as a changed count after many journeys."""
    limits = LiftLimits(2.5, 1.0, 2.0)
    distance = 8.0
    quick = limits._quick_full_speed
    # (The condition string is left out: interned strings are immortal from Python 3.12.)
    watched = [limits, distance, quick, *quick[:4], *quick[5:]]
    before = [sys.getrefcount(value) for value in watched]
    journeys = [QUICK(Journey, distance, limits) for _ in range(1_000)]
    during = [sys.getrefcount(value) for value in watched]
    # Each journey holds limits, distance, the velocity and the three speed-up figures, but
    # not the quick tuple, its range bounds or its speed-change distance.
    held = [1, 1, 0, 0, 0, 0, 1, 1, 1, 1]
    assert [after - start for start, after in zip(before, during)] == [
        1_000 * count for count in held]
    # Its new cruise time is held by the journey alone (and by getrefcount's argument).
    assert {sys.getrefcount(journey.cruise_time) for journey in journeys} == {2}
    del journeys
    assert [sys.getrefcount(value) for value in watched] == before
    declined = [QUICK(Journey, 1.0, limits) for _ in range(1_000)]  # condition B: None
    assert all(value is None for value in declined)
    assert [sys.getrefcount(value) for value in watched] == before


def test_compiled_quick_path_keeps_reference_counts_when_it_declines():
    wrong = (1.0, 100.0, 1.0, 1.0, 'A', 1, 1.0, 1.0)  # an int where a float is read
    limits = _WrongQuick(wrong)
    before = sys.getrefcount(wrong), sys.getrefcount(limits)
    assert [QUICK(Journey, 8.0, limits) for _ in range(1_000)] == [None] * 1_000
    assert (sys.getrefcount(wrong), sys.getrefcount(limits)) == before


# The four-jerk quick path: _quick_plan.four_jerk_journey and its Python twin.
QUICK_FOUR = _compiled('four_jerk_journey')
TWIN_FOUR = kinematics._four_jerk_journey_python


def _four_bits(journey):
    """Every field of a FourJerkJourney (or None), floats as hex, phase times included."""
    if journey is None:
        return None
    assert type(journey) is FourJerkJourney and type(journey.phase_times) is tuple
    assert hash(journey) == hash(tuple(journey))
    return tuple(tuple(t.hex() for t in value) if type(value) is tuple else
                 value.hex() if type(value) is float else value for value in journey)


def _four_jerk_limit_sets(count, seed):
    """Random four-jerk limit sets over wide scales (jerks, a and b apart)."""
    rng = np.random.default_rng(seed)
    sets = [LiftLimits(1.6, 0.6, 1.4, jerk_start=0.5, jerk_stop=0.8, max_deceleration=0.5)]
    for v, a, j, j1, j4, b in 10.0 ** rng.uniform(-2.0, 2.0, (count, 6)):
        sets.append(LiftLimits(float(v), float(a), float(j), jerk_start=float(j1),
                               jerk_stop=float(j4), max_deceleration=float(b)))
    return sets


def _four_jerk_distances(limits, rng):
    """Distances around every edge of the four-jerk quick path and every threshold, both signs."""
    quick = limits._quick_four_jerks
    near = []
    for edge in (quick[0], quick[1], quick[14], quick[15]):
        below = above = edge
        for _ in range(3):
            below, above = math.nextafter(below, -math.inf), math.nextafter(above, math.inf)
            near += [below, above]
        near.append(edge)
    with np.errstate(over='ignore'):
        random = (quick[0] * 10.0 ** rng.uniform(-3.0, 6.0, 200)).tolist()
    specials = [0.0, math.ulp(0.0), 1e-300, 1e300, sys.float_info.max, math.inf, math.nan]
    values = near + random + specials
    return values + [-value for value in values]


@pytest.mark.parametrize('seed', range(2))
def test_four_jerk_quick_paths_agree_with_each_other_and_the_full_path(seed):
    """Compiled, Python twin and full path: the same FourJerkJourney to the bit, or None."""
    rng = np.random.default_rng(300 + seed)
    taken = declined = 0
    for limits in _four_jerk_limit_sets(50, seed):
        assert limits._quick_full_speed is None and QUICK(Journey, 8.0, limits) is None
        longest = limits._quick_four_jerks[1]
        for distance in _four_jerk_distances(limits, rng):
            journey = QUICK_FOUR(FourJerkJourney, distance, limits)
            assert _four_bits(journey) == _four_bits(TWIN_FOUR(FourJerkJourney, distance,
                                                               limits)), (limits, distance)
            assert (journey is not None) == (abs(distance) <= longest)
            if journey is None:
                declined += 1
                continue
            taken += 1
            assert journey.distance is distance and journey.limits is limits
            assert _four_bits(journey) == _four_bits(kinematics._plan_any(distance, limits))
    assert taken > 20_000 and declined > 500, (taken, declined)


def test_four_jerk_quick_path_declines_one_jerk_limits_and_other_inputs():
    """One-jerk limits, a distance not exactly a float, or no quick tuple: None from both."""
    four = _four_jerk_limit_sets(1, 0)[0]
    for function in (QUICK_FOUR, TWIN_FOUR):
        assert function(FourJerkJourney, 8.0, LiftLimits(2.5, 1.0, 2.0)) is None
        for distance in (8, True, np.float64(8.0), _FloatSubclass(8.0), '8', None):
            assert function(FourJerkJourney, distance, four) is None
        assert function(FourJerkJourney, 8.0, _NoQuick()) is None
    # An int where a float is read is declined: the full-speed items at full speed (8 m),
    # the template's below it (1 m), where they are read.
    for position in (*range(4), *range(5, 13), *range(14, 37)):
        quick = list(four._quick_four_jerks)
        quick[position] = 1
        holder = _NoQuick()
        holder._quick_four_jerks = tuple(quick)
        assert QUICK_FOUR(FourJerkJourney, 8.0 if position < 13 else 1.0, holder) is None, (
            position)
    with pytest.raises(RuntimeError, match='no _quick_four_jerks here'):
        QUICK_FOUR(FourJerkJourney, 8.0, _Raising())
    with pytest.raises(TypeError, match='journey_type must be a subclass of tuple'):
        QUICK_FOUR(list, 8.0, four)


def test_four_jerk_quick_path_keeps_reference_counts():
    """The journey holds its fields and a new phase tuple of its own; nothing leaks."""
    limits = _four_jerk_limit_sets(1, 0)[0]
    distance = 20.0
    quick = limits._quick_four_jerks
    # Each object once (equal constants can be one float object), strings left out.
    watched = list({id(value): value for value in (limits, distance, quick, *quick[:4],
                                                   *quick[5:13], *quick[14:37])}.values())
    # What each journey holds: limits, distance, v, the two peaks, T1, T2, T3, T5, T6, T7.
    held = [limits, distance, quick[3], quick[11], quick[12], *quick[5:11]]
    before = [sys.getrefcount(value) for value in watched]
    journeys = [QUICK_FOUR(FourJerkJourney, distance, limits) for _ in range(1_000)]
    during = [sys.getrefcount(value) for value in watched]
    assert [after - start for start, after in zip(before, during)] == [
        1_000 * sum(item is value for item in held) for value in watched]
    assert {sys.getrefcount(journey.phase_times) for journey in journeys} == {2}
    assert {sys.getrefcount(journey.phase_times[3]) for journey in journeys} == {2}
    del journeys
    assert [sys.getrefcount(value) for value in watched] == before
    short = [QUICK_FOUR(FourJerkJourney, d, limits) for d in (0.1, 0.5, 2.0) * 300]
    assert {journey.case for journey in short} == {'both ramps', 'mixed', 'both flat'}
    assert {sys.getrefcount(journey.phase_times) for journey in short} == {2}
    assert {sys.getrefcount(journey.peak_velocity) for journey in short} == {2}
    del short
    assert [sys.getrefcount(value) for value in watched] == before


def test_four_jerk_plan_journey_is_the_same_with_the_python_quick_path(monkeypatch):
    """Every case, its thresholds and a float step either side: plan_journey to the bit."""
    rng = np.random.default_rng(8)
    cases = [(limits, distance) for limits in _four_jerk_limit_sets(20, 3)
             for distance in _four_jerk_distances(limits, rng)]
    with_compiled = [_outcome(kinematics.plan_journey, d, limits) for limits, d in cases]
    monkeypatch.setattr(kinematics, '_rest_journey', kinematics._rest_journey_python)
    assert [_outcome(kinematics._plan_journey_python, d, limits)
            for limits, d in cases] == with_compiled
    assert {outcome[1][-1] for outcome in with_compiled if outcome[0] == 'ok'} == {
        'full speed', 'both flat', 'mixed', 'both ramps'}
    assert sum(outcome[0] == 'error' for outcome in with_compiled) > 50  # NaN, inf, overlong


# plan_journey's one call into both quick paths: _quick_plan.rest_journey and its twin.
REST_TWIN = kinematics._rest_journey_python

REST = _compiled('rest_journey')


def _rest_bits(journey):
    """_bits of a Journey, _four_bits of a FourJerkJourney, None of None."""
    return _four_bits(journey) if type(journey) is FourJerkJourney else _bits(journey)


@pytest.mark.parametrize('seed', range(2))
def test_rest_journey_is_both_quick_paths_in_turn_to_the_bit(seed):
    """One jerk and four, every threshold and a float step either side, both signs."""
    rng = np.random.default_rng(400 + seed)
    cases = [(limits, distance) for limits in _limit_sets(20, seed)
             for distance in _distances(limits, rng)]
    cases += [(limits, distance) for limits in _four_jerk_limit_sets(20, seed)
              for distance in _four_jerk_distances(limits, rng)]
    kinds = set()
    for limits, distance in cases:
        journey = REST(Journey, FourJerkJourney, distance, limits)
        expected = QUICK(Journey, distance, limits)
        if expected is None:
            expected = QUICK_FOUR(FourJerkJourney, distance, limits)
        assert _rest_bits(journey) == _rest_bits(expected), (limits, distance)
        assert _rest_bits(journey) == _rest_bits(REST_TWIN(Journey, FourJerkJourney, distance,
                                                           limits)), (limits, distance)
        kinds.add(type(journey).__name__ if journey is None or type(journey) is Journey
                  else journey.case)
    assert kinds == {'NoneType', 'Journey', 'full speed', 'both flat', 'mixed', 'both ramps'}


def test_four_jerk_quick_path_shares_the_full_speed_floats_it_repeats():
    """Below full speed a phase equal to the full-speed journey's holds that very float."""
    limits = _four_jerk_limit_sets(1, 0)[0]
    both_flat, full = limits._template.both_flat_from, limits._quick_four_jerks
    journey = REST(Journey, FourJerkJourney, both_flat, limits)
    assert journey.case == 'both flat'
    for i in (0, 2, 4, 6):  # the rise and fall of each flat half: its full-speed ones
        assert journey.phase_times[i] is full[(5, 6, 7, None, 8, 9, 10)[i]]
    assert journey.peak_acceleration is full[11] and journey.peak_deceleration is full[12]
    ramps = REST(Journey, FourJerkJourney, 1e-3, limits)
    assert ramps.phase_times[1] is ramps.phase_times[3] is ramps.phase_times[5]
    assert ramps.phase_times[3].hex() == '0x0.0p+0'


class _FuzzQuick:
    """A limits-like object with given quick tuples (or none)."""

    def __init__(self, one, four):
        if one is not None:
            self._quick_full_speed = one
        if four is not None:
            self._quick_four_jerks = four


def _outcome(function, *args, **kwargs):
    """('ok', bits) of a call's result, or ('error', type, message) of what it raised."""
    try:
        return 'ok', _rest_bits(function(*args, **kwargs))
    except Exception as error:  # noqa: BLE001 - the fuzz compares whatever is raised
        return 'error', type(error), str(error)


def test_rest_journey_fuzz_never_crashes_and_matches_both_quick_paths():
    """Random and adversarial arguments: rest_journey does what the two calls in turn do."""
    rng = np.random.default_rng(9)
    one, four = LiftLimits(2.5, 1.0, 2.0), _four_jerk_limit_sets(1, 0)[0]
    pool = [0.0, -0.0, 1.0, -1.0, 8.0, math.inf, -math.inf, math.nan, 1e308, 5e-324, 1, True,
            None, 'A', (), [], object(), np.float64(2.0), _FloatSubclass(3.0)]
    limits_pool = [one, four, None, _NoQuick(), _Raising(), object(), 8.0]
    for _ in range(3_000):
        size = int(rng.choice([0, 1, 7, 8, 9, 13, 14, 36, 37, 42, 43]))
        base = list((four if rng.random() < 0.5 else one)._quick_four_jerks or
                    four._quick_four_jerks)
        items = [base[i] if i < len(base) and rng.random() < 0.8 else
                 pool[int(rng.integers(len(pool)))] for i in range(size)]
        quick = tuple(items) if rng.random() < 0.9 else items
        choice = rng.random()
        limits = (_FuzzQuick(quick[:8] if choice < 0.3 else None, quick) if choice < 0.7
                  else limits_pool[int(rng.integers(len(limits_pool)))])
        distance = (pool[int(rng.integers(len(pool)))] if rng.random() < 0.5
                    else float(rng.uniform(-20.0, 20.0)))
        types = [(Journey, FourJerkJourney), (Journey, FourJerkJourney), (list, FourJerkJourney),
                 (Journey, None), (time.struct_time, FourJerkJourney)][int(rng.integers(5))]
        compiled = _outcome(REST, *types, distance, limits)
        first = _outcome(QUICK, types[0], distance, limits)
        expected = (first if first[0] == 'error' or first[1] is not None
                    else _outcome(QUICK_FOUR, types[1], distance, limits))
        assert compiled == expected, (types, distance, quick)
    for args in [(), (Journey, FourJerkJourney, 8.0), (Journey, FourJerkJourney, 8.0, one, 1)]:
        with pytest.raises(TypeError, match=rf'rest_journey takes 4 arguments \({len(args)} '
                                            r'given\)'):
            REST(*args)


def test_rest_journey_keeps_reference_counts():
    """Many journeys of each case made and dropped: every held object's count as before."""
    four = _four_jerk_limit_sets(1, 0)[0]
    one = LiftLimits(2.5, 1.0, 2.0)
    watched = [four, one, *{id(v): v for v in four._quick_four_jerks[:37]
                            if type(v) is float}.values(),
               *{id(v): v for v in one._quick_full_speed if type(v) is float}.values()]
    before = [sys.getrefcount(value) for value in watched]
    for distance in (0.0, 1e-3, 0.3, 2.0, 20.0, -20.0, math.nan, 1e300):
        for limits in (four, one):
            journeys = [REST(Journey, FourJerkJourney, distance, limits) for _ in range(300)]
            del journeys
    del limits
    assert [sys.getrefcount(value) for value in watched] == before


def test_compiled_plan_journey_fuzz_matches_the_python_one():
    """Random argument counts, types and keywords: the same outcome, never a crash."""
    rng = np.random.default_rng(12)
    compiled, python = kinematics.plan_journey, kinematics._plan_journey_python
    pool = [8.0, -0.3, 0.0, math.nan, math.inf, 1e308, 8, None, 'x', np.float64(2.0),
            _FloatSubclass(1.0), LiftLimits(2.5, 1.0, 2.0), _four_jerk_limit_sets(1, 0)[0],
            _NoQuick(), _Raising(), _WrongQuick((1.0,) * 8)]
    for _ in range(2_000):
        args = [pool[int(i)] for i in rng.integers(len(pool), size=int(rng.integers(4)))]
        names = [name for name in ('distance', 'limits', 'other') if rng.random() < 0.2]
        kwargs = {name: pool[int(rng.integers(len(pool)))] for name in names}
        assert _outcome(compiled, *args, **kwargs) == _outcome(python, *args, **kwargs), (
            args, kwargs)


@pytest.mark.parametrize('args, error, message', [
    ((Journey, FourJerkJourney), TypeError, r'takes 3 arguments \(2 given\)'),
    ((list, FourJerkJourney, print), TypeError, 'journey_type must be a subclass of tuple'),
    ((Journey, time.struct_time, print), TypeError, 'is not safe'),
    ((Journey, FourJerkJourney, 'not callable'), TypeError, 'reference must be callable'),
])
def test_bind_plan_journey_refuses_wrong_arguments_and_keeps_its_binding(args, error, message):
    with pytest.raises(error, match=message):
        _compiled('bind_plan_journey')(*args)
    limits = LiftLimits(2.5, 1.0, 2.0)
    assert _bits(kinematics.plan_journey(1.0, limits)) == _bits(
        kinematics._plan_journey_python(1.0, limits))
