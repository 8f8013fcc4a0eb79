"""Tests of the car's controller (lift_kinematics.car.controller), in process: no ROS, no DDS.

A controller around a Car of a small building, on a clock the test sets by hand (and a wall
clock of its own), with a listener that records what it is told, in order. The node only
translates these events into messages, so what is checked here is what the node publishes.
"""

import threading

from lift_kinematics import LiftLimits, plan_journey
from lift_kinematics.car.rules import ABORTED, CANCELED, GOAL, JOURNEY, RETARGET, STOP, SUCCEEDED
from lift_kinematics.car.controller import (
    CAR_STATE_CHECK_NS, CAR_STATE_PERIOD_NS, CLOCK_NOT_RUNNING, FEEDBACK_GAP_S, FEEDBACK_PERIOD_NS)
import pytest
from support.controller_setup import RATINGS
from support.constants import NS
from support.controller_setup import Setup, T0, TICK_NS
from support.constants import FIVE_FLOORS


def test_nothing_is_said_before_the_clock_runs():
    """Time 0 (sim time, no /clock): no set-point, no state; a start and a goal are refused."""
    s = Setup(now=0)
    s.controller.tick()
    assert s.listener.events == []
    with pytest.raises(ValueError, match='the node clock is not running'):
        s.controller.plan_journey(4.5, start=True)
    outcome = s.controller.accept_goal('g', '1')
    assert (outcome.status, outcome.message) == (ABORTED, CLOCK_NOT_RUNNING)
    assert s.car.segment.motion is None


def test_each_tick_says_the_reference_at_its_instant():
    s = Setup()
    s.run(0.05)
    refs = s.listener.of('reference')
    assert [ns for ns, _ in refs] == [T0 + k * TICK_NS for k in range(1, 6)]
    assert all(r == s.car.reference(ns) for ns, r in refs)


def test_a_second_tick_at_the_same_instant_says_nothing():
    """Under sim time the timer may fire twice at one /clock time: one set-point, one stamp."""
    s = Setup()
    s.controller.plan_journey(4.5, start=True)
    s.now += TICK_NS
    s.controller.tick()
    count = len(s.listener.events)
    s.controller.tick()
    assert len(s.listener.events) == count
    s.now += TICK_NS
    s.controller.tick()
    assert [ns for ns, _ in s.listener.of('reference')] == [T0 + TICK_NS, T0 + 2 * TICK_NS]


def test_car_state_on_change_and_every_second():
    """Said at the first tick, then after CAR_STATE_PERIOD_NS at rest.

    A floor passed is said within CAR_STATE_CHECK_NS; the start and the stop of a motion at
    their tick.
    """
    s = Setup()
    s.run(2.5)
    said = [ns for ns, _ in s.listener.of('state')]
    assert said == [T0 + TICK_NS, T0 + TICK_NS + CAR_STATE_PERIOD_NS,
                    T0 + TICK_NS + 2 * CAR_STATE_PERIOD_NS]
    del s.listener.events[:]
    plan = s.controller.plan_journey(11.5, start=True)  # G to 3
    s.run(plan.journey.duration + 0.5)
    states = s.listener.of('state')
    start_ns, end_ns = plan.start_ns, plan.start_ns + round(plan.journey.duration * NS)
    assert states[0][0] == start_ns + TICK_NS and states[0][1].direction == 1
    refs = s.listener.of('reference')
    for floor in ('1', '2'):  # the nearest floor changes half-way between floors
        first = next(ns for ns, st in states if st.current_floor == floor)
        crossed = next(ns for ns, r in refs if FIVE_FLOORS.nearest(r.position) == floor)
        assert crossed <= first <= crossed + CAR_STATE_CHECK_NS, floor
    at_rest = next(ns for ns, r in refs if ns > start_ns and r.velocity == 0.0
                   and r.position == 11.5)
    assert end_ns - TICK_NS <= at_rest <= end_ns + TICK_NS
    stopped = [ns for ns, st in states if st.direction == 0]
    assert stopped[0] == at_rest  # said at the first tick at rest
    assert states[-1][1].current_floor == '3' and states[-1][1].position == 11.5


def test_a_motion_is_announced_before_its_first_set_point():
    s = Setup()
    s.run(0.02)
    s.controller.plan_journey(4.5, start=True)
    s.run(0.02)
    kinds = [k for k, _ in s.listener.events if k != 'state']
    assert kinds == ['reference', 'reference', 'motion', 'reference', 'reference']
    announced = s.listener.of('motion')[0]
    assert (announced.kind, announced.target, announced.start_ns) == (
        JOURNEY, 4.5, T0 + 2 * TICK_NS)


def test_a_clock_that_goes_back_rehomes_the_car_where_it_was():
    s = Setup()
    plan = s.controller.plan_journey(8.0, start=True)
    s.run(2.0)
    latest = s.now
    where = s.car.reference(latest).position
    s.now = 5 * NS  # a simulator reset
    s.controller.tick()
    back, = s.listener.of('back')
    assert back[:2] == (latest, 5 * NS) and 'dropped' in back[2]
    assert s.car.segment.motion is None and s.car.reference(s.now).position == where
    assert s.listener.of('reference')[-1][1].motion_id == 0
    assert plan.journey_id == 1


