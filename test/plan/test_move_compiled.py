"""plan_move's scalar core compiled: ``_quick_plan`` and the Python references agree to the bit.

``_quick_plan.move_phases``, ``stop_phases`` and ``solve_piece`` (what plan_move, plan_stop
and arrival_times call when the extension is built) must return what
``move._move_phases_python``, ``move._stop_phases_python`` and ``move._solve_piece_python``
return, compared as int64 bit patterns: random limits; states at rest, inside the limits, on
running journeys and motions, on the edge of the limits (|v0| = v, |a0| = a,
v0 + a0|a0|/(2j) = +-v, vn = 0, k = a^2, a1 reaching a at the cruise) and +-ulps of each, and
beyond them by rounding (over-speed within 1e-12); targets at the stopping point and +-ulps,
at the edge of its 1e-12 window, behind it (reversal) and ahead. The errors of plan_move and
plan_stop for bad input are the Python path's, and a fuzz of the C entry points with random
and adversarial arguments checks they never crash and return or raise what the references do.
"""

import itertools
import math
import subprocess
import sys

import numpy as np
import pytest
from support.motion_bits import bits as _bits, motion_bits as _motion_bits, steps as _steps
from support.motion_cases import (edge_states, interior_states, journey_states,
                                  motion_states, random_limits)

from lift_kinematics import LiftLimits, MotionState, plan_move, plan_stop
import lift_kinematics.plan.arrival
from lift_kinematics.plan import four_jerk_moves, move
from lift_kinematics.plan.profile import TARGET_RTOL


def _compiled(name):
    """Return the compiled _quick_plan function ``name``; fail (not skip) if it was not built."""
    try:
        from lift_kinematics.plan import _quick_plan
    except ImportError as error:
        pytest.fail(f'lift_kinematics.plan._quick_plan is not built ({error}): run tools/setup.sh')
    return getattr(_quick_plan, name)


MOVE, STOP, SOLVE, ROOT = (_compiled(name) for name in (
    'move_phases', 'stop_phases', 'solve_piece', 'four_jerk_root'))


def _threshold_states(limits):
    """States exactly at each threshold of the planner and 1 ulp either side."""
    v, a, j = limits.max_velocity, limits.max_acceleration, limits.max_jerk
    states = []
    for a0 in (a, -a, 0.0, 0.5 * a, -0.5 * a):
        for a_steps in (-1, 0, 1):
            a_near = _steps(a0, a_steps)
            bases = [v, -v, 0.0,
                     v - a_near * abs(a_near) / (2.0 * j),  # vn = +v
                     -v - a_near * abs(a_near) / (2.0 * j),  # vn = -v
                     -a_near * abs(a_near) / (2.0 * j),  # vn = 0: the last jerk phase
                     -a * a / j - 0.5 * a_near * abs(a_near) / j,  # k = a^2 (a0 <= 0)
                     (a * a - j * v) / j]  # a1 reaches a as vp reaches v
            for base in bases:
                for v_steps in (-1, 0, 1):
                    states.append(MotionState(12.5, _steps(base, v_steps), a_near))
    return states


def _over_speed_states(rng, limits, count):
    """States beyond |v0| = v or |a0| = a by up to 1e-12 relative: accepted as on the edge."""
    v, a = limits.max_velocity, limits.max_acceleration
    states = []
    for _ in range(count):
        grow = 1.0 + float(rng.uniform(0.0, 9e-13))
        if rng.random() < 0.5:
            states.append(MotionState(float(rng.uniform(-50, 50)), float(rng.choice([v, -v]))
                                      * grow, 0.0))
        else:
            states.append(MotionState(float(rng.uniform(-50, 50)), 0.0,
                                      float(rng.choice([a, -a])) * grow))
    return states


def _targets(rng, state, limits, end=None):
    """Targets at the thresholds of a plan from ``state``, and random ones ahead and behind."""
    stop = float(move.stopping_position(state, limits))
    window = TARGET_RTOL * max(abs(state.position), abs(stop))
    targets = [stop] + [_steps(stop, n) for n in (-64, -2, -1, 1, 2, 64)]
    for edge in (stop - window, stop + window):
        targets += [_steps(edge, n) for n in (-2, -1, 0, 1, 2)]
    targets += (stop + np.array([-1.0, 1.0]) * 10.0 ** rng.uniform(-6.0, 2.3, 2)).tolist()
    if end is not None:
        targets.append(end)
    return targets


