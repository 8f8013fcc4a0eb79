"""plan_move and plan_stop with four jerks compiled: one C call, the Python's Motion to the bit.

``_quick_plan.plan_move`` and ``plan_stop`` plan four-jerk limits in ``_quick_four_jerk.c``
(move._four_jerk_move, four_jerk_moves.plan and the Motion, in one call) and decline to the
Python reference, ``move._plan_move_python`` and ``_plan_stop_python`` (with the member's
root in Python too), for anything else. Compared as int64 bit patterns: the Motion's end,
duration, phases and boundaries, its journey from rest, its samples and extent, over fixed
and random limits (b < a and b > a) and states (interior, ahead, behind: a reversal, a
reversing brake that turns, over the limits within rounding and beyond, at rest, on running
four-jerk journeys and motions), the planner's thresholds of the state at their value and
+-1 ulp (the edges of vn4's window +-3 ulps, the slow-down's flat speed), and targets at the
stopping point +-1/2/64 ulps, at the edges of its window, and at each threshold of the family
+-1 ulp; the turn beyond a, and the motions of the most phases (12). Each valid plan is the
C's own: it calls no Python function (the reference it declines to would answer the same).
Bad input gets the Python's errors (a fuzz), nothing leaks.
"""

import math
import sys

import numpy as np
import pytest
from support.four_jerk_cases import target_thresholds, turn_acceleration
from support.motion_bits import motion_bits, steps
from support.motion_cases import running_states

from lift_kinematics import LiftLimits, MotionState, plan_move, plan_stop
from lift_kinematics.plan import four_jerk_moves, move
from lift_kinematics.plan.profile import EDGE_RTOL, TARGET_RTOL

# The bench's set (every jerk above max_jerk), the Gefran ADL300's, four equal jerks with
# b < a and with b > a (a reversing brake turns with A in (a, b]; and at its flat speed the
# slow-down's peak sqrt(vp)/root_k rounds an ulp below b: the test vp >= flat shows), and
# random sets.
FIXED = [LiftLimits(2.5, 1.0, 2.0, jerk_start=2.5, jerk_end_accel=2.2, jerk_start_decel=3.0,
                    jerk_stop=2.4),
         LiftLimits(1.6, 0.6, 1.4, jerk_start=0.5, jerk_end_accel=1.4, jerk_start_decel=1.4,
                    jerk_stop=0.8, max_deceleration=0.5),
         LiftLimits(2.5, 1.0, 2.0, max_deceleration=0.7),
         LiftLimits(2.5, 0.5, 2.0, max_deceleration=1.5)]
RANDOM_SETS = 3


def _random_limits(rng):
    """Return four-jerk limits: each jerk and b within a factor 4 of j and a."""
    v, a, j = (float(rng.uniform(*bounds)) for bounds in ((0.5, 6.0), (0.3, 2.0), (0.3, 3.0)))
    j1, j2, j3, j4 = (j * 4.0 ** rng.uniform(-1.0, 1.0, 4)).tolist()
    return LiftLimits(v, a, j, jerk_start=j1, jerk_end_accel=j2, jerk_start_decel=j3,
                      jerk_stop=j4, max_deceleration=float(a * 4.0 ** rng.uniform(-1.0, 1.0)))


@pytest.fixture(name='python_root')
def fixture_python_root(monkeypatch):
    """Make the reference all Python: four_jerk_moves' root too."""
    monkeypatch.setattr(four_jerk_moves, '_member_root', four_jerk_moves._member_root_python)


def _outcome(plan, arguments, sampled=True, calls=None):
    """Return a Motion's bits (``sampled``: all it answers too) and phase count, or its error.

    ``calls``: a list, to append how many Python functions ``plan`` called (sys.setprofile
    while it runs).
    """
    if calls is not None:
        counted = []
        sys.setprofile(lambda frame, event, arg: counted.append(event) if event == 'call'
                       else None)
    try:
        motion = plan(*arguments)
    except (TypeError, ValueError) as error:
        return type(error), str(error)
    finally:
        if calls is not None:
            sys.setprofile(None)
            calls.append(len(counted))
    return [motion_bits(motion, answers=sampled), motion.state is arguments[0],
            motion.limits is arguments[-1], len(motion._phase_list())]


