"""arrival_times compiled: ``_quick_arrival.arrivals`` and the numpy reference agree to the bit.

``arrival.arrival_times`` (the compiled loop when the extension is built) must return the
same durations, lowest and highest positions (compared as int64 bit patterns) and shaft
flags as ``arrival._arrival_times_python`` for every case: states of every kind (inside the
limits, taken from running journeys and motions at random times and at their switch times,
reversing, on the edge and a few ulps beyond it, at rest, vn at its rounding threshold),
targets at random floors, at the stopping point and the 1e-12 threshold around it +-ulps, at
each point along the family +-ulps (both frames), at the journey conditions' distances from
rest +-ulps, far away; shaft bounds at the flag threshold +-ulps; every layout of the arrays
(broadcast either way, strided, 0-d, empty). Bad input raises the reference's error, the
same message. The C entry point also takes any arrays it is given: a fuzz of random and
adversarial arguments checks it never crashes and refuses with TypeError, ValueError or
BufferError (or declines a case with -1, for the reference to decide).
"""

import math
import subprocess
import sys

import numpy as np
import pytest
from support.adversarial import adversarial_argument
from support.constants import PAPER_LIMITS
from support.gil import assert_runs_without_the_gil
from support.motion_cases import (
    edge_states, edge_velocity, interior_states, journey_states, motion_states, random_limits,
    threshold_bound)

from lift_kinematics import LiftLimits, MotionState, stopping_position
from lift_kinematics.plan import arrival
from lift_kinematics.plan.profile import (
    EDGE_RTOL, family_constants_array, planning_limits_array, TARGET_RTOL)


def _compiled_arrivals():
    """Return _quick_arrival.arrivals; fail (not skip) if it was not built."""
    try:
        from lift_kinematics.plan._quick_arrival import arrivals
    except ImportError as error:
        pytest.fail(f'lift_kinematics.plan._quick_arrival is not built ({error}): run '
                    'tools/setup.sh')
    return arrivals


ARRIVALS = _compiled_arrivals()


def _compiled_status(states, targets, limits):
    """Return what the C entry point returns for these inputs (-1: the reference decides)."""
    fields = [np.asarray(x, dtype=np.float64) for x in (*states, targets)]
    out = np.empty((3, *np.broadcast(*fields).shape))
    return ARRIVALS(*fields, arrival._limit_items(limits), out)


def assert_same(states, targets, limits, shaft=None):
    """Assert arrival_times equals the reference to the bit, or raises its error.

    :return: the number of cases the compiled loop computed (0 if it declined them)
    """
    try:
        expected = arrival._arrival_times_python(states, targets, limits, shaft)
    except (TypeError, ValueError) as error:
        with pytest.raises(type(error)) as raised:
            arrival.arrival_times(states, targets, limits, shaft)
        assert str(raised.value) == str(error)
        return 0
    got = arrival.arrival_times(states, targets, limits, shaft)
    for name in ('duration', 'lowest', 'highest'):
        want, have = getattr(expected, name), getattr(got, name)
        assert type(have) is np.ndarray and have.dtype == np.float64
        assert have.shape == want.shape, name
        assert np.array_equal(have.view(np.int64), want.view(np.int64)), (
            name, np.argwhere(have.view(np.int64) != want.view(np.int64))[:5])
    assert got.leaves_shaft.dtype == bool
    assert np.array_equal(got.leaves_shaft, expected.leaves_shaft)
    return expected.duration.size if _compiled_status(states, targets, limits) >= 0 else 0


def ulps(value, steps=(1, 2, 4)):
    """Return value and its neighbours steps float steps away, both ways."""
    around = [value]
    for step in steps:
        up = down = value
        for _ in range(step):
            up, down = np.nextafter(up, math.inf), np.nextafter(down, -math.inf)
        around += [float(up), float(down)]
    return around


def group_limits(rng):
    """One limit set: the paper's, random, slow (a^2 > v j), or scaled by decades."""
    draw = rng.random()
    if draw < 0.15:
        return PAPER_LIMITS
    if draw < 0.3:
        v = rng.uniform(0.1, 1.0)
        return LiftLimits(v, rng.uniform(1.2, 2.5) * math.sqrt(v), rng.uniform(0.1, 1.0))
    if draw < 0.4:
        scale = 10.0 ** rng.uniform(-3.0, 3.0)
        return LiftLimits(*(scale * rng.uniform(0.1, high) for high in (10.0, 2.5, 4.0)))
    return random_limits(rng)


