"""Real-node tests of the lift car: ~/go_to_floor, ~/stop and ~/car_state (conftest.py).

One node (the config YAML's building, quicker ratings) runs one scenario of every goal
outcome: arrive, the floor it rests at, unknown floor, above a rating, preempt ahead, preempt
behind (a reversal), below the current speed, cancel, stop, and a stop at rest. It runs under
the test's sim clock, ticked in lockstep with the stream (sim_clock.py): as fast as both
processes keep up, and each trigger acts at the first tick past it. The stream runs at
RATE_HZ, half the config's rate: every check holds at any rate, and the lockstep costs
per tick. The test
then rebuilds, with the library alone, every motion the stream followed: each from the
previous motion's exact state at the instant the stream says the next one started, planned
from what the test asked for. Every ~/reference and ~/car_state message must equal that
chain exactly at its stamp, and every feedback message the goal's motion at its time.
"""

from dataclasses import dataclass

from support.car_client import CarClient
from lift_kinematics import (
    LiftLimits, MotionState, plan_journey, plan_move, plan_stop, stopping_position)
from lift_kinematics.car.controller import CAR_STATE_CHECK_NS
from lift_kinematics.plan.knots import trajectory_knots
from lift_kinematics_interfaces.msg import CarState, Journey
import numpy as np
import pytest
from support.sim_clock import SimClock
from support.constants import CONFIG_VALUES as CONFIG
from support.nodes import report
from support.load_clients import stamp_ns
from support.car_client import floor_at, height, HEIGHTS, NAMES, nearest, ROUNDING
from support.constants import NS
from support.car_client import CAR_RATINGS

LIMITS = LiftLimits(**CAR_RATINGS)
RATE_HZ = 50.0  # publish_rate: a tick every 20 ms of sim time
TICK_NS = round(NS / RATE_HZ)


def next_stoppable(state, limits, heading):
    """Return the first floor at or beyond the stopping position, the way the stop goes."""
    stop = stopping_position(state, limits)
    way = np.sign(stop - state.position) if abs(stop - state.position) > ROUNDING else (
        np.sign(state.velocity) or np.sign(state.acceleration) or heading)
    if way > 0:
        return next(n for n, h in zip(NAMES, HEIGHTS) if h >= stop - ROUNDING)
    return next(n for n, h in reversed(list(zip(NAMES, HEIGHTS))) if h <= stop + ROUNDING)


@dataclass
class Scenario:
    """What the scenario asked for (in order of the motions it caused) and got."""

    client: CarClient
    motions: list  # ('move', floor, limits) | ('cancel', None, None) | ('stop', None, None)
    goals: dict
    stop_moving: object
    stop_at_rest: object
    cancel: object


@pytest.fixture(scope='module')
def scenario(ros_probe, start_lift_node):
    """Drive one car through every goal outcome (see the module docstring)."""
    node = start_lift_node('lift_kinematics', namespace='/test_car',
                           params={**CAR_RATINGS, 'use_sim_time': True, 'publish_rate': RATE_HZ})
    # At most 500 ticks a wall second: the goal loops get their turns (the feedback of a
    # short goal, 'stopped', was once 2 messages at the stream's full lockstep pace).
    clock = SimClock(ros_probe, TICK_NS, tick_wall_s=0.002)
    try:
        return run_scenario(CarClient(ros_probe, node, clock))
    finally:
        clock.close()


