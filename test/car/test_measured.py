"""The controller following a measured car (lift_kinematics.car.measured), in process: no ROS.

The controller of test_controller.py, with a MeasuredCar, on a clock the test sets by hand;
a follower (a function of the instant and the reference there) gives the measured car at
every tick, stamped with the tick. Every threshold is tried at its value and one ulp (or
one ns) beyond.
"""

import math

from lift_kinematics.car.rules import ABORTED, GOAL, Outcome, REST, STOP, SUCCEEDED
from lift_kinematics.car.controller import MEASURED_START
from lift_kinematics.car.measured import (
    levelled, Levelling, Measurement, NOT_MEASURED_YET, RESET, RESET_WAIT)
import pytest
from support.constants import NS
from support.controller_setup import Setup, T0, TICK_NS
from support.controller_setup import (
    beyond, exact, MeasuredSetup, SETTINGS, started, TIMEOUT_NS, TOLERANCE)

MAX = SETTINGS['max_tracking_error']
SILENCE_NS = round(SETTINGS['measurement_timeout'] * NS)


def cruising():
    """Return (setup, goal thread, [outcome]) 2 s into a goal G -> 3, the car followed exactly.

    The follower is off from then on.
    """
    s = started(0.0)
    s.follower = exact
    s.controller.accept_goal('g', '3')
    thread, _, outcome = s.follow('g')
    s.run(2.0)
    s.follower = None
    return s, thread, outcome


def test_startup_waits_for_the_first_measurement_and_rests_exactly_there():
    s = MeasuredSetup()
    s.run(0.1)
    assert s.listener.events == []  # nothing streamed, no state
    with pytest.raises(ValueError, match='no measured state of the car has arrived yet'):
        s.controller.plan_journey(4.5, start=True)
    refused = s.controller.accept_goal('g', '1')
    assert (refused.status, refused.message) == (ABORTED, NOT_MEASURED_YET)
    s.measure(0.00437)
    s.run(0.05)
    assert s.listener.of('home') == [(T0 + 10 * TICK_NS, 0.00437)]
    refs = s.listener.of('reference')
    assert len(refs) == 5 and {r for _, r in refs} == {s.car.reference(s.now)}
    assert refs[0][1][:1] == (0,) and refs[0][1][2:] == (0.0, 0.0, 0.0, 0.00437, 0.0)
    assert s.listener.of('rehomed') == []  # no trajectory held at start-up
    assert s.listener.of('state')[0][1].fault == ''


def test_a_clock_not_running_ignores_measurements():
    s = MeasuredSetup(now=0)
    s.measure(1.0, stamp_ns=0)
    assert s.measured.latest is None and s.listener.events == []


@pytest.mark.parametrize('offset', [TOLERANCE, -TOLERANCE])
def test_a_goal_to_the_floor_the_car_is_level_at_succeeds_at_once(offset):
    s = started(offset)
    outcome = s.controller.accept_goal('g', 'G')
    assert outcome.status == SUCCEEDED and 'level' in outcome.message
    _, _, result = s.follow('g')
    assert result[0].measured_position == offset and result[0].position == offset
    assert s.listener.of('motion') == []


@pytest.mark.parametrize('offset', [beyond(TOLERANCE), beyond(-TOLERANCE)])
def test_a_goal_to_a_floor_just_beyond_the_tolerance_moves(offset):
    s = started(offset)
    assert s.controller.accept_goal('g', 'G') is None
    assert s.car.segment.kind == GOAL and s.car.segment.end_position == 0.0


def test_tracking_at_rest_exact_threshold_then_rehome_and_hold():
    s = started(0.0)
    s.step()
    s.measure(MAX)  # exactly max_tracking_error off: no fault
    s.step()
    assert s.faults() == [] and s.listener.of('rehomed') == []
    off = beyond(MAX)
    s.measure(off)
    fault, = s.faults()
    assert fault.startswith('tracking error +20.0 mm (more than max_tracking_error 20 mm)')
    (at_ns, position, reason), = s.listener.of('rehomed')
    assert (at_ns, position, reason) == (s.now, off, fault)
    assert s.car.segment.kind == REST and s.reference().position == off
    s.step()
    assert s.said_fault() == fault
    assert s.listener.of('reference')[-1][1].position == off


