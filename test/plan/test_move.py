"""Tests of motion from a moving state (lift_kinematics.plan.move) against ruckig and integration.

ruckig (pinned in requirements-dev.txt) is imported plainly: without it these tests fail.
ruckig plans a state exactly on the edge of the limits (v0 + a0|a0|/(2j) = +-v, as the
library's own motions pass through) as if it were beyond it, with a detour; such states are
compared with ruckig from the state shrunk by 1e-12 towards rest, and with the remainder of
the motion they come from exactly.
"""

import math

import numpy as np
import pytest
import ruckig
from support.motion_cases import GL_NODES, GL_WEIGHTS

from lift_kinematics import (LiftLimits, MotionState, plan_journey, plan_move, plan_stop,
                             stopping_position)
from support.constants import PAPER_LIMITS
from support.motion_cases import (
    edge_states, edge_velocity, interior_states, journey_states, motion_states, random_limits,
    refined_extremes)

SHRINK = 1.0 - 1e-12  # moves an edge state strictly inside the limits, for ruckig


class Ruckig:
    """ruckig's 1-DoF time-optimal trajectory to rest at a target, or its shortest stop."""

    def __init__(self):
        """Hold one generator, input and trajectory for all calls."""
        self.generator, self.input = ruckig.Ruckig(1), ruckig.InputParameter(1)
        self.trajectory = ruckig.Trajectory(1)

    def plan(self, state, limits, target=None, shrink=1.0):
        """Plan from ``state`` (velocity and acceleration times ``shrink``); return self."""
        parameters = self.input
        parameters.control_interface = (ruckig.ControlInterface.Velocity if target is None
                                        else ruckig.ControlInterface.Position)
        parameters.current_position = [state.position]
        parameters.current_velocity = [state.velocity * shrink]
        parameters.current_acceleration = [state.acceleration * shrink]
        parameters.target_position = [0.0 if target is None else target]
        parameters.target_velocity, parameters.target_acceleration = [0.0], [0.0]
        parameters.max_velocity = [limits.max_velocity]
        parameters.max_acceleration = [limits.max_acceleration]
        parameters.max_jerk = [limits.max_jerk]
        result = self.generator.calculate(parameters, self.trajectory)
        assert result == ruckig.Result.Working, (state, target, limits, result)
        return self

    @property
    def duration(self):
        """Duration of the last plan, s."""
        return self.trajectory.duration

    def at(self, times):
        """Position, velocity, acceleration of the last plan at ``times`` (rows)."""
        return np.array([[x[0] for x in self.trajectory.at_time(t)] for t in times])


def shrink_for_ruckig(state, limits):
    """SHRINK for a state within 1e-9 of the velocity or acceleration edge, else 1."""
    v, a, j = limits.max_velocity, limits.max_acceleration, limits.max_jerk
    v0, a0 = state.velocity, state.acceleration
    speed = max(abs(v0), abs(v0 + a0 * abs(a0) / (2.0 * j)))
    return SHRINK if speed > v * (1.0 - 1e-9) or abs(a0) > a * (1.0 - 1e-9) else 1.0