def run_scenario(car):
    """Run the module's scenario with ``car`` (a CarClient); return its :class:`Scenario`."""
    goals, motions = {}, []
    # Arrive: G -> 2, from rest.
    goals['arrive'] = car.send('2')
    motions.append(('move', '2', LIMITS))
    car.wait_result(goals['arrive'])
    # At rest at 2: the floor it rests at, an unknown floor, a limit above its rating.
    goals['here'] = car.send('2')
    goals['unknown'] = car.send('13')
    goals['above'] = car.send('5', max_velocity=3.5)
    for name in ('here', 'unknown', 'above'):
        car.wait_result(goals[name])

    def preempt(label, first, past, second):
        """Send a goal to ``first``, and one to ``second`` once the car is above ``past`` m."""
        goals[f'preempted_{label}'] = car.send(first)
        car.wait_until(lambda m: m.position > past, f'the car did not pass {past} m')
        goals[label] = car.send(second)
        motions.extend([('move', first, LIMITS), ('move', second, LIMITS)])
        car.wait_result(goals[label])

    preempt('ahead', '8', 12.0, '6')  # 2 -> 8, then 6 while still below it
    preempt('behind', '10', 27.0, '3')  # 6 -> 10, then 3 moving up past 27 m: a reversal
    # Below the current speed (at cruise, 3 m/s), then cancel: 3 -> 9.
    gentle = LiftLimits(1.0, 2.0, 8.0)
    goals['canceled'] = car.send('9', max_velocity=gentle.max_velocity)
    motions.append(('move', '9', gentle))
    car.wait_until(lambda m: m.velocity > 0.999, 'the car did not reach 1 m/s')
    goals['too_slow'] = car.send('7', max_velocity=0.5)
    car.wait_result(goals['too_slow'])
    cancel = car.cancel(goals['canceled'])
    motions.append(('cancel', None, gentle))
    car.wait_result(goals['canceled'])
    # Stop: down to B1, ~/stop at cruise; then ~/stop at rest.
    goals['stopped'] = car.send('B1')
    motions.append(('move', 'B1', LIMITS))
    car.wait_until(lambda m: m.velocity < -2.999, 'the car did not reach -3 m/s')
    stop_moving = car.stop()
    motions.append(('stop', None, LIMITS))
    car.wait_result(goals['stopped'])
    car.wait_until(lambda m: m.velocity == 0.0 and m.time_from_start.sec > 2,
                   'the car did not stop')
    stop_at_rest = car.stop()
    for goal in goals.values():
        if goal.result is None:
            car.wait_result(goal)
    car.advance(1.5)  # a car_state at rest, a second later
    car.probe.wait_for_publisher(car.journeys, len(motions))
    for inbox in (car.references, car.states, car.journeys):
        inbox.close()
    return Scenario(car, motions, goals, stop_moving, stop_at_rest, cancel)


@dataclass
class Rebuilt:
    """One motion of the stream, rebuilt by the library."""

    motion_id: int
    start_ns: int
    motion: object
    limits: LiftLimits
    end: float


def rebuild(scenario):
    """Rebuild every motion of the stream from the requests and the stream's start stamps."""
    starts = {}
    for m in scenario.client.references.messages:
        if m.journey_id:
            start = stamp_ns(m.header.stamp) - stamp_ns(m.time_from_start)
            assert starts.setdefault(m.journey_id, start) == start, 'a motion changed start'
    assert sorted(starts) == list(range(1, len(scenario.motions) + 1)), (
        f'motion ids {sorted(starts)} for {len(scenario.motions)} requests')
    chain = []
    state = MotionState(0.0, 0.0, 0.0)  # at rest at G
    for motion_id, (kind, floor, limits) in enumerate(scenario.motions, 1):
        start = starts[motion_id]
        if chain:
            previous = chain[-1]
            s = previous.motion.sample((start - previous.start_ns) * 1e-9)
            state = MotionState(float(s.position), float(s.velocity), float(s.acceleration))
        if kind == 'move':
            motion = plan_move(state, height(floor), limits)
        elif kind == 'cancel':
            heading = np.sign(chain[-1].end - state.position)
            floor = next_stoppable(state, limits, heading)
            motion = plan_move(state, height(floor), limits)
        else:
            motion = plan_stop(state, limits)
        chain.append(Rebuilt(motion_id, start, motion, limits, motion.end_position))
    return chain


def active(chain, stamp):
    """Return the motion of ``chain`` the car followed at ``stamp`` (ns)."""
    return [r for r in chain if r.start_ns <= stamp][-1]


@pytest.fixture(scope='module')
def chain(scenario):
    """Return the rebuilt chain of motions."""
    return rebuild(scenario)


