"""Tests of arrival_times (lift_kinematics.plan.arrival) against plan_move, case by case.

Durations must equal plan_move's to 1e-12 relative; the extreme positions are checked
against plan_move's motions sampled densely (and again finely around the sampled extreme).
"""

import math

import numpy as np
import pytest
from support.motion_cases import (
    edge_states, edge_velocity, interior_states, journey_states, motion_states, random_limits)
from support.constants import PAPER_LIMITS

from lift_kinematics import (arrival_times, Arrivals, LiftLimits, MotionState, plan_move,
                             stopping_position)
import lift_kinematics.plan.arrival
from lift_kinematics.plan.floors import SHAFT_SLACK_M
from lift_kinematics.plan.profile import A1, A2, U, VP

REFERENCE = lift_kinematics.plan.arrival._arrival_times_python


def case_states(rng, limits):
    """States of every kind for one limit set: (kind, MotionState) pairs."""
    states = ([('interior', s) for s in interior_states(rng, limits, 20)]
              + [('journey', x[0]) for x in journey_states(rng, limits, 8)]
              + [('motion', x[0]) for x in motion_states(rng, limits, 8)]
              + [('edge', s) for s in edge_states(rng, limits, 6)]
              + [('rest', MotionState(rng.uniform(-50.0, 50.0), 0.0, 0.0)) for _ in range(4)])
    # On the edge vn = v (where |v0| <= v there), a few ulps beyond.
    a0 = min(limits.max_acceleration, math.sqrt(limits.max_velocity * limits.max_jerk))
    v0 = edge_velocity(limits, a0)
    for steps in (1, 3):
        states.append(('edge', MotionState(1.0, v0 + steps * math.ulp(v0), a0)))
    return states


def case_targets(rng, states, limits):
    """Targets for each state: far, near and at the stopping point (+-ulps), behind."""
    stops = [stopping_position(s, limits) for s in states]
    targets = []
    for state, stop in zip(states, stops):
        side = rng.choice([-1.0, 1.0])
        ulps = [stop]
        for steps in (1, 2, 4):
            ulps += [stop + steps * math.ulp(stop), stop - steps * math.ulp(stop)]
        targets.append([state.position + side * 10.0 ** rng.uniform(-3.0, 2.5),
                        stop + side * 10.0 ** rng.uniform(-9.0, 0.0),
                        stop - side * 10.0 ** rng.uniform(-6.0, 1.0),  # the other way
                        rng.choice(ulps)])
    return targets


def random_groups(count, seed):
    """Yield (limits, kinds, states, targets) per limit set: one car per state."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        limits = PAPER_LIMITS if rng.random() < 0.2 else random_limits(rng)
        kinds, states = zip(*case_states(rng, limits))
        yield limits, kinds, states, case_targets(rng, states, limits)


def as_arrays(states):
    """Return a MotionState of (cars, 1) arrays from a list of MotionStates."""
    return MotionState(*(np.array(column)[:, None] for column in zip(*states)))


def test_durations_equal_plan_move_case_by_case():
    """Every kind of state and target: plan_move's duration to 1e-12 relative, case by case."""
    worst, exact, total, kinds, slow = 0.0, 0, 0, set(), set()
    for limits, group_kinds, states, targets in random_groups(300, seed=20261220):
        result = arrival_times(as_arrays(states), np.array(targets), limits)
        assert result.duration.shape == (len(states), 4)
        for state, row, durations in zip(states, targets, result.duration.tolist()):
            for target, duration in zip(row, durations):
                expected = plan_move(state, target, limits).duration
                error = abs(duration - expected) / expected if expected else abs(duration)
                assert error <= 1e-12, (state, target, limits, duration, expected)
                worst, exact, total = max(worst, error), exact + (duration == expected), total + 1
        kinds.update(group_kinds)
        slow.add(limits.max_acceleration ** 2 > limits.max_velocity * limits.max_jerk)
    assert kinds == {'interior', 'journey', 'motion', 'edge', 'rest'} and slow == {True, False}
    print(f'{total} cases: worst relative difference {worst:.3g}, {exact} bit for bit')