def _window_edges(center):
    """Return the v0 where |v0 - center| = EDGE_RTOL (v0 + center), above and below center.

    The edges of the window where vn4 = v0 - a0^2/(2 j4) is rounded to 0 (``center`` =
    a0^2/(2 j4)).
    """
    return [center * (1.0 + EDGE_RTOL) / (1.0 - EDGE_RTOL),
            center * (1.0 - EDGE_RTOL) / (1.0 + EDGE_RTOL)]


def _state_thresholds(limits):
    """States at each threshold of the frame, the stop and the slow-down, and ulps either side.

    The frame's: |v0| = v, A = a, A = -b, each edge 1e-12 beyond, the reach at v, A = 0,
    v0 = 0; vn4 = 0 and the edges of its window (+-3 ulps); the stop's and the brake's peak
    speed at the slow-down's flat speed (where it gets a constant phase).
    """
    v, a, b = limits.max_velocity, limits.max_acceleration, limits.deceleration
    _, j2, j3, j4 = limits.jerks
    flat = limits._template.down.flat_speed
    edge = 1.0 + EDGE_RTOL
    states = []
    for a_base in (a, -b, 0.0, 0.5 * a, -0.5 * b, a * edge, -b * edge):
        for a_steps in (-1, 0, 1):
            a0 = steps(a_base, a_steps)
            bases = [(v, 1), (v * edge, 1), (0.0, 1)]  # (v0, float steps either side)
            if a0 > 0.0:  # the reach at v
                bases += [(v - 0.5 * a0 * a0 / j2, 1), (v * edge - 0.5 * a0 * a0 / j2, 1)]
            if a0 < 0.0:  # vn4 = 0
                bases.append((0.5 * a0 * a0 / j4, 1))
            if a_steps == 0:  # where the stop's vn2 or the brake's vq is the flat speed, and
                # the edges of the window of vn4 (thresholds of v0 that move with a0)
                bases.append((flat - 0.5 * a0 * a0 / (j2 if a0 > 0.0 else j3), 1))
                if a0 < 0.0:
                    bases += [(v0_edge, 3) for v0_edge in _window_edges(0.5 * a0 * a0 / j4)]
            for base, reach in bases:
                for v_steps in range(-reach, reach + 1):
                    v0 = steps(base, v_steps)
                    states += [MotionState(12.5, v0, a0), MotionState(-3.25, -v0, -a0)]
    return states


def _states(rng, limits, count):
    """Return random moving states of every kind (and at rest), some beyond the limits."""
    v, a, b = limits.max_velocity, limits.max_acceleration, limits.deceleration
    j4 = limits.jerks[3]
    states = [MotionState(3.0, 0.0, 0.0)]
    for _ in range(count):
        sign = float(rng.choice([-1.0, 1.0]))
        v0, a0 = float(rng.uniform(0.0, v)), float(rng.uniform(-b, a))
        states.append(MotionState(float(rng.uniform(-50.0, 50.0)), sign * v0, sign * a0))
        a0 = -float(rng.uniform(0.3, 1.0)) * b  # a reversing brake: v0 < a0^2/(2 j4)
        states.append(MotionState(float(rng.uniform(-50.0, 50.0)),
                                  sign * float(rng.uniform(0.0, 0.5 * a0 * a0 / j4)), sign * a0))
        grow = 1.0 + float(rng.uniform(0.0, 2e-12))  # over a limit: by rounding, or beyond
        states += [MotionState(1.0, sign * v * grow, 0.0), MotionState(1.0, 0.0, a * grow),
                   MotionState(1.0, 0.5, -b * grow)]
    journey = plan_move(MotionState(0.0, 0.0, 0.0), float(rng.uniform(-40.0, 40.0)), limits)
    states += [state for state, _ in running_states(journey, rng, count)]
    for target in (float(rng.uniform(-40.0, 40.0)), None):
        start = states[1]  # the first random state
        motion = plan_stop(start, limits) if target is None else plan_move(start, target,
                                                                           limits)
        states += [state for state, _ in running_states(motion, rng, count)]
    return states