def random_cases(count, seed, group=50):
    """Yield (kind, state, target, limits, shrink for ruckig), ``group`` per limit set.

    A group: 25 random states, 10 of one running journey, 10 of one running motion, 5 on
    the edge. Targets: far (1 mm to 300 m), or within 1 nm to 1 m of the stopping point.
    Near the stopping point the duration grows like a root of the distance beyond it, so a
    state shrunk for ruckig gets far targets only.
    """
    rng = np.random.default_rng(seed)
    for _ in range(count // group):
        limits = random_limits(rng)
        states = ([('interior', state) for state in interior_states(rng, limits, 25)]
                  + [('journey', x[0]) for x in journey_states(rng, limits, 10)]
                  + [('motion', x[0]) for x in motion_states(rng, limits, 10)]
                  + [('edge', state) for state in edge_states(rng, limits, 5)])
        shrinks = [shrink_for_ruckig(state, limits) for _, state in states]
        columns = [np.array(column) for column in zip(*(state for _, state in states))]
        sides = rng.choice([-1.0, 1.0], len(states))
        far = columns[0] + sides * 10.0 ** rng.uniform(-3.0, 2.5, len(states))
        near = stopping_position(MotionState(*columns), limits) + sides * 10.0 ** rng.uniform(
            -9.0, 0.0, len(states))
        use_near = (rng.random(len(states)) < 0.3) & (np.array(shrinks) == 1.0)
        targets = np.where(use_near, near, far).tolist()
        for (kind, state), target, shrink in zip(states, targets, shrinks):
            yield kind, state, target, limits, shrink


def test_durations_match_ruckig_on_100k_cases():
    """100,000 states and targets: durations equal ruckig's to 1e-9 relative."""
    reference = Ruckig()
    kinds = {}
    worst = 0.0
    for kind, state, target, limits, shrink in random_cases(100_000, seed=20261216):
        motion = plan_move(state, target, limits)
        expected = reference.plan(state, limits, target, shrink).duration
        error = abs(motion.duration - expected) / expected
        assert error <= 1e-9, (state, target, limits, motion.duration, expected)
        worst = max(worst, error)
        kinds[kind] = kinds.get(kind, 0) + 1
    assert sum(kinds.values()) == 100_000 and min(kinds.values()) >= 10_000, kinds
    print(f'worst relative duration error {worst:.3g} over {kinds}')


def integrate(motion, steps_per_phase=3):
    """Integrate the motion's jerk by Gauss-Legendre from its start state through every phase.

    Returns the grid and the integrated A, V, D on it.
    """
    boundaries = np.concatenate(([0.0], motion.switch_times))
    edges = np.unique(np.concatenate([np.linspace(lo, hi, steps_per_phase + 1)
                                      for lo, hi in zip(boundaries[:-1], boundaries[1:])]))
    widths = np.diff(edges)
    jerk = motion.sample(edges[:-1, None] + widths[:, None] * GL_NODES).jerk @ GL_WEIGHTS
    # Constant jerk on each interval: exact Taylor steps, summed from the start state.
    state = motion.state
    acc = state.acceleration + np.concatenate(([0.0], np.cumsum(jerk * widths)))
    vel = state.velocity + np.concatenate((
        [0.0], np.cumsum(widths * (acc[:-1] + 0.5 * jerk * widths))))
    pos = state.position + np.concatenate((
        [0.0], np.cumsum(widths * (vel[:-1] + widths * (0.5 * acc[:-1] + jerk * widths / 6)))))
    return edges, acc, vel, pos


def test_samples_match_ruckig_and_integration():
    """A, V, D against ruckig and integrated jerk; limits kept; exact start, end, continuity."""
    reference = Ruckig()
    for kind, state, target, limits, shrink in random_cases(1000, seed=8):
        v, a, j = limits.max_velocity, limits.max_acceleration, limits.max_jerk
        motion = plan_move(state, target, limits)
        duration, switches = motion.duration, motion.switch_times
        eps = 1e-10 * duration
        uniform = np.linspace(0.0, duration, 25)
        grid, acc, vel, pos = integrate(motion)
        # One call for all: uniform grid, integration grid, ends, both sides of each switch.
        s = motion.sample(np.concatenate((uniform, grid, [0.0, duration, duration + 1.0],
                                          np.maximum(switches - eps, 0.0), switches + eps)))
        parts = np.cumsum([25, grid.size, 3, switches.size])
        theirs = reference.plan(state, limits, target, shrink).at(uniform)
        scale = max(abs(state.position), abs(target), 1.0)
        for column, values, limit in ((0, s.position, scale), (1, s.velocity, v),
                                      (2, s.acceleration, a)):
            ours, integrated, ends, left, right = np.split(values, parts)
            assert np.max(np.abs(ours - theirs[:, column])) <= 1e-7, (state, target, limits)
            assert np.max(np.abs(integrated - (pos, vel, acc)[column])) <= 1e-9 * limit, (
                state, target, limits)
            assert ends.tolist() == ([state.position, target, target] if column == 0
                                     else [state[column], 0.0, 0.0])
            rate = (v, a, j)[column]  # the largest |derivative|
            assert np.all(np.abs(right - left) <= 2 * rate * eps + 1e-12 * limit)
            if column:
                assert np.all(np.abs(values) <= limit * (1 + 1e-12))
        assert np.all(np.abs(s.jerk) <= j)


def test_from_rest_is_peters_journey():
    """From rest: plan_journey's condition and switch times exactly, positions to rounding."""
    rng = np.random.default_rng(3)
    conditions = set()
    for _ in range(600):
        limits = random_limits(rng)
        start = rng.uniform(-100.0, 100.0)
        target = start + rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-3.0, 2.5)
        motion = plan_move(MotionState(start, 0.0, 0.0), target, limits)
        journey = plan_journey(target - start, limits)
        assert motion.condition == journey.condition
        assert motion.switch_times.tolist() == journey.switch_times.tolist()
        assert motion.duration == journey.duration
        times = np.linspace(-0.5, journey.duration + 0.5, 41)
        ours, peters = motion.sample(times), journey.sample(times)
        assert ours.jerk.tolist() == peters.jerk.tolist()
        assert np.max(np.abs(ours.acceleration - peters.acceleration)) <= 1e-12
        assert np.max(np.abs(ours.velocity - peters.velocity)) <= 1e-12
        assert np.max(np.abs(ours.position - start - peters.position)) <= 1e-12 * max(
            abs(start), abs(target))
        conditions.add(journey.condition)
    assert conditions == {'A', 'B', 'C'}
    # No distance: no motion, at rest where it is.
    for motion in (plan_move(MotionState(2.0, 0.0, 0.0), 2.0, PAPER_LIMITS),
                   plan_stop(MotionState(2.0, 0.0, 0.0), PAPER_LIMITS)):
        s = motion.sample([0.0, 1.0])
        assert motion.duration == 0.0 and s.position.tolist() == [2.0, 2.0]
        assert s.velocity.tolist() == [0.0, 0.0] and s.jerk.tolist() == [0.0, 0.0]
    assert stopping_position(MotionState(2.0, 0.0, 0.0), PAPER_LIMITS) == 2.0