def test_extreme_scales_equal_plan_move():
    """Limits, positions and distances over six decades each way; one target per state."""
    rng = np.random.default_rng(13)
    for _ in range(200):
        scale = 10.0 ** rng.uniform(-3.0, 3.0)
        limits = LiftLimits(*(scale * rng.uniform(0.1, high) for high in (10.0, 2.5, 4.0)))
        states = [s._replace(position=s.position * scale * rng.uniform(0.0, 100.0))
                  for s in interior_states(rng, limits, 10)]
        targets = [s.position + rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-4.0, 3.0) * scale
                   for s in states]
        durations = arrival_times(MotionState(*(np.array(c) for c in zip(*states))),
                                  np.array(targets), limits).duration
        for state, target, duration in zip(states, targets, durations.tolist()):
            expected = plan_move(state, target, limits).duration
            assert duration == pytest.approx(expected, rel=1e-12, abs=0.0), (state, target)


def test_the_scalar_fallback_gives_the_same_durations(monkeypatch):
    """With one vectorised Newton step, most pieces go to the scalar solver: same results.

    (The reference, _arrival_times_python: the compiled loop has no vectorised steps.)
    """
    limits, _, states, targets = next(random_groups(1, seed=5))
    full = REFERENCE(as_arrays(states), np.array(targets), limits)
    handed = []
    scalar = lift_kinematics.plan.arrival.solve_piece
    monkeypatch.setattr(lift_kinematics.plan.arrival, '_NEWTON_STEPS', 1)
    monkeypatch.setattr(lift_kinematics.plan.arrival, 'solve_piece',
                        lambda *arguments: handed.append(1) or scalar(*arguments))
    short = REFERENCE(as_arrays(states), np.array(targets), limits)
    assert len(handed) >= 10
    np.testing.assert_array_equal(short.duration, full.duration)
    np.testing.assert_array_equal(short.lowest, full.lowest)


def test_vectorised_and_scalar_newton_agree_bit_for_bit(monkeypatch):
    """Every piece through the vectorised Newton, then every one through the scalar solver.

    The vectorised steps are the scalar routine's, so the results are the same bits; the
    pieces include every kind (u, a1 and a2 below the limit, vp with a1 = a2 = a). (The
    reference, _arrival_times_python: the compiled loop has no vectorised steps.)
    """
    groups = list(random_groups(8, seed=23))
    newton, kinds = lift_kinematics.plan.arrival._newton, set()

    def recording(member, kind, *arguments):
        kinds.update(kind.tolist())
        return newton(member, kind, *arguments)

    def run(vector_minimum):
        monkeypatch.setattr(lift_kinematics.plan.arrival, '_VECTOR_MINIMUM', vector_minimum)
        return [REFERENCE(as_arrays(states), np.array(targets), limits)
                for limits, _, states, targets in groups]
    monkeypatch.setattr(lift_kinematics.plan.arrival, '_newton', recording)
    monkeypatch.setattr(lift_kinematics.plan.arrival, '_NEWTON_STEPS', 100)
    vectorised = run(0)
    assert kinds == {U, A1, A2, VP}
    for ours, theirs in zip(vectorised, run(10 ** 9)):
        for field in ('duration', 'lowest', 'highest'):
            np.testing.assert_array_equal(getattr(ours, field), getattr(theirs, field))


def sampled_extremes(motion):
    """Return the lowest and highest positions sampled: a grid, then finely around each."""
    times = np.linspace(0.0, motion.duration, 4001)
    positions = motion.sample(times).position
    found = []
    for index in (np.argmin(positions), np.argmax(positions)):
        fine = np.linspace(times[max(index - 1, 0)], times[min(index + 1, times.size - 1)],
                           4001)
        found.append(np.concatenate((positions, motion.sample(fine).position)))
    return found[0].min(), found[1].max()


def test_extremes_and_shaft_flags_match_sampled_motions():
    """Lowest and highest positions as plan_move's motions sampled; flags as those imply."""
    rng = np.random.default_rng(7)
    crossings = 0
    for limits, _, states, targets in random_groups(40, seed=11):
        targets = np.array(targets)
        low, high = rng.uniform(-60.0, 0.0), rng.uniform(0.0, 60.0)
        result = arrival_times(as_arrays(states), targets, limits, shaft=(low, high))
        for i, state in enumerate(states):
            for k, target in enumerate(targets[i].tolist()):
                motion = plan_move(state, target, limits)
                lowest, highest = sampled_extremes(motion)
                scale = max(abs(state.position), abs(target), 1.0)
                ours = result.lowest[i, k], result.highest[i, k]
                assert ours[0] <= lowest + 1e-12 * scale and ours[1] >= highest - 1e-12 * scale
                assert abs(ours[0] - lowest) <= 1e-10 * scale, (state, target, limits)
                assert abs(ours[1] - highest) <= 1e-10 * scale, (state, target, limits)
                crossings += ours[0] < min(state.position, target) - 1e-6
                crossings += ours[1] > max(state.position, target) + 1e-6
                if min(abs(lowest - low), abs(highest - high)) > SHAFT_SLACK_M + 1e-9:
                    expected = lowest < low - SHAFT_SLACK_M or highest > high + SHAFT_SLACK_M
                    assert result.leaves_shaft[i, k] == expected
    assert crossings >= 100  # motions that overshoot their ends, both ways