def _cases(seed, limit_sets, per_kind):
    """Yield (state, target, limits) over every kind of state and target (one jerk)."""
    rng = np.random.default_rng(seed)
    for index in range(limit_sets):
        limits = LiftLimits(2.5, 1.0, 2.0) if index == 0 else random_limits(rng)
        states = [(s, None) for s in _threshold_states(limits)]
        states += [(s, None) for s in interior_states(rng, limits, per_kind)]
        states += [(s, None) for s in edge_states(rng, limits, per_kind)]
        states += [(s, None) for s in _over_speed_states(rng, limits, per_kind)]
        states += [(s, end) for s, end, _ in journey_states(rng, limits, per_kind)]
        states += [(s, end) for s, end, _ in motion_states(rng, limits, per_kind)]
        states.append((MotionState(3.0, 0.0, 0.0), None))
        for state, end in states:
            try:
                move.checked_state(state, limits)
            except ValueError:  # beyond the limits by more than rounding: refused alike
                continue
            for target in _targets(rng, state, limits, end):
                yield state, target, limits


def _arguments(state, target, limits):
    """move_phases' arguments for a plan from ``state`` to ``target``."""
    _, p0, v0, a0, v, a = move.checked_state(state, limits)
    return p0, v0, a0, target, v, a, limits.max_jerk


@pytest.mark.parametrize('seed', range(3))
def test_compiled_move_and_stop_phases_are_the_python_ones_to_the_bit(seed):
    compared, kinds = 0, set()
    for state, target, limits in _cases(300 + seed, 3, 20):
        arguments = _arguments(state, target, limits)
        expected = move._move_phases_python(*arguments)
        got = MOVE(*arguments)
        assert all(type(x) is float for phase in got for x in phase[:3])
        assert _bits(got) == _bits(expected), arguments
        kinds.add(tuple(phase[1] > 0.0 for phase in expected))
        for compiled, reference, given in ((plan_move, move._plan_move_python,
                                            (state, target, limits)),
                                           (plan_stop, move._plan_stop_python, (state, limits))):
            motion = compiled(*given)
            assert motion._record[0] is state and motion._record[2] is limits
            assert motion._arrays is None and motion._extent is None
            assert _motion_bits(motion) == _motion_bits(reference(*given)), given
        stop_arguments = arguments[1:3] + arguments[4:]
        assert _bits(STOP(*stop_arguments)) == _bits(move._stop_phases_python(
            *stop_arguments)), stop_arguments
        compared += 1
    assert compared > 5_000 and len(kinds) >= 8, (compared, len(kinds))


@pytest.mark.parametrize('seed', range(2))
def test_compiled_plans_from_rest_are_the_python_ones_to_the_bit(seed):
    """From rest at distances on each side of the conditions' thresholds, tiny and huge."""
    rng = np.random.default_rng(700 + seed)
    conditions = set()
    for index in range(40):
        limits = LiftLimits(2.5, 1.0, 2.0) if index == 0 else random_limits(rng)
        if index % 10 == 9:  # extreme scales
            limits = LiftLimits(*(10.0 ** rng.uniform(-6.0, 6.0, 3)).tolist())
        edges = [limits.full_speed_distance, limits.full_acceleration_distance]
        distances = [_steps(edge, n) for edge in edges for n in (-3, -1, 0, 1, 3)]
        distances += (10.0 ** rng.uniform(-12.0, 3.0, 30)).tolist()
        distances += [5e-324, 1e-310, 2.2250738585072014e-308, 1e-300, 0.0, 1e300]
        for distance in distances:
            for sign in (1.0, -1.0):
                start = float(rng.uniform(-50.0, 50.0))
                state, target = MotionState(start, 0.0, 0.0), start + sign * distance
                if not math.isfinite(target):
                    continue
                outcomes = []
                for plan in (plan_move, move._plan_move_python):
                    try:
                        outcomes.append(_motion_bits(plan(state, target, limits)))
                    except ValueError as error:  # a journey too long for float64
                        outcomes.append(str(error))
                assert outcomes[0] == outcomes[1], (state, target, limits)
                if type(outcomes[0]) is tuple:
                    conditions.add(outcomes[0][1])
    assert conditions == {'A', 'B', 'C'}


