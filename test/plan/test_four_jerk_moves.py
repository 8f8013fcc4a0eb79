"""Four-jerk motion from a state (plan_move, plan_stop, stopping_position, arrival_times).

From rest, plan_move is plan_journey's four-jerk journey: the same phases and switch times,
exactly, each phase with its own jerk (docs/four_jerks.md, "From a moving state").
"""

from pathlib import Path

import numpy as np
import pytest

from lift_kinematics import (arrival_times, LiftLimits, MotionState, plan_journey, plan_move,
                             plan_stop, stopping_position)
from lift_kinematics.plan import four_jerk_moves
from lift_kinematics.plan.floors import SHAFT_SLACK_M
from support.four_jerk_cases import target_thresholds, turn_acceleration
from support.four_jerk_move_reference import brute_force_time, check
from support.motion_bits import steps as _steps
from support.motion_cases import refined_extremes

GEFRAN = LiftLimits(1.6, 0.6, 1.4, jerk_start=0.5, jerk_end_accel=1.4, jerk_start_decel=1.4,
                    jerk_stop=0.8, max_deceleration=0.5)
# Unequal halves with the mixed case (one half flat, one a ramp) between its thresholds.
MIXED = LiftLimits(2.5, 1.0, 2.0, jerk_start=0.7, jerk_end_accel=3.0, jerk_start_decel=1.2,
                   jerk_stop=4.0, max_deceleration=0.4)


@pytest.mark.parametrize('limits', [GEFRAN, MIXED])
def test_plan_move_from_rest_is_the_four_jerk_journey(limits):
    """Same journey, duration, switch times; the jerks J of each phase are +-j1..j4."""
    template = limits._template
    distances = [0.0, 1e-3, template.both_ramps_below, template.both_flat_from,
                 template.full_speed_distance, 0.5 * (template.both_ramps_below
                                                      + template.both_flat_from), 2.7, 30.0]
    j1, j2, j3, j4 = limits.jerks
    for d in distances:
        for signed in (d, -d):
            start = 4.0
            motion = plan_move(MotionState(start, 0.0, 0.0), start + signed, limits)
            journey = plan_journey((start + signed) - start, limits)
            assert motion.journey == journey
            assert motion.condition == journey.condition
            assert motion.duration == journey.duration
            np.testing.assert_array_equal(motion.switch_times, journey.switch_times)
            if journey.duration == 0.0:
                continue
            # Mid-phase jerks: the phases of non-zero length of +j1, 0, -j2, 0, -j3, 0, +j4.
            edges = np.concatenate(([0.0], journey.switch_times))
            middles = 0.5 * (edges[:-1] + edges[1:])
            sign = np.sign(signed)
            expected = [sign * jerk for jerk, length in zip(
                (j1, 0.0, -j2, 0.0, -j3, 0.0, j4), journey.phase_times) if length > 0.0]
            np.testing.assert_array_equal(motion.sample(middles).jerk, expected)
            np.testing.assert_array_equal(motion.sample(middles).jerk,
                                          journey.sample(middles).jerk)
            # The samples are the journey's, placed at the start (to rounding: 1e-12 SI).
            t = np.linspace(0.0, journey.duration, 501)
            ours, theirs = motion.sample(t), journey.sample(t)
            for name in ('acceleration', 'velocity'):
                np.testing.assert_allclose(getattr(ours, name), getattr(theirs, name),
                                           rtol=0, atol=1e-12)
            np.testing.assert_allclose(ours.position - start, theirs.position, rtol=0,
                                       atol=1e-12)
            end = motion.sample(journey.duration)
            assert (end.position, end.velocity, end.acceleration) == (start + signed, 0.0, 0.0)
            assert motion.extent == (min(start, start + signed), max(start, start + signed))


def _random_limits(rng):
    """Four-jerk limits: v 0.5-6 m/s, a and b 0.3-2 m/s^2, jerks 0.3-3 m/s^3 (unequal)."""
    return LiftLimits(float(rng.uniform(0.5, 6.0)), float(rng.uniform(0.3, 2.0)), 1.0,
                      **{name: float(rng.uniform(0.3, 3.0)) for name in (
                          'jerk_start', 'jerk_end_accel', 'jerk_start_decel', 'jerk_stop')},
                      max_deceleration=float(rng.uniform(0.3, 2.0)))