def test_goal_outcomes(scenario, chain):
    """Each goal ends as it should, with the result's floor, position and time exact."""
    g = scenario.goals
    SUCCEEDED, ABORTED, CANCELED = 4, 6, 5  # action_msgs/GoalStatus
    first = g['arrive'].result
    assert first.status == SUCCEEDED and first.result.success
    assert (first.result.floor, first.result.position) == ('2', 8.0)
    assert first.result.journey_time == chain[0].motion.duration
    here = g['here'].result
    assert here.status == SUCCEEDED and here.result.journey_time == 0.0
    assert here.result.message == "the car is at floor '2'"
    unknown = g['unknown'].result
    assert unknown.status == ABORTED and not unknown.result.success
    assert "unknown floor '13'" in unknown.result.message
    assert (unknown.result.floor, unknown.result.position) == ('2', 8.0)
    above = g['above'].result
    assert above.status == ABORTED and 'max_velocity 3.5' in above.result.message
    assert 'rating' in above.result.message
    for name, by in (('preempted_ahead', '6'), ('preempted_behind', '3')):
        result = g[name].result
        assert result.status == ABORTED, name
        assert result.result.message == f'preempted by a goal to floor {by!r}'
    for name, floor in (('ahead', '6'), ('behind', '3')):
        result = g[name].result
        assert result.status == SUCCEEDED, (name, result.result.message)
        assert (result.result.floor, result.result.position) == (floor, height(floor))
    too_slow = g['too_slow'].result
    assert too_slow.status == ABORTED and 'cannot keep' in too_slow.result.message
    canceled = g['canceled'].result
    assert scenario.cancel.return_code == 0 and len(scenario.cancel.goals_canceling) == 1
    assert canceled.status == CANCELED and not canceled.result.success
    cancel_motion = chain[[kind for kind, _, _ in scenario.motions].index('cancel')]
    assert canceled.result.position == cancel_motion.end
    assert canceled.result.floor == floor_at(cancel_motion.end) != ''
    stopped = g['stopped'].result
    assert stopped.status == ABORTED
    assert stopped.result.message.startswith('stopped by ~/stop')
    assert stopped.result.position == chain[-1].end
    assert scenario.stop_moving.success and 'between floors' in scenario.stop_moving.message
    assert scenario.stop_at_rest.success
    assert scenario.stop_at_rest.message == f'the car is at rest at {chain[-1].end!r} m'


def test_stream_is_the_rebuilt_chain_at_every_message(scenario, chain):
    """Every ~/reference message is the rebuilt chain at its time, exactly.

    The chain is continuous at every switch instant and every motion keeps its limits.
    """
    references = scenario.client.references.messages
    assert len(references) > 500
    worst = 0.0
    for m in references:
        stamp = stamp_ns(m.header.stamp)
        if not m.journey_id:
            assert (m.position, m.velocity) == (0.0, 0.0)
            continue
        rebuilt = chain[m.journey_id - 1]
        assert rebuilt.start_ns + stamp_ns(m.time_from_start) == stamp
        s = rebuilt.motion.sample(stamp_ns(m.time_from_start) * 1e-9)
        got = (m.jerk, m.acceleration, m.velocity, m.position)
        want = tuple(float(x) for x in (s.jerk, s.acceleration, s.velocity, s.position))
        worst = max(worst, max(abs(a - b) for a, b in zip(got, want)))
    assert worst == 0.0, f'stream differs from the rebuilt chain by up to {worst:g}'
    for before, after in zip(chain, chain[1:]):
        s = before.motion.sample((after.start_ns - before.start_ns) * 1e-9)
        assert (float(s.position), float(s.velocity), float(s.acceleration)) == \
            after.motion.state, 'discontinuous at a re-target'
        times = np.linspace(0.0, before.motion.duration, 1001)
        v = before.motion.sample(times)
        assert np.abs(v.velocity).max() <= before.limits.max_velocity * (1 + 1e-12)
        assert np.abs(v.acceleration).max() <= before.limits.max_acceleration * (1 + 1e-12)
    velocities = chain[4].motion.sample(np.linspace(0, chain[4].motion.duration, 999)).velocity
    assert velocities.max() > 0.0 > velocities.min(), 'preempt behind reverses'