def _recorded_pieces(seed):
    """Arguments solve_piece gets from plan_move's Python reference over random cases."""
    calls = []
    reference = move._solve_piece_python
    for state, target, limits in _cases(400 + seed, 6, 6):
        arguments = _arguments(state, target, limits)
        if arguments[1] == arguments[2] == 0.0:
            continue
        recorder = pytest.MonkeyPatch()
        recorder.setattr(move, '_solve_piece_python',
                         lambda *given: calls.append(given) or reference(*given))
        try:
            move._move_phases_python(*arguments)
        finally:
            recorder.undo()
    return calls


@pytest.mark.parametrize('seed', range(2))
def test_compiled_solve_piece_is_the_python_one_to_the_bit(seed):
    calls = _recorded_pieces(seed)
    assert len(calls) > 1_000 and {call[0] for call in calls} == {0, 1, 2, 3}
    for given in calls:
        assert _bits(SOLVE(*given)) == _bits(move._solve_piece_python(*given)), given


def test_the_planner_and_arrival_times_use_the_compiled_core():
    assert move.plan_move is plan_move is _compiled('plan_move')
    assert move.plan_stop is plan_stop is _compiled('plan_stop')
    assert move._plan_move_python.__name__ == 'plan_move'
    assert move._plan_stop_python.__name__ == 'plan_stop'
    assert move.solve_piece is SOLVE
    assert lift_kinematics.plan.arrival.solve_piece is SOLVE
    assert move._move_phases is MOVE and move._stop_phases is STOP
    assert move._solve_piece_python.__name__ == 'solve_piece'


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf, '1', None, [1.0], 10 ** 400])
@pytest.mark.parametrize('field', range(4))
def test_bad_input_errors_are_the_python_paths(bad, field, monkeypatch):
    """plan_move and plan_stop say the same for bad input compiled and in Python alone."""
    limits = LiftLimits(2.5, 1.0, 2.0)

    def outcome(plan_move, plan_stop):
        values = [1.0, 0.5, -0.25, 7.0]
        values[field] = bad
        results = []
        for call in (lambda: plan_move(MotionState(*values[:3]), values[3], limits),
                     lambda: plan_stop(MotionState(*values[:3]), limits),
                     lambda: plan_move(MotionState(1.0, 0.5, -0.25), 7.0, values[field]),
                     lambda: plan_stop(tuple(values[:3]), limits)):
            try:
                results.append(_motion_bits(call()))
            except (TypeError, ValueError, OverflowError) as error:
                results.append((type(error), str(error)))
        return results
    compiled = outcome(plan_move, plan_stop)
    monkeypatch.setattr(move, '_move_phases', move._move_phases_python)
    monkeypatch.setattr(move, '_stop_phases', move._stop_phases_python)
    assert compiled == outcome(move._plan_move_python, move._plan_stop_python)
    assert sum(type(result[0]) is type for result in compiled) >= 2


def _four_jerk_limits(rng):
    """Random four-jerk limits: each jerk and b within a factor 4 of j and a."""
    v, a, j = rng.uniform(0.5, 6.0), rng.uniform(0.3, 2.0), rng.uniform(0.3, 3.0)
    j1, j2, j3, j4 = (j * 4.0 ** rng.uniform(-1.0, 1.0, 4)).tolist()
    return LiftLimits(v, a, j, jerk_start=j1, jerk_end_accel=j2, jerk_start_decel=j3,
                      jerk_stop=j4, max_deceleration=float(a * 4.0 ** rng.uniform(-1.0, 1.0)))


def _recorded_roots(seed, limit_sets=12, per_kind=16):
    """Arguments four_jerk_moves' root gets from four-jerk plans of random states and targets."""
    rng = np.random.default_rng(seed)
    calls = []
    reference = four_jerk_moves._member_root_python
    recorder = pytest.MonkeyPatch()
    recorder.setattr(four_jerk_moves, '_member_root',
                     lambda *given: calls.append(given) or reference(*given))
    try:
        for _ in range(limit_sets):
            limits = _four_jerk_limits(rng)
            states = interior_states(rng, limits, per_kind) + edge_states(rng, limits, per_kind)
            for state in states:
                try:
                    stop = float(move.stopping_position(state, limits))
                except ValueError:  # beyond the four-jerk limits: refused alike
                    continue
                ahead = int(four_jerk_moves.travel_sign(state.velocity, state.acceleration))
                steps = 10.0 ** rng.uniform(-6.0, 1.5, 6)
                for target in (stop + ahead * steps).tolist() + [_steps(stop, 2 * ahead),
                                                                 _steps(stop, 64 * ahead)]:
                    move._plan_move_python(state, target, limits)
    finally:
        recorder.undo()
    return calls