def _states(rng, limits, count):
    """Return moving states: on running four-jerk journeys and motions, and random valid ones."""
    v, a, b = limits.max_velocity, limits.max_acceleration, limits.deceleration
    j2, j4 = limits.jerks[1], limits.jerks[3]
    states = []
    journey = plan_move(MotionState(0.0, 0.0, 0.0), float(rng.uniform(-40.0, 40.0)), limits)
    states += [journey.state_at(t) for t in rng.uniform(0.0, journey.duration, count)]
    motion = plan_move(states[-1], float(rng.uniform(-40.0, 40.0)), limits)
    states += [motion.state_at(t) for t in rng.uniform(0.0, motion.duration, count)]
    while len(states) < 3 * count:
        v0, a0 = float(rng.uniform(0.0, v)), float(rng.uniform(-b, a))
        if a0 > 0.0 and v0 + 0.5 * a0 * a0 / j2 >= v:
            continue
        if 0.5 * (a0 * a0 - 2.0 * j4 * v0) / j2 >= v:  # a reversing brake, then over-speed
            continue
        sign = float(rng.choice([-1.0, 1.0]))
        states.append(MotionState(float(rng.uniform(-20.0, 20.0)), sign * v0, sign * a0))
    return states


def _assert_kept(motion, target, limits, context):
    """Assert the integrated motion ends at (target, 0, 0), keeps the limits and the rule.

    A reversing brake turns with |A| up to b in the new direction: that is its a there.
    """
    report = check(motion, target, limits, turn_acceleration(motion.state, limits))
    scale = 1.0 + abs(target) + abs(motion.state.position)
    assert report['end'] <= END_BOUND * scale, (context, report)
    for name in ('v_excess', 'a_excess', 'b_excess'):
        assert report[name] <= LIMIT_SLACK, (context, name, report)
    assert report['rule'] == 0 and report['crossing'] == 0, (context, report)
    end = motion.sample(motion.duration)
    assert (float(end.position), float(end.velocity), float(end.acceleration)) == (
        target, 0.0, 0.0)
    return report


# The integrated end state within 1e-9 (m, m/s, m/s^2) per metre of scale; limits within
# a relative 1e-12 (rounding of a state taken from a running motion, as the planner allows).
END_BOUND = 1e-9
LIMIT_SLACK = 1e-12


def test_moves_from_states_end_at_the_target_keep_limits_and_the_jerk_rule():
    """Random limit sets, states and targets (ahead, behind, at the stopping point +-ulps)."""
    rng = np.random.default_rng(2024)
    worst, cases = 0.0, 0
    for _ in range(25):
        limits = _random_limits(rng)
        for state in _states(rng, limits, 6):
            stop = plan_stop(state, limits)
            assert stopping_position(state, limits) == stop.end_position
            _assert_kept(stop, stop.end_position, limits, (limits, state, 'stop'))
            targets = [float(rng.uniform(-40.0, 40.0)) for _ in range(3)]
            targets += [_steps(stop.end_position, n) for n in (-1000, -1, 1, 1000)]
            for target in targets:
                motion = plan_move(state, target, limits)
                report = _assert_kept(motion, target, limits, (limits, state, target))
                worst = max(worst, report['end'])
                cases += 1
    assert cases == 25 * 18 * 7
    assert worst <= 1e-9


def test_stopping_position_and_arrival_times_are_plan_moves():
    """Vectorised: each equals the scalar call (the same floats)."""
    rng = np.random.default_rng(7)
    for _ in range(5):
        limits = _random_limits(rng)
        states = _states(rng, limits, 4)
        p, v0, a0 = (np.array(x) for x in zip(*states))
        ends = stopping_position(MotionState(p, v0, a0), limits)
        assert ends.tolist() == [plan_stop(s, limits).end_position for s in states]
        targets = np.array([-12.0, 0.5, 9.0])
        arrivals = arrival_times(MotionState(p[:, None], v0[:, None], a0[:, None]), targets,
                                 limits, shaft=(-10.0, 10.0))
        for i, state in enumerate(states):
            for k, target in enumerate(targets.tolist()):
                motion = plan_move(state, target, limits)
                assert arrivals.duration[i, k] == motion.duration
                assert (arrivals.lowest[i, k], arrivals.highest[i, k]) == motion.extent
                assert arrivals.leaves_shaft[i, k] == (motion.extent[0] < -10.0 - SHAFT_SLACK_M
                                                       or motion.extent[1] > 10.0
                                                       + SHAFT_SLACK_M)


def test_extent_is_the_sampled_extremes_and_holds_the_turn_of_a_reversal():
    """Motion.extent (what the car's shaft bounds read) against zoomed-in samples.

    Stops, targets ahead and behind the stopping point (a reversal's turn is at the
    stopping point): the extent within 1e-9 m of the extremes found by refined sampling,
    and never inside them by more.
    """
    rng = np.random.default_rng(11)
    for _ in range(10):
        limits = _random_limits(rng)
        for state in _states(rng, limits, 3):
            stop = plan_stop(state, limits)
            direction = 1.0 if stop.end_position >= state.position else -1.0
            for motion in (stop, plan_move(state, stop.end_position - direction * 3.0, limits),
                           plan_move(state, stop.end_position + direction * 3.0, limits)):
                low, high = motion.extent
                sampled_low, sampled_high = refined_extremes(motion, count=501)
                assert abs(low - sampled_low) <= 1e-9 and abs(high - sampled_high) <= 1e-9
            turn = stop.end_position
            behind = plan_move(state, turn - direction * 3.0, limits).extent
            assert behind[0] <= turn + 1e-12 * abs(turn) and behind[1] >= turn - 1e-12 * abs(
                turn)