def test_journey_announces_every_motion_exactly(scenario, chain):
    """~/journey announces each motion once: kind, floor, start stamp and state, plan, exactly.

    The start state is the rebuilt chain's (the previous motion's at that instant); the
    plan's fields are the library's for the motion rebuilt from the test's own requests.
    """
    announced = scenario.client.journeys.messages
    assert [m.journey_id for m in announced] == [r.motion_id for r in chain]
    kinds = []
    for m, rebuilt, (kind, floor, limits) in zip(announced, chain, scenario.motions):
        motion, start = rebuilt.motion, rebuilt.motion.state
        previous = chain[rebuilt.motion_id - 2] if rebuilt.motion_id > 1 else None
        moving = previous is not None and (
            (rebuilt.start_ns - previous.start_ns) * 1e-9 < previous.motion.duration)
        code = {'move': Journey.RETARGET if moving else Journey.GOAL, 'cancel': Journey.CANCEL,
                'stop': Journey.STOP}[kind]
        kinds.append(code)
        assert m.kind == code
        assert m.goal_floor == {'move': floor, 'cancel': floor_at(rebuilt.end),
                                'stop': ''}[kind]
        assert stamp_ns(m.header.stamp) == rebuilt.start_ns
        assert (m.start_position, m.start_velocity, m.start_acceleration) == tuple(start)
        assert (m.target_position, m.distance) == (rebuilt.end, rebuilt.end - start.position)
        assert (m.max_velocity, m.max_acceleration, m.max_jerk) == (
            limits.max_velocity, limits.max_acceleration, limits.max_jerk)
        assert m.journey_time == motion.duration
        assert list(m.switch_times) == motion.switch_times.tolist()
        assert m.condition == (motion.condition or '')
        if motion.condition:  # from rest: Peters' journey over the same distance
            journey = plan_journey(rebuilt.end - start.position, limits)
            assert (m.peak_velocity, m.peak_acceleration) == (
                journey.peak_velocity, journey.peak_acceleration)
        else:
            assert (m.peak_velocity, m.peak_acceleration) == (0.0, 0.0)
        assert m.header.frame_id == CONFIG['frame_id']
    g, r = Journey.GOAL, Journey.RETARGET
    assert kinds == [g, g, r, g, r, g, Journey.CANCEL, g, Journey.STOP]


def test_joint_trajectory_of_every_motion(scenario, chain):
    """Each motion (goal, re-target, cancel, stop) sends its knots, stamped with its start."""
    trajectories = scenario.client.trajectories.messages
    assert len(trajectories) == len(chain)
    for trajectory, rebuilt in zip(trajectories, chain):
        assert stamp_ns(trajectory.header.stamp) == rebuilt.start_ns
        assert list(trajectory.joint_names) == [CONFIG['joint_name']]
        knots = trajectory_knots(rebuilt.motion)  # positions absolute
        points = trajectory.points
        assert [stamp_ns(p.time_from_start) for p in points] == knots.time_ns.tolist()
        for name, want in (('positions', knots.position), ('velocities', knots.velocity),
                           ('accelerations', knots.acceleration)):
            assert [list(getattr(p, name)) for p in points] == [[x] for x in want], name
        assert (points[-1].positions[0], points[-1].velocities[0]) == (rebuilt.end, 0.0)


def test_feedback_value_by_value(scenario, chain, capsys):
    """Each feedback is its goal's motion at its time; feedback comes at >= 10 Hz.

    The time is the motion's duration minus remaining_time; the floors and the distance to go
    must be the ones that follow from the state. Feedback is paced by the node clock (every
    50 ms on its grid; one a tick late is caught up at the next) and capped at 25 Hz of wall
    time: under the test's sim clock, which may run faster or slower than the wall, the rate
    is >= 10 Hz in sim time or, where the cap binds, in wall time.
    """
    goal_motions = {  # goal -> the motions it was served by (index into chain)
        'arrive': [0], 'preempted_ahead': [1], 'ahead': [2], 'preempted_behind': [3],
        'behind': [4], 'canceled': [5, 6], 'stopped': [7]}
    rates = []
    for name, indices in goal_motions.items():
        feedback = scenario.goals[name].feedback
        assert len(feedback) >= 3, name
        instants = []  # each feedback's sim time (s)
        for _, f in feedback:
            matched = False
            for rebuilt in (chain[i] for i in indices):
                t = rebuilt.motion.duration - f.remaining_time
                if t < 0.0:
                    continue  # more time left than this motion has: not on it
                s = rebuilt.motion.sample(t)
                if abs(float(s.position) - f.position) > 1e-9:
                    continue
                matched = True
                instants.append(rebuilt.start_ns * 1e-9 + t)
                where = f'{name}: {f} on motion {rebuilt.motion_id} at t = {t!r} s'
                assert f.velocity == pytest.approx(float(s.velocity), abs=1e-9), where
                assert f.acceleration == pytest.approx(float(s.acceleration), abs=1e-9), where
                assert f.distance_to_go == abs(rebuilt.end - f.position), where
                assert f.current_floor == nearest(f.position), where
                state = MotionState(f.position, f.velocity, f.acceleration)
                assert f.next_stoppable_floor == next_stoppable(
                    state, rebuilt.limits, np.sign(rebuilt.end - f.position)), where
            assert matched, f'{name}: feedback at {f.position} m is on none of its motions'
        gaps = np.diff(instants)
        # On the 50 ms grid of the node clock: a late one is caught up at the next tick.
        assert gaps.min() >= TICK_NS * 1e-9 - 1e-9, \
            f'{name}: feedback {gaps.min()} s apart in sim time'
        received = [t for t, _ in feedback]
        if instants[-1] - instants[0] > 1.0:
            rates.append(((len(instants) - 1) / (instants[-1] - instants[0]),
                          (len(received) - 1) / (received[-1] - received[0])))
    report(capsys, 'feedback rate per goal (Hz, sim / wall): '
           + ', '.join(f'{sim:.1f} / {wall:.1f}' for sim, wall in rates))
    assert rates and min(max(rate) for rate in rates) >= 10.0