def _targets(rng, state, limits, every):
    """Return targets at the stopping point +-1/2/64 ulps and random ones ahead and behind.

    ``every``: also at the edges of the stop's window and at the family's thresholds +-1 ulp.
    """
    stop = plan_stop(state, limits).end_position
    targets = [steps(stop, n) for n in (-64, -2, -1, 0, 1, 2, 64)]
    targets += (stop + np.array([-1.0, 1.0]) * 10.0 ** rng.uniform(-6.0, 2.3, 2)).tolist()
    if not every:
        return targets
    window = TARGET_RTOL * max(abs(state.position), abs(stop))
    for edge in (stop - window, stop + window):
        targets += [steps(edge, n) for n in (-2, -1, 0, 1, 2)]
    return targets + [steps(threshold, n) for threshold in target_thresholds(state, limits)[1:]
                      for n in (-1, 0, 1)]


def _valid(state, limits):
    """Return True if the Python plans from ``state`` (else both raise: compared apart)."""
    try:
        move._plan_stop_python(state, limits)
    except ValueError:
        return False
    return True


@pytest.mark.parametrize('case', range(len(FIXED) + RANDOM_SETS))
def test_four_jerk_plans_are_the_python_ones_to_the_bit(case, python_root):
    """Each fixed limit set and random ones: the reference's Motion or error, to the bit.

    Every valid plan is the C's own: it called no Python function (the reference it falls
    back on answers the same, so a case handed back would pass the comparison).
    """
    rng = np.random.default_rng(1300 + case)
    limits = FIXED[case] if case < len(FIXED) else _random_limits(rng)
    compared, refused, kinds, calls = 0, 0, set(), []
    states = [(state, False) for state in _state_thresholds(limits)]
    for state, every in states + [(state, True) for state in _states(rng, limits, 12)]:
        stop = (state, limits)
        assert _outcome(plan_stop, stop, calls=calls) == _outcome(move._plan_stop_python,
                                                                  stop), stop
        if not _valid(state, limits):
            refused += 1
            continue
        assert calls[-1] == 0, stop  # the C planned it
        for target in _targets(rng, state, limits, every):
            given = (state, target, limits)
            expected = _outcome(move._plan_move_python, given, compared % 4 == 0)
            assert _outcome(plan_move, given, compared % 4 == 0, calls) == expected, given
            assert calls[-1] == 0, given
            kinds.add(expected[3])  # the phase count
            compared += 1
    assert compared > 3_500 and refused > 100 and len(kinds) > 8, (compared, refused, kinds)


def _python_calls(plan, arguments):
    """Return how many Python functions ``plan(*arguments)`` calls."""
    calls = []
    _outcome(plan, arguments, False, calls)
    return calls[0]


def test_a_four_jerk_plan_is_one_c_call():
    """Ahead, behind (a reversal), a turning brake, a stop, from rest: no Python function."""
    limits = FIXED[1]
    moving, turning = MotionState(1.0, 0.8, 0.2), MotionState(1.0, 0.05, -0.5)
    assert four_jerk_moves.travel_sign(0.05, -0.5) == 1.0
    assert 0.05 - 0.5 * 0.25 / limits.jerks[3] < 0.0  # it must reverse
    for arguments in ((moving, 9.0, limits), (moving, -9.0, limits), (turning, 5.0, limits),
                      (turning, -5.0, limits), (MotionState(2.0, 0.0, 0.0), 7.5, limits)):
        assert _python_calls(plan_move, arguments) == 0, arguments
    for state in (moving, turning):
        assert _python_calls(plan_stop, (state, limits)) == 0
    # Declined to the Python: a state beyond the limits (its error), a target of another type.
    assert _python_calls(plan_stop, (MotionState(1.0, 3.0, 0.0), limits)) > 0
    assert _python_calls(plan_move, (moving, 9, limits)) > 0