def test_the_sample_cap_is_exact():
    """A count of max_samples is planned, one more is refused naming both."""
    journey = plan_journey(4.5, RATINGS)
    s = Setup(max_samples=journey.sample_count(0.01))
    plan = s.controller.plan_journey(4.5)
    assert plan.count == s.controller.max_samples == len(plan.samples.time)
    assert (plan.journey_id, plan.start_ns, plan.start_position) == (0, 0, 0.0)
    s.controller.max_samples -= 1
    with pytest.raises(ValueError, match=f'more than max_samples \\({s.controller.max_samples}'):
        s.controller.plan_journey(4.5)
    assert s.listener.of('motion') == []


def test_a_goal_is_followed_with_feedback_on_the_clock_until_it_arrives():
    s = Setup()
    assert s.controller.accept_goal('g', '2') is None
    thread, feedbacks, outcome = s.follow('g')
    s.run_until(lambda: outcome)
    thread.join(5.0)
    result, = outcome
    motion = s.car.segment.motion
    assert (result.status, result.floor, result.position) == (SUCCEEDED, '2', 8.0)
    assert result.journey_time == motion.duration
    # Paced by the clock: every 50 ms, and the car's feedback at each instant.
    clock_gaps = {b[0] - a[0] for a, b in zip(feedbacks, feedbacks[1:])}
    assert clock_gaps == {FEEDBACK_PERIOD_NS}
    assert len(feedbacks) == motion.duration * NS // FEEDBACK_PERIOD_NS
    for now_ns, _, feedback in feedbacks:
        assert feedback == s.car.feedback(now_ns)
    # The car state is said at rest before the outcome is returned.
    states = s.listener.of('state')
    assert states[-1][1].direction == 0 and states[-1][1].current_floor == '2'


def test_feedback_is_capped_in_wall_time_under_a_fast_clock():
    """A clock 10 times faster than the wall: feedback never twice within FEEDBACK_GAP_S."""
    s = Setup()
    s.controller.accept_goal('g', '3')
    thread, feedbacks, outcome = s.follow('g')
    s.run_until(lambda: outcome, wall_per_tick=TICK_NS * 1e-9 / 10)
    thread.join(5.0)
    walls = [w for _, w, _ in feedbacks]
    gaps = [b - a for a, b in zip(walls, walls[1:])]
    assert min(gaps) >= FEEDBACK_GAP_S - 1e-12
    assert len(feedbacks) <= outcome[0].journey_time / 10 / FEEDBACK_GAP_S + 1
    assert outcome[0].status == SUCCEEDED


def test_no_feedback_while_the_clock_stands_still():
    """The wall clock runs on, the node clock is paused: the goal loop, woken, says nothing."""
    s = Setup()
    s.controller.accept_goal('g', '3')
    thread, feedbacks, outcome = s.follow('g')
    s.run(0.5)
    assert [f[0] for f in feedbacks] == [T0 + k * FEEDBACK_PERIOD_NS for k in range(11)]
    for _ in range(10):
        s.wall += 0.1  # past the wall cap: only the paused clock holds the feedback back
        s.wake()
    assert len(feedbacks) == 11 and not outcome
    s.run_until(lambda: outcome)
    thread.join(5.0)


def test_a_cancel_ends_canceled_only_once_confirmed():
    s = Setup()
    s.controller.accept_goal('g', '3')
    s.run(2.0)
    confirmed = threading.Event()
    thread, _, outcome = s.follow('g', confirmed.is_set)
    assert s.controller.cancel_goal('g')
    floor = s.car.segment.goal_floor
    s.run(15.0)  # long past the cancel's arrival; the goal loop settles at every tick
    assert not outcome  # held: the action layer has not marked it canceling yet
    confirmed.set()
    s.run_until(lambda: outcome)
    thread.join(5.0)
    assert (outcome[0].status, outcome[0].floor) == (CANCELED, floor)
    assert not s.controller.cancel_goal('g')  # it ended


def test_close_ends_followed_goals_aborted():
    s = Setup()
    s.controller.accept_goal('g', '3')
    thread, _, outcome = s.follow('g')
    s.run(0.2)
    s.controller.close(timeout_s=5.0)
    thread.join(5.0)
    assert (outcome[0].status, outcome[0].message) == (ABORTED, 'the node is shutting down')


def test_stop_falls_back_when_its_plan_fails():
    """The car's stop raises: the motion's limits are tried, the error told to the listener."""
    s = Setup()
    s.controller.accept_goal('g', '3')
    s.run(3.0)
    real_stop = s.car.stop
    calls = []

    def failing_stop(now_ns, limits=None):
        calls.append(limits)
        if limits is None:
            raise RuntimeError('injected')
        return real_stop(now_ns, limits)

    s.car.stop = failing_stop
    summary = s.controller.stop()
    assert calls == [None, RATINGS]  # the goal's limits are the ratings here
    assert s.car.segment.kind == STOP and 'at rest at' in summary
    errors = s.listener.of('error')
    assert len(errors) == 1 and 'RuntimeError: injected' in errors[0]
    assert s.listener.of('motion')[-1].kind == STOP