def test_extreme_scales_match_ruckig():
    """Limits, positions and distances over six decades each way: as ruckig, limits kept."""
    reference = Ruckig()
    rng = np.random.default_rng(13)
    for _ in range(300):
        scale = 10.0 ** rng.uniform(-3.0, 3.0)
        limits = LiftLimits(*(scale * rng.uniform(0.1, high) for high in (10.0, 2.5, 4.0)))
        (state,) = interior_states(rng, limits, 1)
        state = state._replace(position=state.position * scale * rng.uniform(0.0, 100.0))
        target = state.position + rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-4.0, 3.0) * (
            scale)
        motion = plan_move(state, target, limits)
        expected = reference.plan(state, limits, target).duration
        assert abs(motion.duration - expected) <= 1e-9 * expected, (state, target, limits)
        s = motion.sample(np.append(np.linspace(0.0, motion.duration, 50), motion.switch_times))
        assert s.position[49] == target
        assert np.all(np.abs(s.velocity) <= limits.max_velocity * (1 + 1e-12))
        assert np.all(np.abs(s.acceleration) <= limits.max_acceleration * (1 + 1e-12))


@pytest.mark.parametrize('source', [journey_states, motion_states])
def test_replanning_from_own_states_continues_the_motion(source):
    """From a state a motion passes through, re-planning to its target gives its remainder."""
    rng = np.random.default_rng(11)
    for _ in range(300):
        limits = random_limits(rng)
        for state, target, remaining in source(rng, limits, 10):
            motion = plan_move(state, target, limits)
            assert motion.duration == pytest.approx(remaining, rel=1e-12, abs=1e-12)
            assert motion.sample(motion.duration).position == target


def test_stop_matches_ruckig_velocity_control():
    """plan_stop and stopping_position against ruckig's time-optimal stop (velocity control)."""
    reference = Ruckig()
    rng = np.random.default_rng(5)
    states, ends = [], []
    for group in range(150):
        limits = PAPER_LIMITS if group < 50 else random_limits(rng)
        # Shrinking also puts journey states with v0 + a0|a0|/(2j) = 0 (up to rounding, in
        # their last phase) on the braking side.
        cases = ([(state, 1.0) for state in interior_states(rng, limits, 16)]
                 + [(x[0], SHRINK) for x in journey_states(rng, limits, 4)])
        for state, shrink in cases:
            stop = plan_stop(state, limits)
            reference.plan(state, limits, shrink=shrink)
            assert abs(stop.duration - reference.duration) <= 1e-9 * reference.duration + 1e-12
            times = np.linspace(0.0, stop.duration, 11)
            theirs = reference.at(np.append(times, reference.duration))
            assert abs(stop.end_position - theirs[-1, 0]) <= 1e-9, (state, limits)
            assert stopping_position(state, limits) == stop.end_position
            assert np.max(np.abs(stop.sample(times).velocity - theirs[:-1, 1])) <= 1e-7
            if limits is PAPER_LIMITS:
                states.append(state)
                ends.append(stop.end_position)
    # Vectorised over arrays of states: the same values as one by one.
    columns = [np.array(column) for column in zip(*states)]
    np.testing.assert_allclose(stopping_position(MotionState(*columns), PAPER_LIMITS), ends,
                               rtol=0, atol=1e-12)
    grid = stopping_position(MotionState(0.0, np.linspace(-2, 2, 5)[:, None],
                                         np.linspace(-0.5, 0.5, 3)), PAPER_LIMITS)
    assert grid.shape == (5, 3) and grid[2, 1] == 0.0