def expected_state(chain, stamp):
    """Return what ~/car_state must say at ``stamp`` (ns) by the rebuilt chain.

    :return: (current, destination, next stoppable floor, motion_state, position, velocity)
    """
    if stamp < chain[0].start_ns:
        return ('G', 'G', 'G', CarState.STOPPED, 0.0, 0.0)
    rebuilt = active(chain, stamp)
    s = rebuilt.motion.sample((stamp - rebuilt.start_ns) * 1e-9)
    state = MotionState(float(s.position), float(s.velocity), float(s.acceleration))
    moving = stamp - rebuilt.start_ns < rebuilt.motion.duration * NS
    heading = np.sign(rebuilt.end - state.position)
    way = 0
    if moving:
        way = np.sign(state.velocity) or np.sign(state.acceleration) or heading
    current = nearest(state.position)
    stoppable = next_stoppable(state, rebuilt.limits, heading) if moving else current
    return (current, floor_at(rebuilt.end), stoppable,
            {0: CarState.STOPPED, 1: CarState.UP, -1: CarState.DOWN}[way],
            state.position, state.velocity)


def state_key(values):
    """Return the part of a car state whose change must be published (at rest: position)."""
    return values[:4] + ((values[4],) if values[3] == CarState.STOPPED else ())


def test_car_state_follows_the_chain(scenario, chain):
    """Every ~/car_state is the chain at its stamp, sent on every change and each second.

    Position and velocity exactly, the motion state, the current, destination and next
    stoppable floors as they follow from the rebuilt motion. A change seen at a stream tick
    (a ~/reference stamp) is said after the tick before it and within CAR_STATE_CHECK_NS and
    a tick of it (a goal's end is said as the goal ends, between ticks); no second passes
    without a state; the transitions are the scenario's.
    """
    states = scenario.client.states.messages
    said = {stamp_ns(m.header.stamp): (m.current_floor, m.destination_floor,
                                       m.next_stoppable_floor, m.motion_state, m.position,
                                       m.velocity) for m in states}
    for stamp, values in said.items():
        expected = [expected_state(chain, stamp)]
        starts = [index for index, rebuilt in enumerate(chain) if rebuilt.start_ns == stamp]
        if starts and starts[0] > 0:  # a goal taken at a tick already said (the clock paused)
            expected.append(expected_state(chain[:starts[0]], stamp))
        assert values in expected, stamp
    # A change is said within one check period and a tick; the state repeats each second.
    late = CAR_STATE_CHECK_NS + TICK_NS
    ticks = [stamp_ns(m.header.stamp) for m in scenario.client.references.messages]
    ticks = [t for t in ticks if min(said) <= t <= max(said) - late]
    stamps = np.array(sorted(said))
    keys = [state_key(expected_state(chain, tick)) for tick in ticks]
    for previous, tick, before, after in zip(ticks, ticks[1:], keys, keys[1:]):
        if after != before:  # it changed after the previous tick: said from then on
            first = stamps[np.searchsorted(stamps, previous, side='right')]
            assert first - tick <= late, f'the change at {tick} ({after}): {first - tick} ns late'
    for a, b in zip(stamps, stamps[1:]):
        assert not any(a + NS + late <= t < b for t in ticks), f'no car state {a} to {b}'
    transitions = []
    for values in said.values():
        if not transitions or transitions[-1] != (values[3], values[1]):
            transitions.append((values[3], values[1]))
    up, down, stopped = CarState.UP, CarState.DOWN, CarState.STOPPED
    cancel_floor = floor_at(chain[6].end)
    assert transitions == [  # motion state and destination as they change, in order
        (stopped, 'G'), (up, '2'), (stopped, '2'), (up, '8'), (up, '6'), (stopped, '6'),
        (up, '10'), (up, '3'), (down, '3'), (stopped, '3'), (up, '9'), (up, cancel_floor),
        (stopped, cancel_floor), (down, 'B1'), (down, ''), (stopped, '')]