def test_the_threshold_states_straddle_the_edges_of_the_vn4_window():
    """At each edge of the window, vn4 rounds to 0 at some of the states +-3 ulps, not others."""
    for limits in FIXED:
        j4, checked = limits.jerks[3], 0
        travel = {four_jerk_moves.travel_state(state.velocity, state.acceleration)
                  for state in _state_thresholds(limits)}
        for a0 in {a0 for _, a0 in travel if a0 < 0.0}:
            for edge in _window_edges(0.5 * a0 * a0 / j4):
                near = [v0 for v0, a in travel
                        if a == a0 and abs(v0 - edge) < 3.5 * math.ulp(edge)]
                if len(near) == 7:
                    assert {four_jerk_moves._ease_velocity(v0, a0, j4) == 0.0 for v0 in near} \
                        == {False, True}, (limits, a0, edge)
                    checked += 1
        assert checked == 6, limits  # A = -b, -b/2, -b (1 + 1e-12): both edges


# A reversing brake (vn4 < 0) at A = -b: at FIXED[3] (b > a) it turns with |A| in (a, b]; at
# MOST_PHASES the motion to 50 m behind the turn has the most phases a four-jerk motion has
# (the C's buffers full): the turn, a stop of 4 (-j2, -j3, hold, +j4), a journey of 7.
HARD_BRAKE = MotionState(0.0, 1e-3, -1.0)
MOST_PHASES = LiftLimits(2.5, 1.0, 2.0, jerk_start=2.0, jerk_end_accel=0.5, jerk_start_decel=2.0,
                         jerk_stop=2.0, max_deceleration=1.0)


def test_a_turn_beyond_a_and_the_most_phases_are_the_python_ones_in_one_c_call(python_root):
    """Ahead, behind and the stop after a turn beyond a; 12 phases: to the bit, no Python."""
    limits = FIXED[3]
    assert limits.max_acceleration < turn_acceleration(HARD_BRAKE, limits) <= limits.deceleration
    reference = {plan_move: move._plan_move_python, plan_stop: move._plan_stop_python}
    for plan, arguments in ((plan_move, (HARD_BRAKE, 5.0, limits)),
                            (plan_move, (HARD_BRAKE, -5.0, limits)),
                            (plan_stop, (HARD_BRAKE, limits)),
                            (plan_move, (HARD_BRAKE, 50.0, MOST_PHASES))):
        calls = []
        outcome = _outcome(plan, arguments, calls=calls)
        assert outcome == _outcome(reference[plan], arguments) and calls == [0], arguments
    assert outcome[-1] == 12  # the phases of the last
    assert type(plan_move(HARD_BRAKE, 50.0, MOST_PHASES)._phases) is bytes  # packed, and back


def test_the_twelve_phase_motions_at_random_limits_are_the_python_ones(python_root):
    """Reversing brakes near -b to targets far behind the turn: each motion of 12 phases."""
    rng = np.random.default_rng(1400)
    found = 0
    for _ in range(400):
        limits = _random_limits(rng)
        a0, sign = -float(rng.uniform(0.9, 1.0)) * limits.deceleration, float(rng.choice([-1, 1]))
        v0 = float(rng.uniform(0.0, 0.05 * a0 * a0 / limits.jerks[3]))  # vn4 < 0: it turns
        state = MotionState(0.0, sign * v0, sign * a0)
        if not _valid(state, limits):
            continue
        behind = sign * 10.0 ** rng.uniform(1.0, 2.5)  # in the direction before the turn
        given = (state, plan_stop(state, limits).end_position + behind, limits)
        if len(plan_move(*given).switch_times) == 12:
            calls = []
            expected = _outcome(move._plan_move_python, given)
            assert _outcome(plan_move, given, calls=calls) == expected and calls == [0], given
            found += 1
    assert found > 15, found


# Adversarial numbers: signed zeros, the smallest and largest floats, infinities, NaN.
SPECIAL = [0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 1e-300, 1e300, -1e300,
           1.7976931348623157e308, -1.7976931348623157e308, math.inf, -math.inf, math.nan,
           1.0, -1.0, 0.5, 2.5, 1e-12]