def test_compiled_four_jerk_root_is_the_python_one_to_the_bit():
    calls = _recorded_roots(500)
    assert len(calls) > 500 and {call[0] for call in calls} == {True, False}, len(calls)
    for given in calls:
        assert _bits(ROOT(*given)) == _bits(four_jerk_moves._member_root_python(*given)), given
    assert four_jerk_moves._member_root is ROOT


# Adversarial numbers: signed zeros, the smallest and largest floats, infinities, NaN.
SPECIAL = [0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 1e-300, 1e300, -1e300,
           1.7976931348623157e308, -1.7976931348623157e308, math.inf, -math.inf, math.nan,
           1.0, -1.0, 0.5, 2.5, 1e-12]
NOT_FLOATS = [1, True, None, 'x', np.float64(1.0), np.array(1.0), 10 ** 400, [1.0]]


def _outcome(function, arguments):
    """Return what ``function(*arguments)`` returns (NaNs alike) or raises (type, message)."""
    try:
        result = function(*arguments)
    except Exception as error:  # the fuzz compares whatever either side raises
        return type(error), str(error)
    bits = _bits(result)
    nan = np.float64(math.nan).view(np.int64)
    return [nan if math.isnan(x) else x for x in
            np.array(bits, dtype=np.int64).view(np.float64).tolist()]


def _fuzz_arguments(rng, count, kind_first):
    """``count`` random argument tuples: random scales, special values, some not floats."""
    args = []
    for _ in range(rng.integers(1, 60) if count is None else count):
        pick = rng.random()
        if pick < 0.5:
            args.append(float(rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-5.0, 5.0)))
        elif pick < 0.95:
            args.append(float(rng.choice(SPECIAL)))
        else:
            args.append(NOT_FLOATS[rng.integers(len(NOT_FLOATS))])
    if kind_first:
        args[0] = int(rng.integers(-2, 6)) if rng.random() < 0.95 else args[0]
    return tuple(args)


@pytest.mark.parametrize('name, count, kind_first', [
    ('move_phases', 7, False), ('stop_phases', 5, False), ('solve_piece', 11, True)])
def test_fuzz_the_compiled_entry_points(name, count, kind_first):
    """Random and adversarial arguments: the reference's result or error, never a crash."""
    compiled = {'move_phases': MOVE, 'stop_phases': STOP, 'solve_piece': SOLVE}[name]
    reference = {'move_phases': move._move_phases_python,
                 'stop_phases': move._stop_phases_python,
                 'solve_piece': move._solve_piece_python}[name]
    rng = np.random.default_rng(len(name))
    raised = returned = 0
    with np.errstate(all='ignore'):
        for trial in range(6000):
            arguments = _fuzz_arguments(rng, count if trial % 50 else None, kind_first)
            got = _outcome(compiled, arguments)
            assert got == _outcome(reference, arguments), arguments
            if type(got) is tuple:
                # The references' own errors: bad types and counts, math domain, x/0.
                assert issubclass(got[0], (TypeError, ValueError, ArithmeticError,
                                           IndexError)), (arguments, got)
                raised += 1
            else:
                returned += 1
    assert raised > 100 and returned > 1_000, (raised, returned)


def test_fuzz_the_compiled_four_jerk_root():
    """Recorded arguments with random and adversarial numbers swapped in: as the reference."""
    calls = _recorded_roots(600, limit_sets=3, per_kind=4)
    rng = np.random.default_rng(9)
    raised = 0
    with np.errstate(all='ignore'):
        for trial in range(4000):
            given = list(calls[trial % len(calls)])
            for index in rng.choice(8, rng.integers(1, 4), replace=False).tolist():
                given[index] = _fuzz_arguments(rng, 1, False)[0] if index else bool(
                    rng.random() < 0.5)
            if rng.random() < 0.05:
                frame = list(given[8])
                frame[rng.integers(9)] = _fuzz_arguments(rng, 1, False)[0]
                given[8] = four_jerk_moves.Frame(*frame)
            got = _outcome(ROOT, given)
            assert got == _outcome(four_jerk_moves._member_root_python, given), given
            raised += type(got) is tuple
    assert raised > 10