def group_states(rng, limits):
    """States of every kind for one limit set (a list of MotionStates of floats)."""
    v, a, j = limits.max_velocity, limits.max_acceleration, limits.max_jerk
    states = (interior_states(rng, limits, 12)
              + [x[0] for x in journey_states(rng, limits, 8)]
              + [x[0] for x in motion_states(rng, limits, 8)]
              + [x[0] for x in motion_states(rng, limits, 8)]
              + edge_states(rng, limits, 6))
    # Over the limits by rounding (accepted within EDGE_RTOL) and on vn's edge, +-ulps.
    a0 = min(a, math.sqrt(v * j))
    for value in ulps(edge_velocity(limits, a0), (1, 3)):
        states.append(MotionState(rng.uniform(-20.0, 20.0), value, a0))
    for value in ulps(v, (1, 3)) + ulps(-v, (1,)):
        states.append(MotionState(rng.uniform(-20.0, 20.0), value, 0.0))
    for value in ulps(a, (1, 3)):
        states.append(MotionState(rng.uniform(-20.0, 20.0), -a * a / (2.0 * j) + 0.5 * v,
                                  value))
    # vn = v0 + a0|a0|/(2j) at its rounding threshold to 0: the last jerk phase of a stop.
    a0 = float(rng.uniform(0.1, 1.0) * a)
    v_edge = -0.5 * a0 * a0 / j
    scale = EDGE_RTOL * (abs(v_edge) + 0.5 * a0 * a0 / j)
    for value in ulps(v_edge + scale, (1, 2)) + ulps(v_edge - scale, (1,)) + ulps(v_edge):
        states.append(MotionState(rng.uniform(-20.0, 20.0), value, a0))
    # At rest, at a floor or anywhere; signed zeros.
    states += [MotionState(float(rng.choice([0.0, 3.5, 7.0])), 0.0, 0.0),
               MotionState(rng.uniform(-50.0, 50.0), 0.0, 0.0), MotionState(-0.0, -0.0, 0.0),
               MotionState(0.0, 0.0, -0.0), MotionState(-0.0, 0.0, rng.uniform(0.0, a)),
               MotionState(0.0, -0.0, -a)]
    return states


def state_targets(rng, state, limits):
    """Targets for one state: floors, the stopping point and its threshold +-ulps, far."""
    p0 = state.position
    floors = np.arange(int(rng.integers(2, 16))) * rng.uniform(2.5, 4.5) + rng.uniform(-30, 0)
    targets = floors.tolist() + [p0, -p0, p0 + 1e4 * limits.max_velocity, p0 - 3e3]
    try:
        stop = float(stopping_position(state, limits))
    except ValueError:  # beyond the limits: refused, and the targets do not matter
        return targets
    targets += ulps(stop)
    reach = abs(stop - p0)
    for side in (1.0, -1.0):  # |distance - reach| <= TARGET_RTOL * max(|p0|, |target|, reach)
        edge = stop + side * TARGET_RTOL * max(abs(p0), abs(stop), reach)
        targets += ulps(edge, (1, 2))
    targets += [stop + side * 10.0 ** rng.uniform(-9.0, 1.0) for side in (1.0, -1.0)]
    return targets


def test_random_cases_equal_the_reference_to_the_bit():
    """Every kind of state against every kind of target; all states at once, then one by one.

    The compiled loop takes a whole call or none: a journey from rest of less than some
    1e-307 m (an ulp of a stopping point at 0) is declined, and the reference takes its call.
    """
    rng = np.random.default_rng(20261225)
    compiled = total = 0
    for _ in range(120):
        limits = group_limits(rng)
        states = group_states(rng, limits)
        floors = np.arange(12) * rng.uniform(2.5, 4.5) + rng.uniform(-30.0, 0.0)
        fields = MotionState(*(np.array(c)[:, None] for c in zip(*states)))
        compiled += assert_same(fields, floors, limits)
        total += len(states) * floors.size
        for state in states:
            row = state_targets(rng, state, limits)
            compiled += assert_same(state, np.array(row), limits)
            total += len(row)
    assert compiled >= 0.8 * total, (compiled, total)  # the compiled loop took most calls