NOT_FLOATS = [1, True, None, 'x', np.float64(1.0), np.array(1.0), 10 ** 400, [1.0]]


def _fuzz_number(rng, scale):
    """Return a random float of random scale, a special value, or (rarely) not a float."""
    pick = rng.random()
    if pick < 0.6:
        return float(rng.choice([-1.0, 1.0]) * scale * 10.0 ** rng.uniform(-3.0, 1.0))
    if pick < 0.97:
        return float(rng.choice(SPECIAL))
    return NOT_FLOATS[rng.integers(len(NOT_FLOATS))]


def _fuzz_limits(rng):
    """Return four-jerk limits at ordinary and extreme scales, or (rarely) not limits."""
    if rng.random() < 0.03:
        return NOT_FLOATS[rng.integers(len(NOT_FLOATS))]
    scale = 10.0 ** rng.uniform(-6.0, 6.0) if rng.random() < 0.2 else 1.0
    values = (scale * 10.0 ** rng.uniform(-1.0, 1.0, 8)).tolist()
    try:
        return LiftLimits(*values[:3], jerk_start=values[3], jerk_end_accel=values[4],
                          jerk_start_decel=values[5], jerk_stop=values[6],
                          max_deceleration=values[7])
    except ValueError:  # too far apart for float64
        return FIXED[0]


def test_fuzz_the_compiled_four_jerk_plan_move_and_plan_stop(python_root):
    """Random and adversarial states, targets and limits: the reference's Motion or error."""
    rng = np.random.default_rng(131)
    raised = returned = 0
    with np.errstate(all='ignore'):
        for _ in range(6000):
            limits = _fuzz_limits(rng)
            scale = limits.max_velocity if type(limits) is LiftLimits else 1.0
            fields = [_fuzz_number(rng, 10.0 * scale), _fuzz_number(rng, scale),
                      _fuzz_number(rng, scale)]
            state = MotionState(*fields) if rng.random() < 0.95 else tuple(fields)
            target = _fuzz_number(rng, 10.0 * scale)
            for compiled, reference, given in (
                    (plan_move, move._plan_move_python, (state, target, limits)),
                    (plan_stop, move._plan_stop_python, (state, limits))):
                outcome = _outcome(compiled, given, sampled=False)
                assert outcome == _outcome(reference, given, sampled=False), given
                if type(outcome) is tuple:
                    raised += 1
                else:
                    returned += 1
    assert raised > 1_000 and returned > 1_000, (raised, returned)


def _rss_kib():
    """Return the resident set size of this process, KiB (Linux)."""
    with open('/proc/self/statm', encoding='ascii') as statm:
        return int(statm.read().split()[1]) * 4


def test_no_leaks_over_100k_plans_and_errors():
    """Every path (ahead, reversal, turn, stop, rest, declined, errors): counts and RSS kept."""
    limits = FIXED[1]
    moving, turning = MotionState(1.0, 0.8, 0.2), MotionState(1.0, 0.05, -0.5)
    target = 9.0
    calls = [(plan_move, (moving, target, limits)), (plan_move, (moving, -target, limits)),
             (plan_move, (turning, target, limits)), (plan_stop, (moving, limits)),
             (plan_stop, (turning, limits)), (plan_move, (MotionState(2.0, 0.0, 0.0), target,
                                                          limits)),
             (plan_move, (MotionState(1.0, 3.0, 0.0), target, limits)),  # ValueError
             (plan_stop, (MotionState(1.0, math.nan, 0.0), limits)),  # ValueError
             (plan_move, (moving, 'x', limits))]  # TypeError
    watched = [limits, moving, turning, target, limits._template]

    def run(rounds):
        for index in range(rounds):
            plan, arguments = calls[index % len(calls)]
            try:
                plan(*arguments)
            except (TypeError, ValueError):
                pass
    run(20_000)
    before, rss = [sys.getrefcount(x) for x in watched], _rss_kib()
    run(100_000)
    assert [sys.getrefcount(x) for x in watched] == before
    assert _rss_kib() - rss < 1024, (rss, _rss_kib())  # a float a call would be 2.4 MB