def test_stop_from_its_own_states_ends_in_the_same_place():
    """A stop sampled anywhere stops at the same position (stopping_position is invariant)."""
    state = MotionState(3.5, 2.1, 0.3)
    stop = plan_stop(state, PAPER_LIMITS)
    times = np.linspace(0.0, stop.duration, 50)
    s = stop.sample(times)
    ahead = stopping_position(MotionState(s.position, s.velocity, s.acceleration), PAPER_LIMITS)
    np.testing.assert_allclose(ahead, stop.end_position, rtol=0, atol=1e-13)
    assert np.all(s.velocity >= 0.0)  # a stop never reverses


def test_target_at_the_stopping_point_is_the_stop():
    """A target at the stopping point (up to rounding) is reached by the shortest stop."""
    for state in [MotionState(3.5, 1.2, 0.4), MotionState(-2.0, -2.5, 0.0),
                  MotionState(0.0, 0.3, -1.0), MotionState(10.0, 2.25, 1.0)]:
        stop = plan_stop(state, PAPER_LIMITS)
        for target in [stop.end_position, np.nextafter(stop.end_position, math.inf)]:
            motion = plan_move(state, target, PAPER_LIMITS)
            assert motion.duration == stop.duration
            assert motion.sample(motion.duration).position == target


def test_target_behind_reverses_through_zero_velocity():
    """Moving up with a target behind: one reversal, no dwell, A continuous, as ruckig."""
    state = MotionState(3.5, 2.0, 0.5)
    motion = plan_move(state, 1.0, PAPER_LIMITS)
    s = motion.sample(np.linspace(0.0, motion.duration, 20001))
    signs = np.sign(s.velocity[1:-1])
    assert signs[0] == 1 and signs[-1] == -1 and np.count_nonzero(np.diff(signs)) == 1
    crossing = np.flatnonzero(np.diff(signs))[0]
    assert s.acceleration[crossing + 1] < -0.5  # passes zero velocity while decelerating
    assert np.max(np.abs(np.diff(s.acceleration))) <= 2.0 * motion.duration / 20000 * 1.001
    assert motion.duration == pytest.approx(Ruckig().plan(state, PAPER_LIMITS, 1.0).duration,
                                            rel=1e-12)


def test_sampling_before_and_after():
    """Before t = 0 the state is held (jerk 0); after the end, rest at the target."""
    state = MotionState(3.5, 1.2, 0.4)
    motion = plan_move(state, 17.5, PAPER_LIMITS)
    s = motion.sample([-1.0, -1e-300, 0.0, motion.duration, 1e9])
    assert s.position.tolist() == [3.5, 3.5, 3.5, 17.5, 17.5]
    assert s.velocity.tolist() == [1.2, 1.2, 1.2, 0.0, 0.0]
    assert s.acceleration.tolist() == [0.4, 0.4, 0.4, 0.0, 0.0]
    assert s.jerk.tolist() == [0.0, 0.0, float(motion.sample(1e-9).jerk), 0.0, 0.0]
    assert motion.sample(2.0).position.shape == ()
    assert motion.sample(np.zeros((2, 3))).velocity.shape == (2, 3)
    assert motion.state_at(0.0) == state
    with pytest.raises(ValueError, match='finite'):
        motion.sample([0.0, math.nan])
    with pytest.raises(ValueError):
        motion.switch_times[0] = 1.0
    with pytest.raises(AttributeError):
        motion.duration = 1.0
    assert repr(motion).startswith('Motion(state=MotionState(position=3.5')