def family_point_targets(state, limits):
    """Targets at each point along the family of both frames (position 0), +-ulps."""
    v0, a0, j = state.velocity, state.acceleration, limits.max_jerk
    frames = np.array([v0, -v0]), np.array([a0, -a0])
    _, v, a = planning_limits_array(*frames, limits.max_velocity, limits.max_acceleration, j)
    vn, k = family_constants_array(*frames, j)
    count, table = arrival._points(*frames, v, a, j, vn, k)
    targets = []
    for row, sign in ((0, 1.0), (1, -1.0)):
        for column in range(row * arrival._POINTS, row * arrival._POINTS + count[row]):
            targets += ulps(sign * float(table[6, column]), (1, 2))
    return targets


def test_targets_at_the_points_along_the_family_equal_the_reference():
    """A target on a point (a limit starts or stops binding) or an ulp off it, both frames."""
    rng = np.random.default_rng(5)
    compiled = 0
    for _ in range(60):
        limits = group_limits(rng)
        for state in group_states(rng, limits)[:40]:
            state = state._replace(position=0.0)
            try:
                targets = family_point_targets(state, limits)
            except ValueError:
                continue
            compiled += assert_same(state, np.array(targets), limits)
    assert compiled >= 10000


def test_journeys_from_rest_at_the_conditions_edges_equal_the_reference():
    """From rest: distances at full speed and full acceleration +-ulps, tiny, 0, both ways."""
    rng = np.random.default_rng(17)
    for _ in range(40):
        limits = group_limits(rng)
        distances = [0.0, 5e-324, 1e-300, 1e-10, float(rng.uniform(0.0, 1e3))]
        for edge in (limits.full_speed_distance, limits.full_acceleration_distance):
            distances += ulps(edge, (1, 2, 8))
        distances += (np.array(distances) * rng.uniform(0.0, 1.0)).tolist()
        p0 = float(rng.uniform(-10.0, 10.0))
        targets = np.array([p0 + d for d in distances] + [p0 - d for d in distances])
        assert_same(MotionState(p0, 0.0, 0.0), targets, limits)
        assert_same(MotionState(0.0, 0.0, 0.0), np.array(distances) * -1.0, limits)


def test_layouts_equal_the_reference():
    """Broadcast either way, strided and Fortran-ordered arrays, lists, 0-d, 3-d, empty."""
    rng = np.random.default_rng(3)
    limits = PAPER_LIMITS
    states = group_states(rng, limits)
    p, v, a = (np.array(c) for c in zip(*states))
    floors = np.arange(12) * 3.5
    assert assert_same(MotionState(p[:, None], v[:, None], a[:, None]), floors, limits)
    assert assert_same(MotionState(p, v, a), floors[:, None], limits)  # state changes each case
    assert assert_same(MotionState(p[::2, None], v[::2, None], a[::2, None]), floors[::-3],
                       limits)
    grid = np.asfortranarray(np.add.outer(p, floors))
    assert assert_same(MotionState(p[:, None], v[:, None], a[:, None]), grid, limits)
    assert assert_same(MotionState(p[:, None, None], v[:, None, None], a[:, None, None]),
                       np.arange(6.0).reshape(2, 3), limits)
    assert assert_same(MotionState(1.0, 0.5, 0.0), 10.0, limits)
    assert assert_same(MotionState(2.0, 0.0, 0.0), 2.0, limits)
    assert assert_same(MotionState([1.0, 2.0], 0.0, 0.0), [[5.0], [6.0], [7.0]], limits)
    assert assert_same(MotionState(1, 1, 0), [3, 4], limits)  # whole numbers
    assert_same(MotionState(np.zeros(0), 0.0, 0.0), 1.0, limits)
    assert_same(MotionState(np.zeros((3, 1)), 0.5, 0.0), np.zeros((1, 0)), limits)


