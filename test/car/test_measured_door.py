"""The door opens only with the measured car level (issue 15 section 1), in process.

The controller following a measured car (test_measured.py's MeasuredSetup, on a clock the
test sets by hand): ``~/door`` refuses to open, giving the offset, while the measured car is
more than ``levelling_tolerance`` from the floor; a goal's ``open_door`` (an RMF DOOR_OPEN
request's too) waits at the floor, door closed, for a measurement stamped since the arrival
within the tolerance, and the goal is aborted with the door closed ``levelling_timeout``
after the arrival (the exact ns) if none came. The tolerance is tried at its value and one
ulp beyond.
"""

from lift_kinematics.car.rules import ABORTED, Refused, SUCCEEDED
from lift_kinematics.car.door import CLOSED, CLOSING, OPEN, OPENING
from lift_kinematics.car.rmf_adapter import RmfAdapter
from lift_kinematics.car.rmf_session import (
    DOOR_OPEN, IGNORE, MODE_EMERGENCY, Request, REQUEST_AGV_MODE, SERVE)
import pytest
from support.controller_setup import TICK_NS
from support.controller_setup import door_log
from support.controller_setup import beyond, exact, started, TIMEOUT_NS, TOLERANCE

OPENING_NS = 2_500_000_000  # the default door_open_time
CLOSING_NS = 3_000_000_000  # the default door_close_time


def offset(metres):
    """Return a follower ``metres`` off the reference."""
    return lambda now_ns, reference: reference + metres


def at(s, t_ns):
    """Set the clock to ``t_ns``, tick, and measure the car there (stamped ``t_ns``)."""
    s.now = t_ns
    s.controller.tick()
    s.measure(s.follower(s.now, s.reference().position))
    s.settle()


def arrive(s, floor, follower):
    """Send an ``open_door`` goal to ``floor`` and run until the reference rests there.

    Return (thread, [outcome], arrival ns).
    """
    s.follower = follower
    assert s.controller.accept_goal('g', floor, open_door=True) is None
    thread, _, outcome = s.follow('g')
    arrival = s.car.segment.end_ns()
    while s.now + TICK_NS < arrival:
        s.step()
    return thread, outcome, arrival


@pytest.mark.parametrize('off', [TOLERANCE, -TOLERANCE])
def test_the_door_service_opens_with_the_car_level(off):
    s = started(0.0)
    s.measure(off)
    assert s.controller.set_door(True).startswith("door opening at floor 'G'")


@pytest.mark.parametrize('off', [beyond(TOLERANCE), beyond(-TOLERANCE)])
def test_the_door_service_refuses_to_open_with_the_car_off_the_floor_saying_how_far(off):
    s = started(0.0)
    s.now += 1  # a measurement stamped as the previous one is a duplicate (dropped)
    s.measure(off)
    with pytest.raises(Refused) as refused:
        s.controller.set_door(True)
    assert str(refused.value).startswith(
        f"the measured car is {off * 1e3:+.2f} mm from floor 'G' (at ")
    assert 'levelling_tolerance 10 mm): the door opens only with the car level' in \
        str(refused.value)
    assert s.car.door.state(s.now) == CLOSED
    s.now += 1
    s.measure(0.0)
    s.controller.set_door(True)
    s.now += 1
    s.measure(off)
    assert s.controller.set_door(False).startswith("door closing at floor 'G'")  # always


@pytest.mark.parametrize('off', [TOLERANCE, -TOLERANCE])
def test_a_goals_door_opens_at_the_first_level_measurement_since_the_arrival(off):
    """G is at 0 m: the measured car is exactly ``off`` from it."""
    s = started(4.5)
    thread, outcome, arrival = arrive(s, 'G', offset(off))
    assert s.car.door.state(s.now) == CLOSED
    at(s, arrival - 1)  # a level measurement, stamped before the arrival: not enough
    assert s.car.door.state(s.now) == CLOSED and s.car.door_to_level(s.now) is None
    at(s, arrival)
    assert s.car.door.state(s.now) == OPENING
    while thread.is_alive():
        s.step()
    assert (outcome[0].status, outcome[0].floor) == (SUCCEEDED, 'G')
    assert outcome[0].message.startswith("arrived at floor 'G', door open, level")
    assert door_log(s, arrival)[:2] == [(arrival, OPENING), (arrival + OPENING_NS, OPEN)]