BEYOND_BY_FAR = [
    (MotionState(0.0, 2.6, 0.0), 'velocity 2.6 m/s exceeds max_velocity 2.5'),
    (MotionState(0.0, -2.6, 0.0), 'velocity -2.6 m/s exceeds max_velocity 2.5'),
    (MotionState(0.0, 0.0, 1.1), 'acceleration 1.1 m/s.2 exceeds max_acceleration 1.0'),
    (MotionState(0.0, 2.3, 0.9), 'carries the speed to 2.5025 m/s .* beyond max_velocity 2.5'),
    (MotionState(0.0, -2.3, -0.9), 'carries the speed to 2.5025 m/s'),
]
BEYOND_BY_LITTLE = [
    (MotionState(0.0, edge_velocity(PAPER_LIMITS, 0.5) * (1 + 1e-9), 0.5), 'carries'),
    (MotionState(0.0, 2.5 * (1 + 1e-9), 0.0), 'exceeds max_velocity'),
    (MotionState(0.0, 0.0, -1.0 - 1e-9), 'exceeds max_acceleration'),
]


@pytest.mark.parametrize('state, message', BEYOND_BY_FAR + BEYOND_BY_LITTLE)
def test_states_beyond_the_limits_are_refused(state, message):
    """A state from which the limits cannot be kept is refused, saying why, by all three."""
    for plan in (lambda: plan_move(state, 10.0, PAPER_LIMITS),
                 lambda: plan_stop(state, PAPER_LIMITS),
                 lambda: stopping_position(state, PAPER_LIMITS),
                 lambda: stopping_position(MotionState(*([0.0, x] for x in state)),
                                           PAPER_LIMITS)):
        with pytest.raises(ValueError, match=message):
            plan()
    if (state, message) not in BEYOND_BY_FAR:
        return
    # ruckig does not refuse these: it plans a detour that leaves the limits.
    reference = Ruckig().plan(state, PAPER_LIMITS, 10.0)
    s = reference.at(np.linspace(0.0, reference.duration, 2001))
    assert np.max(np.abs(s[:, 1])) > 2.5 or np.max(np.abs(s[:, 2])) > 1.0


@pytest.mark.parametrize('a0', [1.0, 0.5, 0.0, -0.5, -1.0])
@pytest.mark.parametrize('direction', [1.0, -1.0])
def test_states_on_the_edge_are_accepted(a0, direction):
    """On the edge and a few ulps beyond (rounding of a running motion): planned, as on it."""
    limits = PAPER_LIMITS
    v0 = edge_velocity(limits, a0, direction)
    if abs(v0) > limits.max_velocity:  # a0 points inwards: the edge is |v0| = v
        v0 = direction * limits.max_velocity
    for steps in range(-4, 5):
        velocity = v0
        for _ in range(abs(steps)):
            velocity = np.nextafter(velocity, math.copysign(math.inf, steps))
        state = MotionState(1.0, float(velocity), a0)
        for target in (-30.0, 1.0, 30.0):
            motion = plan_move(state, target, limits)
            s = motion.sample(np.linspace(0.0, motion.duration, 501))
            assert np.max(np.abs(s.velocity)) <= limits.max_velocity * (1 + 1e-12)
            assert s.position[-1] == target
        stopping_position(state, limits)


@pytest.mark.parametrize('bad', [math.nan, math.inf, '1', None])
def test_bad_inputs(bad):
    """Non-finite or non-numeric values and wrong types are refused clearly."""
    state = MotionState(3.5, 1.2, 0.4)
    with pytest.raises(ValueError, match='target'):
        plan_move(state, bad, PAPER_LIMITS)
    for field in MotionState._fields:
        with pytest.raises(ValueError, match=field):
            plan_move(state._replace(**{field: bad}), 1.0, PAPER_LIMITS)
    with pytest.raises(TypeError, match='MotionState'):
        plan_move((3.5, 1.2, 0.4), 1.0, PAPER_LIMITS)
    with pytest.raises(TypeError, match='LiftLimits'):
        plan_stop(state, (2.5, 1.0, 2.0))
    with pytest.raises(ValueError, match='too far'):
        plan_move(MotionState(-1e308, 1.0, 0.0), 1e308, PAPER_LIMITS)