def test_stop_raises_only_when_every_plan_fails():
    s = Setup()
    s.controller.accept_goal('g', '3')
    s.run(3.0)
    segment = s.car.segment

    def failing_stop(now_ns, limits=None):
        raise RuntimeError(f'injected {limits}')

    s.car.stop = failing_stop
    with pytest.raises(RuntimeError, match='injected None'):
        s.controller.stop()
    assert s.car.segment is segment and len(s.listener.of('error')) == 3


def test_set_parameters_checks_all_then_applies_all():
    s = Setup()
    assert s.controller.set_parameters({'max_velocity': 2.0, 'sample_period': 0.0}) == \
        'sample_period must be > 0, got 0.0'
    assert s.car.ratings == RATINGS  # nothing applied
    assert s.controller.set_parameters({'max_velocity': 2.0, 'max_samples': 7}) == ''
    assert s.car.ratings == LiftLimits(2.0, 1.0, 2.0) and s.controller.max_samples == 7
    assert s.controller.set_parameters({'start_position': float('nan')}) == \
        'start_position must be finite, got nan'
    assert s.controller.set_parameters({'frame_id': ''}) == 'frame_id must not be empty'
    assert s.controller.set_parameters({'start_position': 12.0}).startswith(
        'start_position cannot change now: start_position 12.0 m is outside the shaft')
    assert s.controller.set_parameters({'start_position': 4.5}) == ''
    assert s.car.reference(s.now).position == 4.5 and s.car.segment.motion_id == 0
    s.controller.accept_goal('g', '3')
    s.run(0.5)
    reason = s.controller.set_parameters({'joint_name': 'other'})
    assert reason.startswith('joint_name cannot change now: the car is moving (a goal to floor')
    assert s.controller.set_parameters({'publish_rate': 50.0}) == ''  # not the controller's


def test_a_goal_at_once_and_a_preempted_goal():
    s = Setup()
    outcome = s.controller.accept_goal('here', 'G')
    assert outcome.status == SUCCEEDED and s.listener.of('motion') == []
    assert s.controller.accept_goal('a', '3') is None
    thread, _, outcome = s.follow('a')
    s.run(1.0)
    assert s.controller.accept_goal('b', '1') is None
    s.run_until(lambda: outcome)
    thread.join(5.0)
    assert outcome[0].status == ABORTED and "preempted by a goal to floor '1'" in \
        outcome[0].message
    assert [m.kind for m in s.listener.of('motion')] == [GOAL, RETARGET]


def test_door_transitions_are_said_at_their_instants_and_a_waiting_motion_at_the_close():
    """Each transition is said in a car state stamped with its instant.

    The motion that waited for the door is announced, stamped with the instant the door
    closed, before its first set-point.
    """
    s = Setup()
    assert s.controller.set_door(True).startswith("door opening at floor 'G'")
    s.run(3.0)
    assert s.controller.accept_goal('g', '1') is None  # the door is open: it closes first
    accepted = s.now
    del s.listener.events[:]
    s.run(3.5)
    doors = [(ns, st.door) for ns, st in s.listener.of('state') if ns in (accepted,
                                                                          accepted + 3 * NS)]
    assert doors == [(accepted, 'CLOSING'), (accepted + 3 * NS, 'CLOSED')]
    motion = s.listener.of('motion')[0]
    assert motion.start_ns == accepted + 3 * NS
    kinds = [k for k, payload in s.listener.events if k in ('motion', 'reference')]
    first = kinds.index('motion')
    refs = s.listener.of('reference')
    assert all(r.motion_id == 0 for _, r in refs[:first])  # at rest until then
    assert refs[first][1].motion_id == motion.motion_id and refs[first][0] >= motion.start_ns
    assert s.controller.set_parameters({'door_open_time': -1.0}) == \
        'door_open_time must be >= 0, got -1.0'
    with pytest.raises(ValueError, match='the car is moving'):
        s.controller.set_door(True)


def test_a_failing_tick_stops_the_car_once_and_propagates():
    """Issue 21 item 2: the first failing tick stops the car (the fall-back), and raises."""
    s = Setup()
    assert s.controller.accept_goal('g', '3') is None
    s.run(2.0)
    car_door_transitions = s.car.door_transitions

    def broken(now_ns):
        raise RuntimeError('broken door')

    s.car.door_transitions = broken
    for _ in range(3):
        s.now += TICK_NS
        with pytest.raises(RuntimeError, match='broken door'):
            s.controller.tick()
    errors = s.listener.of('error')
    assert len(errors) == 1 and errors[0].startswith('a tick failed: the car stopped: ')
    assert s.car.segment.kind == STOP
    s.car.door_transitions = car_door_transitions
    s.run(0.01)
    s.car.door_transitions = broken
    s.now += TICK_NS
    with pytest.raises(RuntimeError):
        s.controller.tick()
    assert len(s.listener.of('error')) == 2  # stopped again after a tick that succeeded