@pytest.mark.parametrize('off', [beyond(TOLERANCE), beyond(-TOLERANCE)])
def test_a_goals_door_stays_closed_off_the_floor_and_the_goal_ends_at_the_timeout(off):
    s = started(4.5)
    thread, outcome, arrival = arrive(s, 'G', offset(off))
    s.follower = offset(off)
    for t_ns in range(arrival, arrival + TIMEOUT_NS, TICK_NS):
        at(s, t_ns)
    at(s, arrival + TIMEOUT_NS - 1)
    assert s.car.door_to_level(s.now) == ('G', arrival) and thread.is_alive()
    at(s, arrival + TIMEOUT_NS)
    thread.join(10.0)
    assert outcome[0].status == ABORTED
    assert outcome[0].message.startswith(
        f"not level at floor 'G': the measured car is {off * 1e3:+.2f} mm off")
    assert outcome[0].message.endswith('after the reference arrived: the door stays closed')
    assert door_log(s, s.now - TIMEOUT_NS - TICK_NS) == []  # never opened
    assert s.car.door.state(s.now) == CLOSED
    assert s.reference().position == off  # re-homed at the measured car


def test_at_the_floor_an_open_door_goal_waits_for_the_level_too():
    s = started(0.0)
    s.follower = offset(beyond(TOLERANCE))
    s.step()
    accepted = s.now
    assert s.controller.accept_goal('g', 'G', open_door=True) is None
    assert s.car.door_to_level(s.now) == ('G', accepted)
    s.run(0.5)
    assert s.car.door.state(s.now) == CLOSED
    s.follower = exact
    s.step()
    opened = s.now
    assert s.car.door.state(opened) == OPENING
    s.step()  # the transition said at the next tick, stamped with its instant
    assert door_log(s, accepted) == [(opened, OPENING)]


def test_an_rmf_door_open_request_waits_for_the_level():
    s = started(4.5)
    s.controller.rmf = RmfAdapter('lift_a', s.car.floors.names)
    s.follower = offset(beyond(TOLERANCE))
    decision, reason = s.controller.rmf_request(
        Request('lift_a', 'fleet/robot', REQUEST_AGV_MODE, 'G', DOOR_OPEN))
    assert reason == '' and decision.open_door
    arrival = s.car.segment.end_ns()
    s.run((arrival - s.now) * 1e-9 + 0.5)
    assert s.car.door_to_level(s.now) == ('G', arrival)
    assert s.car.door.state(s.now) == CLOSED
    s.follower = offset(TOLERANCE)
    s.step()
    assert s.car.door.state(s.now) == OPENING


def open_at_floor_1():
    """Return a started MeasuredSetup at floor '1' (4.5 m), its door OPEN, followed exactly."""
    s = started(4.5)
    s.follower = exact
    s.controller.set_door(True)
    s.run(3.0)
    assert s.car.door.state(s.now) == OPEN
    return s


def test_a_fault_that_rehomes_the_car_off_its_floor_closes_the_door():
    """Issue 21 item 1: a 3 cm sink at floor '1', door open: re-homed at 4.47 m, it closes."""
    s = open_at_floor_1()
    since = s.now
    s.follower = offset(-0.03)
    s.step()
    faulted = s.now
    assert s.faults() and s.reference().position == 4.47
    assert s.car.door.state(faulted) == CLOSING
    s.run(3.01)
    assert door_log(s, since) == [(faulted, CLOSING), (faulted + CLOSING_NS, CLOSED)]


def test_the_door_service_closes_the_door_between_floors():
    """Closing is always allowed at rest: a door left closing off a floor is told again."""
    s = open_at_floor_1()
    s.follower = offset(-0.03)
    s.step()
    assert s.controller.set_door(False).startswith('door closing at 4.470 m: closed in 3.0 s')
    with pytest.raises(Refused, match='the car is between floors, at 4.470 m'):
        s.controller.set_door(True)


def test_a_fault_in_an_rmf_session_is_an_emergency_until_resume():
    """Issue 21 item 5: LiftState says MODE_EMERGENCY; ~/resume, then the re-send is served."""
    s = started(4.5)
    s.controller.rmf = RmfAdapter('lift_a', s.car.floors.names)
    request = Request('lift_a', 'fleet/robot', REQUEST_AGV_MODE, '3', DOOR_OPEN)
    s.follower = exact
    s.controller.rmf_request(request)
    s.run(2.0)
    s.follower = offset(0.5)
    s.step()
    assert s.faults()
    lift = s.controller.rmf.status(s.car, s.now)
    assert (lift.current_mode, lift.session_id) == (MODE_EMERGENCY, 'fleet/robot')
    s.follower = exact
    s.run(5.0)
    assert s.controller.rmf_request(request).decision.action == IGNORE
    assert s.controller.resume().resumed
    decision, reason = s.controller.rmf_request(request)
    assert (decision.action, reason) == (SERVE, '') and s.car.goal_floor() == '3'