def test_extremes_equal_the_motions_own_extent():
    """The vectorised extremes and the car's scalar Motion.extent agree to 1e-12 (scaled)."""
    for limits, _, states, targets in random_groups(30, seed=5):
        result = arrival_times(as_arrays(states), np.array(targets), limits)
        for i, state in enumerate(states):
            for k, target in enumerate(targets[i]):
                low, high = plan_move(state, float(target), limits).extent
                scale = max(abs(state.position), abs(target), 1.0)
                assert abs(result.lowest[i, k] - low) <= 1e-12 * scale, (state, target)
                assert abs(result.highest[i, k] - high) <= 1e-12 * scale, (state, target)


def threshold_bound(value, side):
    """Return b with b -+ SHAFT_SLACK_M == value as float64 rounds it (side -1: low, +1: high)."""
    bound = value - side * SHAFT_SLACK_M
    while bound + side * SHAFT_SLACK_M != value:
        bound = np.nextafter(bound, (value - (bound + side * SHAFT_SLACK_M)) * math.inf)
    return float(bound)


def test_shaft_flags_at_the_threshold_and_ulps_around_it():
    """A motion exactly SHAFT_SLACK_M beyond a bound stays in; one float step more leaves."""
    state, target = MotionState(2.0, -1.5, 0.5), 17.25  # moving down, then up
    result = arrival_times(state, target, PAPER_LIMITS)
    assert result.lowest < 1.0 and result.highest == target  # turns below its start
    for side, extreme in ((-1.0, float(result.lowest)), (1.0, float(result.highest))):
        bound = threshold_bound(extreme, side)
        for steps, leaves in ((0, False), (1, False), (-1, True), (-3, True)):
            moved = bound
            for _ in range(abs(steps)):
                moved = np.nextafter(moved, math.copysign(math.inf, side * steps))
            shaft = (float(moved), 100.0) if side < 0 else (-100.0, float(moved))
            flag = arrival_times(state, target, PAPER_LIMITS, shaft=shaft).leaves_shaft
            assert bool(flag) == leaves, (side, steps)
    assert not arrival_times(state, target, PAPER_LIMITS).leaves_shaft


def test_reversal_overshoots_then_comes_back():
    """Moving up fast to a floor behind: highest beyond the start, lowest at the target."""
    state = MotionState(10.0, 2.5, 0.0)
    result = arrival_times(state, np.array([3.0, 10.0, 30.0]), PAPER_LIMITS, shaft=(0.0, 30.0))
    stop = stopping_position(state, PAPER_LIMITS)  # 13.75 m: reversing turns short of it
    highest = sampled_extremes(plan_move(state, 3.0, PAPER_LIMITS))[1]
    assert result.highest.tolist()[:2] == pytest.approx([highest, highest], abs=1e-12)
    assert 13.0 < highest < stop
    assert result.lowest.tolist() == [3.0, 10.0, 10.0]
    assert result.highest[2] == 30.0 and result.leaves_shaft.tolist() == [False] * 3
    assert arrival_times(state, 3.0, PAPER_LIMITS, shaft=(0.0, highest - 1e-6)).leaves_shaft