def test_shaft_flags_at_the_threshold_and_ulps_around_it_equal_the_reference():
    """Shaft bounds at each motion's extreme -+ SHAFT_SLACK_M, +-ulps; and random shafts."""
    rng = np.random.default_rng(29)
    flagged = set()
    for _ in range(20):
        limits = group_limits(rng)
        states = group_states(rng, limits)[:30]
        fields = MotionState(*(np.array(c)[:, None] for c in zip(*states)))
        targets = rng.uniform(-30.0, 30.0, 5)
        try:
            extremes = arrival._arrival_times_python(fields, targets, limits)
        except ValueError:
            continue
        for low in ulps(threshold_bound(float(extremes.lowest.min()), -1.0), (1, 2)):
            for high in ulps(threshold_bound(float(extremes.highest.max()), 1.0), (1, 2)):
                if low <= high:
                    assert_same(fields, targets, limits, shaft=(low, high))
                    flagged.update(arrival.arrival_times(fields, targets, limits,
                                                         shaft=(low, high)).leaves_shaft.ravel())
        assert_same(fields, targets, limits, shaft=(-10.0, 10.0))
    assert flagged == {True, False}


def test_four_jerk_limits_equal_the_reference():
    """Four-jerk limits: plan_move case by case, the same floats through arrival_times."""
    rng = np.random.default_rng(8)
    limits = LiftLimits(2.5, 1.0, 2.0, jerk_start=1.0, jerk_stop=1.5, max_deceleration=0.8)
    states = [MotionState(rng.uniform(-10.0, 10.0), 0.0, 0.0) for _ in range(3)] + [
        MotionState(1.0, 1.2, 0.3), MotionState(-4.0, -2.0, 0.5)]
    fields = MotionState(*(np.array(c)[:, None] for c in zip(*states)))
    assert_same(fields, np.arange(6) * 3.5 - 7.0, limits)
    assert_same(fields, np.arange(6) * 3.5 - 7.0, limits, shaft=(-8.0, 12.0))


@pytest.mark.parametrize('states, targets, limits, shaft', [
    (MotionState(np.array([[0.0], [math.nan]]), 0.5, 0.0), [1.0, 2.0], PAPER_LIMITS, None),
    (MotionState(0.0, np.array([0.5, math.inf]), 0.0), 1.0, PAPER_LIMITS, None),
    (MotionState(0.0, np.array([[0.5], [2.6]]), 0.0), [1.0, 4.0], PAPER_LIMITS, None),
    (MotionState(0.0, 0.0, np.array([0.5, -1.1])), 1.0, PAPER_LIMITS, None),
    (MotionState(0.0, 2.3, 0.9), 1.0, PAPER_LIMITS, None),
    (MotionState(0.0, 2.5 * (1.0 + 2e-12), 0.0), 1.0, PAPER_LIMITS, None),
    (MotionState(np.zeros((2, 1)), 0.0, 0.0), np.array([[1.0, 2.0], [3.0, math.nan]]),
     PAPER_LIMITS, None),
    (MotionState(0.0, 0.0, 0.0), math.inf, PAPER_LIMITS, None),
    (MotionState(-1e308, 1.0, 0.0), 1e308, PAPER_LIMITS, None),
    (MotionState(np.zeros(3), 0.0, 0.0), np.zeros(2), PAPER_LIMITS, None),
    (MotionState('high', 0.0, 0.0), 1.0, PAPER_LIMITS, None),
    (MotionState(None, 0.0, 0.0), 1.0, PAPER_LIMITS, None),
    (MotionState(0.0, 0.0, 0.0), 'far', PAPER_LIMITS, None),
    (MotionState(0.0, 0.0, 0.0), 10 ** 400, PAPER_LIMITS, None),
    (MotionState(0.0, 0.0, 0.0), 1e300, LiftLimits(1e-10, 1.0, 1.0), None),
    (MotionState(0.0, 1e-10, 0.0), 1e300, LiftLimits(1e-10, 1.0, 1.0), None),
    (MotionState(0.0, 0.0, 0.0), 1.0, PAPER_LIMITS, (math.nan, 1.0)),
    (MotionState(0.0, 0.0, 0.0), 1.0, PAPER_LIMITS, (2.0, 1.0)),
    (MotionState(0.0, 0.0, 0.0), 1.0, PAPER_LIMITS, (0.0,)),
    (MotionState(0.0, 0.0, 0.0), 1.0, PAPER_LIMITS, 'shaft'),
    (MotionState(math.nan, 0.0, 0.0), 1.0, PAPER_LIMITS, (2.0, 1.0)),  # the state first
    ((0.0, 0.0, 0.0), 1.0, PAPER_LIMITS, None),
    (MotionState(0.0, 0.0, 0.0), 1.0, (2.5, 1.0, 2.0), None),
    (MotionState(0.0, 0.0, 0.0), 1.0, None, None),
])
def test_bad_input_raises_the_reference_error(states, targets, limits, shaft):
    """Not finite, beyond the limits or float64, not broadcasting, wrong types: same errors."""
    with pytest.raises((TypeError, ValueError)):
        arrival._arrival_times_python(states, targets, limits, shaft)
    assert assert_same(states, targets, limits, shaft) == 0