def _fuzz_state(rng):
    """Return a random state: mostly a MotionState of floats, some of other types."""
    fields = list(_fuzz_arguments(rng, 3, False))
    if rng.random() < 0.5:  # within the limits more often than not
        fields[1:] = rng.uniform(-1.0, 1.0, 2).tolist()
    pick = rng.random()
    if pick < 0.9:
        return MotionState(*fields)
    return tuple(fields) if pick < 0.95 else fields[0]


def _fuzz_limits(rng):
    """Return random limits: one jerk mostly, four jerks, extreme scales, or not limits."""
    pick = rng.random()
    v, a, j = (10.0 ** rng.uniform(-3.0, 3.0, 3)).tolist()
    if pick < 0.7:
        return LiftLimits(v, a, j)
    if pick < 0.8:
        return LiftLimits(v, a, j, jerk_start=0.5 * j, max_deceleration=0.8 * a)
    if pick < 0.9:
        try:
            return LiftLimits(*(float(x) for x in rng.choice([1e-300, 1e300, 1e-5, 1.0], 3)))
        except ValueError:  # too far apart for float64
            return LiftLimits(1e-5, 1e5, 1e5)
    return NOT_FLOATS[rng.integers(len(NOT_FLOATS))]


def test_fuzz_the_compiled_plan_move_and_plan_stop():
    """Random and adversarial states, targets and limits: the reference's Motion or error."""
    rng = np.random.default_rng(77)
    raised = returned = 0
    with np.errstate(all='ignore'):
        for _ in range(6000):
            state, limits = _fuzz_state(rng), _fuzz_limits(rng)
            target = _fuzz_arguments(rng, 1, False)[0]
            for compiled, reference, given in (
                    (plan_move, move._plan_move_python, (state, target, limits)),
                    (plan_stop, move._plan_stop_python, (state, limits))):
                outcomes = []
                for function in (compiled, reference):
                    try:
                        outcomes.append(_motion_bits(function(*given)))
                    except Exception as error:  # compared: the same type and message
                        outcomes.append((type(error), str(error)))
                assert outcomes[0] == outcomes[1], given
                if type(outcomes[0][0]) is type:
                    assert issubclass(outcomes[0][0], (TypeError, ValueError)), outcomes[0]
                    raised += 1
                else:
                    returned += 1
    assert raised > 1_000 and returned > 1_000, (raised, returned)


LIMITS = [LiftLimits(2.5, 1.0, 2.0), LiftLimits(2.5, 1.0, 2.0, jerk_start=1.5, jerk_stop=3.0)]
UNBUILT = '''
import sys
sys.modules['lift_kinematics.plan._quick_plan'] = None  # import raises ImportError: unbuilt
from lift_kinematics import LiftLimits, MotionState, plan_move, plan_stop
from lift_kinematics.plan import four_jerk_moves, move
assert move._move_phases is move._move_phases_python
assert move.plan_move is move._plan_move_python and move.plan_stop is move._plan_stop_python
from lift_kinematics.plan import four_jerk_moves
assert four_jerk_moves._member_root is four_jerk_moves._member_root_python
assert move.solve_piece is move._solve_piece_python
import itertools
LIMITS = [LiftLimits(2.5, 1.0, 2.0), LiftLimits(2.5, 1.0, 2.0, jerk_start=1.5, jerk_stop=3.0)]
for (p, v, a, target), limits in itertools.product(CASES, LIMITS):
    state = MotionState(p, v, a)
    for motion in (plan_move(state, target, limits), plan_stop(state, limits)):
        print(*(x.hex() for x in [motion.duration, motion.end_position,
                                  *motion.switch_times.tolist()]))
'''


def test_an_unbuilt_tree_plans_the_same_in_python():
    cases = [(1.0, 0.5, -0.25, 7.0), (0.0, 2.5, 1e-9, -3.0), (-4.0, -1.2, 0.8, -4.1),
             (2.0, 0.0, 0.0, 9.0), (0.0, 1.0, -1.0, 0.1), (0.0, 0.1, -1.0, 5.0)]  # a turn
    expected = []
    for (p, v, a, target), limits in itertools.product(cases, LIMITS):
        state = MotionState(p, v, a)
        for motion in (plan_move(state, target, limits), plan_stop(state, limits)):
            values = [motion.duration, motion.end_position, *motion.switch_times.tolist()]
            expected.append(' '.join(x.hex() for x in values))
    run = subprocess.run([sys.executable, '-c', f'CASES = {cases!r}\n' + UNBUILT],
                         capture_output=True, text=True, timeout=60, check=True)
    assert run.stdout.splitlines() == expected