def test_tracking_fault_while_moving_stops_aborts_and_rehomes_once_at_rest():
    s = started(0.0)
    s.follower = exact
    assert s.controller.accept_goal('g', '2') is None
    thread, _, outcome = s.follow('g')
    s.run(2.0)
    assert s.faults() == []
    s.follower = lambda now_ns, reference: reference - 0.03  # the car lags 30 mm
    s.step()
    thread.join(5.0)
    result, = outcome
    assert result.status == ABORTED
    assert result.message.startswith('tracking error -30.0 mm (more than max_tracking_error')
    assert result.measured_position == s.measured.latest.position
    assert s.car.segment.kind == STOP and s.said_fault() == result.message
    stop = s.car.segment
    s.run_until(lambda: not s.car.moving(s.now))
    assert len(s.faults()) == 1  # not judged again during the fault's stop
    # At the stream's first tick at rest, at the latest measurement: the tick before's.
    (at_ns, position, _), = s.listener.of('rehomed')
    assert at_ns == s.now and not stop.moving(at_ns) and stop.moving(at_ns - TICK_NS)
    assert position == stop.reference(at_ns - TICK_NS).position - 0.03
    assert s.reference().position == position
    assert s.said_fault() == result.message  # kept at rest
    assert s.controller.accept_goal('h', '3') is None  # the next motion clears it
    s.step()
    assert s.said_fault() == ''


def test_measurements_are_judged_at_their_stamp_not_against_the_latest_reference():
    """A sensor 200 ms late, through a cruise and a reversal: judged at its stamps, no fault."""
    s = started(0.0)
    history = []  # (ns, Reference) of every tick: the segment of each instant

    def late_step():
        s.now += TICK_NS
        s.controller.tick()
        history.append((s.now, s.reference()))
        stamp_ns, reference = history[max(len(history) - 1 - 20, 0)]
        s.measure(reference.position, stamp_ns=stamp_ns)

    s.controller.accept_goal('g', '3')
    for _ in range(300):  # 3 s: cruising
        late_step()
    assert abs(history[-1][1].position - history[-21][1].position) > 10 * MAX
    s.controller.accept_goal('h', '1')  # a reversal: a new segment from now
    for _ in range(50):
        late_step()
    assert s.faults() == []
    s.measure(s.reference().position + 1.5 * MAX)
    assert s.faults()[0].startswith('tracking error +30.0 mm')


def test_measurement_timeout_exact_then_refused_until_measurements_come_again():
    s = MeasuredSetup()
    s.measure(0.0)  # at T0
    s.now = T0 + SILENCE_NS
    s.controller.tick()
    assert s.faults() == []
    s.now += 1
    s.controller.tick()
    fault, = s.faults()
    assert fault == 'no measured state for 0.500 s (more than measurement_timeout 0.5 s)'
    refused = s.controller.accept_goal('g', '1')
    assert refused.status == ABORTED and refused.message.startswith(
        'no measured state for 0.500 s (measurement_timeout 0.5 s)')
    s.run(1.0)
    assert len(s.faults()) == 1  # said once
    s.measure(0.0)
    assert s.controller.accept_goal('h', '1') is None


def test_measurement_timeout_while_moving_stops_and_aborts():
    s, thread, outcome = cruising()
    s.run(SETTINGS['measurement_timeout'] + 0.01)
    thread.join(5.0)
    assert outcome[0].status == ABORTED
    assert outcome[0].message.startswith('no measured state for 0.510 s')
    assert s.car.segment.kind == STOP


def arrive(offset):
    """From B1 to G, the measured car ``offset`` (m) off the reference throughout."""
    s = started(-4.0)
    s.follower = lambda now_ns, reference: reference + offset
    assert s.controller.accept_goal('g', 'G') is None
    thread, _, outcome = s.follow('g')
    s.run_until(lambda: not s.car.moving(s.now))
    return s, thread, outcome


@pytest.mark.parametrize('offset', [TOLERANCE, -TOLERANCE])
def test_a_goal_succeeds_once_the_car_is_level(offset):
    s, thread, outcome = arrive(offset)
    thread.join(5.0)
    result, = outcome
    assert (result.status, result.floor, result.position) == (SUCCEEDED, 'G', 0.0)
    assert result.measured_position == offset
    assert result.message == f"arrived at floor 'G', level: the measured car {offset * 1e3:+.2f}" \
        ' mm from it'