def test_cases_the_reference_refuses_are_declined_by_the_compiled_loop():
    """The C entry point returns -1 (not an error) for what the reference refuses."""
    for states, target in ((MotionState(math.nan, 0.0, 0.0), 1.0),
                           (MotionState(0.0, 2.6, 0.0), 1.0),
                           (MotionState(0.0, 0.0, 0.0), math.inf),
                           (MotionState(-1e308, 1.0, 0.0), 1e308)):
        assert _compiled_status(states, target, PAPER_LIMITS) == -1
    assert _compiled_status(MotionState(0.0, 0.0, 0.0), 1e300, LiftLimits(1e-10, 1.0, 1.0)) == -1
    # A journey from rest so short that (d/2)/j is not a normal float (d < 1e-307 m here)
    # takes the reference's cube roots apart: declined, and the result is the reference's.
    assert _compiled_status(MotionState(0.0, 0.0, 0.0), 5e-308, PAPER_LIMITS) == -1
    assert _compiled_status(MotionState(0.0, 0.0, 0.0), 1e-300, PAPER_LIMITS) == 1
    assert arrival.arrival_times(MotionState(0.0, 0.0, 0.0), 5e-308, PAPER_LIMITS).duration > 0.0


def test_an_unbuilt_tree_runs_the_reference():
    """Without _quick_arrival (its import fails), arrival_times is the reference itself."""
    code = ("import sys\n"
            "sys.modules['lift_kinematics.plan._quick_arrival'] = None  # import fails\n"
            "from lift_kinematics.plan import arrival\n"
            "from lift_kinematics import LiftLimits, MotionState\n"
            "assert arrival._quick_arrival is None\n"
            "result = arrival.arrival_times(MotionState(0.0, 1.0, 0.0), [3.5, -3.5, 0.0],\n"
            "                               LiftLimits(2.5, 1.0, 2.0))\n"
            "print(repr(result.duration.tolist()))\n")
    printed = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                             check=True, timeout=120).stdout
    expected = arrival._arrival_times_python(MotionState(0.0, 1.0, 0.0), [3.5, -3.5, 0.0],
                                             PAPER_LIMITS).duration.tolist()
    assert printed.strip() == repr(expected)


def _adversarial(rng):
    """Return an argument for _quick_arrival.arrivals: any shape, dtype, order, or none."""
    return adversarial_argument(rng, [0, 1, 2, 3, 12, 100], extra=(
        lambda rng, size: rng.normal(size=(3, size)),
        lambda rng, size: tuple(float(x) for x in rng.choice(
            [math.nan, -1.0, 0.0, 1e-300, 2.0, 1e300], size=int(rng.choice([3, 10, 10])))),
        lambda rng, size: rng.normal(size=(size, 1)) * 10.0 ** rng.uniform(-3.0, 3.0),
        lambda rng, size: np.empty((3, size, size))))


def test_fuzz_compiled_arrivals_never_crashes():
    """Random and adversarial arguments: an error, a decline (-1), or results written."""
    rng = np.random.default_rng(11)
    outcomes = set()
    for _ in range(20000):
        n = int(rng.integers(0, 8))
        args = [_adversarial(rng) for _ in range(n)]
        if n == 6 and rng.random() < 0.6:  # mostly valid: float64 fields, limits, an out
            cases = int(rng.integers(0, 40))
            args[:4] = [rng.normal(size=(cases, 1)), rng.uniform(-3.0, 3.0, (cases, 1)),
                        rng.uniform(-1.2, 1.2, 1), rng.normal(size=3) * 10.0]
            if rng.random() < 0.7:
                args[4] = arrival._limit_items(group_limits(rng))
            if rng.random() < 0.7:
                args[5] = np.empty((3, cases, 3))
        try:
            with np.errstate(all='ignore'):
                result = ARRIVALS(*args)
        except (TypeError, ValueError, BufferError) as error:
            outcomes.add(type(error).__name__)
        else:
            assert isinstance(result, int) and result >= -1
            outcomes.add('declined' if result < 0 else 'written')
    assert outcomes == {'TypeError', 'ValueError', 'BufferError', 'declined', 'written'}