def test_at_the_thresholds_and_one_float_step_either_side():
    """Targets at each threshold of the plan from a state and 1, 2 float steps either side.

    The stopping point, where easing the braking turns to speeding up, where the reach and
    the slow-down get a constant phase, and full speed.
    """
    rng = np.random.default_rng(99)
    count = 0
    for _ in range(20):
        limits = _random_limits(rng)
        for state in _states(rng, limits, 3):
            for threshold in target_thresholds(state, limits):
                for n in (-2, -1, 0, 1, 2):
                    target = _steps(threshold, n)
                    _assert_kept(plan_move(state, target, limits), target, limits,
                                 (limits, state, threshold, n))
                    count += 1
    assert count == 2690  # (seeded) 538 thresholds, each and 4 neighbours


def test_no_slower_than_a_brute_force_search_of_the_template():
    """Ahead of the stopping point: the plan's time <= the best of a grid over a1, h1, a2.

    The grid's best comes within a few per cent of the plan (so the search is a real
    reference) and never below it by more than rounding (1e-9 s).
    """
    rng = np.random.default_rng(31)
    gaps = []
    for _ in range(6):
        limits = _random_limits(rng)
        for state in _states(rng, limits, 2)[::2]:
            if turn_acceleration(state, limits) is not None:
                continue  # a reversing brake: not the template ahead
            sign = four_jerk_moves.travel_sign(state.velocity, state.acceleration)
            v0, a0 = sign * state.velocity, sign * state.acceleration
            stop = plan_stop(state, limits).end_position
            for ahead in (0.3, 4.0, 30.0):
                target = stop + sign * ahead
                motion = plan_move(state, target, limits)
                best = brute_force_time(v0, a0, sign * (target - state.position), limits)
                assert motion.duration <= best + 1e-9, (limits, state, target, best)
                gaps.append((best - motion.duration) / motion.duration)
    assert len(gaps) == 54
    assert min(gaps) >= -1e-12 and max(gaps) <= 0.05


def test_the_docs_moving_state_example_runs():
    """docs/four_jerks.md's moving-state example runs and shows what its comments say."""
    text = (Path(__file__).resolve().parents[2] / 'docs' / 'four_jerks.md').read_text()
    (block,) = [b.split('```', 1)[0] for b in text.split('```python\n')[1:]
                if 'plan_move(state, 12.0' in b.split('```', 1)[0]]
    namespace = {}
    exec(compile(block, 'four_jerks.md', 'exec'), namespace)  # noqa: S102
    state, limits = namespace['state'], namespace['limits']
    assert [round(x, 4) for x in state] == [1.764, 1.44, 0.6]
    assert round(plan_move(state, 12.0, limits).duration, 4) == 8.3228
    assert round(plan_move(state, 1.0, limits).duration, 4) == 10.4846
    assert round(stopping_position(state, limits), 4) == 5.1639
    assert stopping_position(state, limits) == plan_stop(state, limits).end_position


def test_four_equal_jerks_agree_with_one_jerk_ahead_of_the_stopping_point():
    """Four equal jerks apart from max_jerk (the four-jerk path) against one-jerk plans.

    Ahead of the stopping point, states that stop without reversing: the same family, so
    the durations agree to 1e-13 relative and the stops' ends to 1e-13 m per metre; behind
    it the rules differ (the four-jerk reversal stops at the turn: never quicker).
    """
    rng = np.random.default_rng(8)
    compared = 0
    for _ in range(10):
        v, a, j = (float(x) for x in (rng.uniform(0.5, 6.0), rng.uniform(0.3, 2.0),
                                      rng.uniform(0.3, 3.0)))
        one = LiftLimits(v, a, j)
        four = LiftLimits(v, a, 2.0 * j, jerk_start=j, jerk_end_accel=j, jerk_start_decel=j,
                          jerk_stop=j)
        for state in _states(rng, one, 4):
            if turn_acceleration(state, four) is not None:
                continue
            stop_one, stop_four = plan_stop(state, one), plan_stop(state, four)
            assert abs(stop_one.end_position - stop_four.end_position) <= 1e-13 * (
                1.0 + abs(stop_one.end_position))
            sign = four_jerk_moves.travel_sign(state.velocity, state.acceleration)
            for ahead in (0.01, 1.0, 10.0, 50.0):
                target = stop_four.end_position + sign * ahead
                assert plan_move(state, target, four).duration == pytest.approx(
                    plan_move(state, target, one).duration, rel=1e-13, abs=0.0)
                compared += 1
            behind = stop_four.end_position - sign * 2.0
            assert (plan_move(state, behind, four).duration
                    >= plan_move(state, behind, one).duration * (1.0 - 1e-13))
    assert compared >= 200