def test_a_goal_the_car_is_not_level_for_is_aborted_at_the_timeout_and_rehomed():
    s, thread, outcome = arrive(beyond(TOLERANCE))
    since = s.now  # the first tick at rest: the goal loop saw the arrival there
    s.follower = None
    s.now = since + TIMEOUT_NS - 1
    s.measure(beyond(TOLERANCE))
    s.controller.tick()
    s.settle()
    assert not outcome
    s.now = since + TIMEOUT_NS
    s.controller.tick()
    thread.join(5.0)
    result, = outcome
    assert result.status == ABORTED and result.message.startswith(
        "not level at floor 'G': the measured car is +10.00 mm off")
    assert result.measured_position == beyond(TOLERANCE)
    (_, position, reason), = s.listener.of('rehomed')
    assert position == beyond(TOLERANCE) and reason == result.message
    assert s.reference().position == position and s.faults() == []


def test_a_not_level_abort_says_how_long_before_the_arrival_its_measurement_was_stamped():
    # A measured car whose stamps lag the node clock (a simulator slower than real time):
    # its latest measurement, on the way, was taken before the reference arrived.
    arrived = Outcome(SUCCEEDED, "arrived at floor 'G'", 'G', 0.0, 6.2)
    since = 10 * NS
    timeout_ns = round(SETTINGS['levelling_timeout'] * NS)
    on_the_way = Measurement(0.25, -0.5, since - 1_700_000_000)
    decided = [levelled(Levelling(arrived, 0.0, since), measurement, since + timeout_ns,
                        TOLERANCE, SETTINGS['levelling_timeout'])
               for measurement in (on_the_way, on_the_way._replace(stamp_ns=since - 1),
                                   on_the_way._replace(stamp_ns=since))]
    assert [d.status for d in decided] == [ABORTED] * 3
    assert [d.message for d in decided] == [
        f"not level at floor 'G': the measured car is +250.00 mm off (at 0.25 m{early}; "
        'levelling_tolerance 10 mm) 1 s after the reference arrived'
        for early in (', stamped 1.700 s before the arrival',
                      ', stamped 0.000 s before the arrival', '')]


def test_a_goal_levelling_is_preempted_by_the_next():
    s, thread, outcome = arrive(0.015)
    assert s.controller.accept_goal('h', '1') is None
    thread.join(5.0)
    assert (outcome[0].status, outcome[0].message) == (ABORTED,
                                                       "preempted by a goal to floor '1'")