def test_fuzz_valid_arrays_equal_the_reference():
    """Random float64 states (some beyond the limits) and targets: the reference's floats."""
    rng = np.random.default_rng(12)
    compiled = 0
    for _ in range(300):
        limits = group_limits(rng)
        v, a = limits.max_velocity, limits.max_acceleration
        cars = int(rng.integers(1, 30))
        fields = MotionState(rng.uniform(-50.0, 50.0, (cars, 1)),
                             rng.uniform(-1.05 * v, 1.05 * v, (cars, 1)),
                             rng.uniform(-1.05 * a, 1.05 * a, (cars, 1)))
        compiled += assert_same(fields, rng.uniform(-60.0, 60.0, int(rng.integers(1, 15))),
                                limits)
    assert compiled > 0


@pytest.mark.parametrize('args, error, message', [
    ((), TypeError, 'arrivals expected 6 arguments, got 0'),
    ((np.zeros(1),) * 4 + ((1.0,) * 3, np.zeros((3, 1))), TypeError, 'tuple of 10 floats'),
    ((np.zeros(1),) * 4 + ((1,) * 10, np.zeros((3, 1))), TypeError, 'tuple of 10 floats'),
    ((np.zeros(1, np.float32),) + (np.zeros(1),) * 3 + ((1.0,) * 10, np.zeros((3, 1))),
     TypeError, 'position must hold float64'),
    ((np.zeros(1),) * 4 + ((1.0,) * 10, np.zeros((3, 1), np.float32)), TypeError,
     'out must hold float64'),
    ((np.zeros(1),) * 4 + ((1.0,) * 10, np.zeros((2, 1))), ValueError, 'shape'),
    ((np.zeros(2),) + (np.zeros(1),) * 3 + ((1.0,) * 10, np.zeros((3, 3))), ValueError,
     'position does not broadcast'),
    ((np.zeros(1),) * 3 + (np.zeros((1, 1)),) + ((1.0,) * 10, np.zeros((3, 1))), ValueError,
     'target has more dimensions'),
])
def test_compiled_arrivals_refuses_wrong_arguments(args, error, message):
    """Wrong counts, limits, dtypes and shapes: TypeError or ValueError saying which."""
    with pytest.raises(error, match=message):
        ARRIVALS(*args)
    readonly = np.zeros((3, 1))
    readonly.flags.writeable = False
    with pytest.raises((BufferError, ValueError)):
        ARRIVALS(*(np.zeros(1),) * 4, (1.0,) * 10, readonly)
    with pytest.raises((BufferError, ValueError)):
        ARRIVALS(*(np.zeros(1),) * 4, (1.0,) * 10, np.zeros((6, 1))[::2])  # not C-contiguous


def test_big_inputs_run_without_the_gil():
    """Another thread runs while one call computes a million cases (1,000 x 1,000)."""
    rng = np.random.default_rng(2)
    states = MotionState(rng.uniform(0.0, 40.0, (1000, 1)), rng.uniform(-2.0, 2.0, (1000, 1)),
                         rng.uniform(-0.5, 0.5, (1000, 1)))
    targets = np.linspace(0.0, 40.0, 1000)
    fields = [np.asarray(x, dtype=np.float64) for x in (*states, targets)]
    out = np.empty((3, 1000, 1000))
    limits = arrival._limit_items(PAPER_LIMITS)
    assert assert_runs_without_the_gil(lambda: ARRIVALS(*fields, limits, out)) == 0
    expected = arrival._arrival_times_python(states, targets[:50], PAPER_LIMITS)
    assert np.array_equal(out[0, :, :50].view(np.int64), expected.duration.view(np.int64))