def test_shapes_and_broadcasting():
    """Results have the broadcast shape of the state fields and the targets."""
    floors = np.arange(5) * 3.5
    cars = MotionState(np.array([[0.0], [7.0], [14.0]]), np.array([[0.0], [1.0], [-2.0]]),
                       0.25)
    result = arrival_times(cars, floors, PAPER_LIMITS, shaft=(0.0, 14.0))
    assert isinstance(result, Arrivals)
    for field in result:
        assert field.shape == (3, 5)
    assert result.leaves_shaft.dtype == bool
    for i, p in enumerate([0.0, 7.0, 14.0]):
        for k, target in enumerate(floors.tolist()):
            state = MotionState(p, [0.0, 1.0, -2.0][i], 0.25)
            assert result.duration[i, k] == pytest.approx(
                plan_move(state, target, PAPER_LIMITS).duration, rel=1e-12)
    one = arrival_times(MotionState(1.0, 0.5, 0.0), 10.0, PAPER_LIMITS)
    assert one.duration.shape == () and one.duration == pytest.approx(
        plan_move(MotionState(1.0, 0.5, 0.0), 10.0, PAPER_LIMITS).duration, rel=1e-12)
    assert arrival_times(MotionState([1.0, 2.0], 0.0, 0.0), [[5.0], [6.0], [7.0]],
                         PAPER_LIMITS).duration.shape == (3, 2)
    assert arrival_times(MotionState(np.zeros(0), 0.0, 0.0), 1.0,
                         PAPER_LIMITS).duration.shape == (0,)
    rest = arrival_times(MotionState(2.0, 0.0, 0.0), 2.0, PAPER_LIMITS)
    assert rest.duration == 0.0 and rest.lowest == rest.highest == 2.0


@pytest.mark.parametrize('change, message', [
    (dict(position=math.nan), r'case \(1, 2\): position must be finite'),
    (dict(velocity=math.inf), r'case \(1, 0\): velocity must be finite'),
    (dict(velocity=2.6), r'case \(1, 0\): velocity 2.6 m/s exceeds max_velocity 2.5'),
    (dict(acceleration=-1.1), r'case \(1, 0\): acceleration -1.1 m/s.2 exceeds'),
    (dict(velocity=2.3, acceleration=0.9), r'case \(1, 0\): .* carries the speed to 2.5025'),
])
def test_bad_states_name_the_first_bad_case(change, message):
    """A state that is not finite or cannot keep the limits: ValueError naming its case."""
    fields = {name: np.full((3, 3), 0.5) for name in MotionState._fields}
    for name, value in change.items():
        if name == 'position':  # one case only: the first bad one is not in the first column
            fields[name][1, 2] = fields[name][2, 0] = value
        else:
            fields[name][1:] = value
    with pytest.raises(ValueError, match=message):
        arrival_times(MotionState(**fields), np.array([3.0, 6.0, 9.0]), PAPER_LIMITS)


def test_bad_targets_shafts_and_types():
    """Targets not finite or too far, bad shafts, wrong types: refused clearly."""
    cars = MotionState(np.array([[0.0], [1.0]]), 0.0, 0.0)
    with pytest.raises(ValueError, match=r'case \(1, 1\): target nan m must be finite'):
        arrival_times(cars, np.array([[1.0, 2.0], [3.0, math.nan]]), PAPER_LIMITS)
    with pytest.raises(ValueError, match=r'case \(0, 0\): target inf m'):
        arrival_times(cars, math.inf, PAPER_LIMITS)
    with pytest.raises(ValueError, match='too far'):
        arrival_times(MotionState(-1e308, 1.0, 0.0), 1e308, PAPER_LIMITS)
    with pytest.raises(ValueError, match='broadcast'):
        arrival_times(MotionState(np.zeros(3), 0.0, 0.0), np.zeros(2), PAPER_LIMITS)
    with pytest.raises(ValueError, match='numbers or arrays that broadcast'):
        arrival_times(MotionState('high', 0.0, 0.0), 1.0, PAPER_LIMITS)
    with pytest.raises(ValueError, match=r'case \(\): position must be finite'):
        arrival_times(MotionState(None, 0.0, 0.0), 1.0, PAPER_LIMITS)  # None is NaN
    with pytest.raises(ValueError, match='longer than float64'):
        arrival_times(MotionState(0.0, 0.0, 0.0), 1e300, LiftLimits(1e-10, 1.0, 1.0))
    for shaft, message in (((math.nan, 1.0), 'shaft low must be finite'),
                           ((2.0, 1.0), 'above'), ((0.0,), 'shaft must be')):
        with pytest.raises(ValueError, match=message):
            arrival_times(cars, 1.0, PAPER_LIMITS, shaft=shaft)
    with pytest.raises(TypeError, match='MotionState'):
        arrival_times((0.0, 0.0, 0.0), 1.0, PAPER_LIMITS)
    with pytest.raises(TypeError, match='LiftLimits'):
        arrival_times(cars, 1.0, (2.5, 1.0, 2.0))