def test_a_reset_clock_first_rehomes_at_the_first_measurement_after_the_jump():
    s = started(0.0)
    s.follower = exact
    s.controller.accept_goal('g', '3')
    thread, _, outcome = s.follow('g')
    s.run(2.0)
    old = s.now
    s.follower = None
    s.now = 5 * NS
    s.controller.tick()  # the clock went back: the goal ends, the stream waits
    thread.join(5.0)
    assert outcome[0].status == ABORTED and 'the clock went back' in outcome[0].message
    count = len(s.listener.of('reference'))
    assert s.controller.accept_goal('x', '1').message == RESET_WAIT
    s.measure(2.0, stamp_ns=old + TICK_NS)  # still in flight from before the reset
    s.controller.tick()
    assert s.listener.of('rehomed') == [] and len(s.listener.of('reference')) == count
    s.measure(0.3, stamp_ns=5 * NS - TICK_NS // 2)  # the simulator's car, after the reset
    (_, position, _), = s.listener.of('rehomed')
    assert position == 0.3
    s.follower = exact
    s.run(0.05)
    after = s.listener.of('reference')[count:]
    assert len(after) == 5 and {(r.motion_id, r.position, r.velocity) for _, r in after} == \
        {(0, 0.3, 0.0)}
    assert s.faults() == []
    assert s.controller.accept_goal('h', '1') is None


def test_a_reset_measured_first_rehomes_at_once_and_the_clock_jump_does_not_wait():
    s, thread, outcome = cruising()
    s.measure(0.3, stamp_ns=NS)  # the measured car's time went back before the node clock
    thread.join(5.0)
    assert outcome[0].status == ABORTED and outcome[0].message.startswith(
        "the measured car's time went back from 102.010 s to 1.000 s (simulator reset?)")
    assert s.reference().position == 0.3 and s.car.segment.kind == REST
    count = len(s.listener.of('reference'))
    s.now = NS + TICK_NS
    s.follower = lambda now_ns, reference: 0.3
    s.run(0.05)
    after = s.listener.of('reference')[count:]
    assert len(after) == 5 and {r.position for _, r in after} == {0.3}
    assert s.faults() == []


def test_a_new_simulator_heard_by_its_clock_first_rehomes_once_the_clock_reaches_a_stamp():
    """A measurement past the old timeline's latest ends the reset wait once the clock reached it.

    The node clock went back (a new simulator's /clock, its time from 0) by more than
    measurement_timeout; the first joint states heard from it are stamped past the old
    simulator's latest, the new one having run freely before they matched: not in flight
    from before the jump once the clock has reached them. The wait ends there (it waited for
    a stamp before the previous one, for ever: nothing streamed, goals refused), and a car
    that then stands while the reference rises is a tracking fault.
    """
    s = MeasuredSetup(now=NS)  # the old simulator's time: 1 s
    s.measure(0.0)  # at rest at 0 m, stamped 1 s
    s.step()
    old = s.measured.latest.stamp_ns
    s.now = TICK_NS  # the new simulator's first /clock
    s.controller.tick()
    assert s.measured.waiting == RESET
    s.now = old + 20 * TICK_NS  # its clock ran on past the old time, with no measurement
    s.controller.tick()
    silence = f'no measured state for {(s.now - TICK_NS) * 1e-9:.3f} s (more than measurement'
    assert [fault[:len(silence)] for fault in s.faults()] == [silence]
    count = len(s.listener.of('reference'))
    s.measure(0.0, stamp_ns=s.now + 1)  # one ns ahead of the node clock: still waiting
    s.controller.tick()
    assert s.measured.waiting == RESET and s.listener.of('rehomed') == []
    assert s.controller.accept_goal('x', '1').message == RESET_WAIT
    s.now += TICK_NS
    s.measure(0.0, stamp_ns=s.now)  # stamped at the node clock's now: after the jump
    (at_ns, position, reason), = s.listener.of('rehomed')
    assert (at_ns, position, reason) == (s.now, 0.0, 'after a simulator reset')
    assert s.measured.waiting is None
    s.follower = lambda now_ns, reference: 0.0  # the car stands
    s.run(0.05)
    after = s.listener.of('reference')[count:]
    assert len(after) == 5 and {r.position for _, r in after} == {0.0}
    assert s.controller.accept_goal('g', '1') is None
    journey = s.car.segment
    thread, _, outcome = s.follow('g')
    s.run_until(lambda: outcome)
    thread.join(5.0)
    # At the first tick whose set-point is more than max_tracking_error above the car.
    at_ns = next(t for t in range(journey.start_ns, s.now + 1, TICK_NS)
                 if journey.reference(t).position > MAX)
    reference = journey.reference(at_ns).position
    assert outcome[0].status == ABORTED and outcome[0].message.startswith(
        f'tracking error {-reference * 1e3:+.1f} mm (more than max_tracking_error 20 mm): '
        f'the measured car at 0 m, 0 m/s, the reference at {reference:.6g} m, at t = '
        f'{at_ns * 1e-9:.3f} s'), outcome[0].message
    assert s.faults()[1:] == [outcome[0].message]


def test_settings_are_checked_and_applied_and_start_position_refused():
    s = started(0.0)
    assert s.controller.set_parameters({'start_position': 4.5}) == MEASURED_START
    assert s.controller.set_parameters({'max_tracking_error': 0.0}) == \
        'max_tracking_error must be > 0, got 0.0'
    assert s.controller.set_parameters({'max_tracking_error': 0.05,
                                        'levelling_timeout': 2.0}) == ''
    assert (s.measured.settings.max_tracking_error, s.measured.settings.levelling_timeout) == \
        (0.05, 2.0)
    s.step()
    s.measure(0.05)
    assert s.faults() == []


def test_bad_measurements_are_refused_with_a_reason():
    s = started(0.0)
    with pytest.raises(ValueError, match='measured position must be finite, got nan'):
        s.measure(math.nan)
    off = Setup()
    with pytest.raises(ValueError, match='measured joint states are off'):
        off.controller.measured(0.0, 0.0, T0)


def test_a_late_measurement_is_dropped_and_the_goal_goes_on():
    """Issue 21 item 3: one stamp 1 ms before the previous, cruising: dropped, counted."""
    s, thread, outcome = cruising()
    s.follower = exact
    s.step()
    previous = s.now
    before = s.reference()
    s.measure(before.position, stamp_ns=previous - 1_000_000)  # late: 1 ms back
    s.step()
    after = s.reference()
    assert s.car.segment.kind == GOAL and after.motion_id == before.motion_id
    assert after.velocity > before.velocity > 1.0  # still accelerating: no step to rest
    assert outcome == [] and s.faults() == [] and s.measured.dropped == 1


@pytest.mark.parametrize('back_ns, reset', [(0, False), (SILENCE_NS, False),
                                            (SILENCE_NS + 1, True)])
def test_a_stamp_back_by_more_than_measurement_timeout_is_a_reset(back_ns, reset):
    s, thread, outcome = cruising()
    s.step()
    s.measure(s.reference().position)
    s.measure(0.3, stamp_ns=s.now - back_ns)
    if reset:
        thread.join(5.0)
        assert outcome[0].status == ABORTED and "the measured car's time went back" in \
            outcome[0].message
        assert s.reference().position == 0.3 and s.measured.dropped == 0
    else:
        s.step()
        assert outcome == [] and s.car.segment.kind == GOAL and s.measured.dropped == 1


def test_a_clock_reset_after_a_late_measurement_still_waits_for_the_jump():
    """Issue 21 item 3: no stale 'measured time went back first' lets a goal through."""
    s, thread, outcome = cruising()
    s.step()
    s.measure(s.reference().position, stamp_ns=s.now - 1_000_000)  # late
    s.follower = exact
    s.run(1.0)
    s.follower = None
    s.now = 5 * NS
    s.controller.tick()  # a real reset of the node clock
    thread.join(5.0)
    assert outcome[0].status == ABORTED and 'the clock went back' in outcome[0].message
    assert s.controller.accept_goal('x', '1').message == RESET_WAIT


TOP = 11.5  # floor '3', the five floors' top (m)
BOTTOM = -4.0  # floor 'B1'


@pytest.mark.parametrize('position', [12.0, beyond(TOP + TOLERANCE), -beyond(-BOTTOM + TOLERANCE)])
def test_a_first_measurement_outside_the_shaft_serves_nothing(position):
    """Issue 21 item 4: a fault said once, no reference, no hold, every goal refused."""
    s = MeasuredSetup()
    for _ in range(10):
        s.measure(position)
        s.step()
    faults = s.faults()
    assert len(faults) == 1 and faults[0].startswith(
        f'the measured car is at {position:.3f} m, outside the shaft')  # to the mm
    assert 'bring the car into the shaft' in faults[0]
    assert s.listener.of('reference') == [] and s.listener.of('home') == []
    assert s.listener.of('rehomed') == []
    refused = s.controller.accept_goal('g', '1')
    assert refused.status == ABORTED and refused.message == faults[0]
    s.measure(TOP)  # brought into the shaft: homed there
    assert s.listener.of('home') == [(s.now, TOP)]
    assert s.controller.accept_goal('h', '1') is None


@pytest.mark.parametrize('position, home', [(TOP + TOLERANCE, TOP),
                                            (BOTTOM - TOLERANCE, BOTTOM)])
def test_a_first_measurement_within_levelling_tolerance_beyond_an_end_homes_at_it(position,
                                                                                  home):
    s = MeasuredSetup()
    s.measure(position)
    s.step()
    assert s.faults() == [] and s.reference().position == home


def open_at_g():
    """Return a started MeasuredSetup at G followed exactly, its door OPEN."""
    s = started(0.0)
    s.follower = exact
    s.controller.set_door(True)
    s.run(3.0)
    return s


def test_a_goal_to_the_level_floor_closes_an_open_door_and_succeeds_when_closed():
    """Issue 21 item 9: as the open-loop car, a goal arriving closed closes the door."""
    s = open_at_g()
    accepted = s.now
    assert s.controller.accept_goal('g', 'G') is None  # not at once: the door must close
    thread, _, outcome = s.follow('g')
    s.run(3.05)
    thread.join(5.0)
    assert outcome[0].status == SUCCEEDED and s.car.door.state(s.now) == 'CLOSED'
    assert outcome[0].journey_time == pytest.approx(3.0, abs=1e-9)
    assert s.car.door.when_closed() == accepted + 3 * NS


def test_a_goal_to_the_level_floor_preempts_a_goal_waiting_to_leave():
    """Issue 21 item 9: the goal to '1' waiting for its door ends preempted; the car stays."""
    s = open_at_g()
    assert s.controller.accept_goal('up', '1') is None  # waits for the door to close
    thread, _, outcome = s.follow('up')
    s.controller.accept_goal('g', 'G')
    thread.join(5.0)
    assert outcome[0].status == ABORTED and outcome[0].message == \
        "preempted by a goal to floor 'G'"
    s.run(10.0)
    assert s.reference().position == 0.0 and s.car.segment.kind == REST