def test_extent_matches_sampling_and_integration():
    """Motion.extent against dense sampling, a refined velocity zero and integrated jerk.

    Seeded random states (interior, running journeys and motions, on the limit edges) and
    targets (far, and within 1 m of the stopping point), reversals and stops included: the
    extent encloses every sample and every integrated position, and equals the refined
    extremes to 1e-12 relative.
    """
    reversals = 0
    for index, (kind, state, target, limits, _) in enumerate(random_cases(600, seed=1414)):
        motion = plan_stop(state, limits) if index % 5 == 0 else plan_move(state, target, limits)
        low, high = motion.extent
        scale = 1e-12 * max(1.0, abs(low), abs(high))
        times = np.linspace(0.0, motion.duration, 4001)
        s = motion.sample(times)
        assert low - scale <= s.position.min() and s.position.max() <= high + scale
        if motion.duration > 0.0:
            _, _, _, integrated = integrate(motion, steps_per_phase=10)
            tolerance = 1e-9 * max(1.0, abs(low), abs(high))  # the integration's own error
            assert low - tolerance <= integrated.min() and integrated.max() <= high + tolerance
        expected = refined_extremes(motion, count=1001, zooms=5)
        assert abs(low - expected[0]) <= scale and abs(high - expected[1]) <= scale, \
            (kind, state, target, limits, motion.extent, expected)
        reversals += bool(np.any(s.velocity > 0.0) and np.any(s.velocity < 0.0))
    assert reversals > 90, reversals


def test_extent_closed_forms():
    """Extents computed here by hand: from rest, a stop, a reversal from cruise, a dip.

    From rest the motion is monotone: (start, end) exactly. A reversal from cruise at v
    (a0 = 0) to a target far behind: jerk to a in a/j, braking held at a until V = 0, at
    v a/j - a^3/(6 j^2) + (v - a^2/(2j))^2/(2a) beyond the start. A car going down at
    0.2 m/s braking at 1 m/s^2 stops by easing at once (V = -0.2 + t - t^2): its lowest
    point is where that velocity is 0.
    """
    v, a, j = PAPER_LIMITS.max_velocity, PAPER_LIMITS.max_acceleration, PAPER_LIMITS.max_jerk
    assert plan_move(MotionState(3.5, 0.0, 0.0), -2.0, PAPER_LIMITS).extent == (-2.0, 3.5)
    assert plan_move(MotionState(3.5, 0.0, 0.0), 3.5, PAPER_LIMITS).extent == (3.5, 3.5)
    stop = plan_stop(MotionState(1.0, 2.0, 0.5), PAPER_LIMITS)
    assert stop.extent == (1.0, stop.end_position)
    for sign in (1.0, -1.0):
        state = MotionState(sign * 10.0, sign * v, 0.0)
        reach = v * a / j - a ** 3 / (6 * j * j) + (v - a * a / (2 * j)) ** 2 / (2 * a)
        low, high = plan_move(state, -sign * 20.0, PAPER_LIMITS).extent
        if sign > 0:
            assert high == pytest.approx(10.0 + reach, abs=1e-13) and low == -20.0
        else:
            assert low == pytest.approx(-10.0 - reach, abs=1e-13) and high == 20.0
    t = (1.0 - math.sqrt(1.0 - 4.0 * 0.2)) / 2.0  # -0.2 + t - j t^2 / 2 = 0, j = 2
    dip = 5.0 - 0.2 * t + 0.5 * t * t - t ** 3 / 3.0
    stop = plan_stop(MotionState(5.0, -0.2, 1.0), PAPER_LIMITS)
    assert stop.extent[0] == pytest.approx(dip, abs=1e-14)
    assert stop.extent[1] == 5.0 and dip < stop.end_position < 5.0  # it comes back up


def test_a_stop_is_the_motion_to_its_own_end():
    """From a moving state, plan_move to plan_stop's end is plan_stop, bit for bit.

    So a stop that ends elsewhere (the car's stop near an end of the shaft) is told apart
    from the shortest stop by its end alone, and both rebuild with plan_move.
    """
    count = 0
    for _, state, _, limits, _ in random_cases(2000, seed=1407):
        if state.velocity == 0.0 and state.acceleration == 0.0:
            continue
        stop = plan_stop(state, limits)
        motion = plan_move(state, stop.end_position, limits)
        assert (motion.end_position, motion.duration) == (stop.end_position, stop.duration)
        assert motion.switch_times.tolist() == stop.switch_times.tolist()
        times = np.linspace(0.0, stop.duration, 7)
        assert np.array_equal(np.array(motion.sample(times)), np.array(stop.sample(times)))
        count += 1
    assert count > 1600
