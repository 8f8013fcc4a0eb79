"""The power door as a motion (issue 26): panels on Peters journeys, re-targets by plan_move.

A full opening is plan_journey(travel) of the door limits bit for bit, at every integer ns
sampled; the states change at the exact ns the journey ends; a reversal from every phase of
a motion is continuous in position, velocity and acceleration; the width's rule against the
door times and bad parameters are clear errors; width 0 keeps the timed door.
"""

from fractions import Fraction
import math

from lift_kinematics import LiftLimits, plan_journey
from lift_kinematics.car.door import CLOSED, CLOSING, Door, OPEN, OPENING
from lift_kinematics.car.door_motion import (
    DOOR_JOINTS, DOOR_MAX_ACCELERATION, DOOR_MAX_JERK, DOOR_MAX_VELOCITY, DoorDrive,
    journey_ns, make_door, PanelDoor, PanelTransition)
from lift_kinematics.car.rmf_adapter import RmfAdapter
from lift_kinematics.car.rmf_session import (
    DOOR_CLOSED, DOOR_MOVING, DOOR_OPEN, Request, REQUEST_AGV_MODE, SERVE)
from lift_kinematics.car.rules import Car, SUCCEEDED
from lift_kinematics.plan import defaults
import numpy as np
import pytest
from support.constants import FIVE_FLOORS, NS

LIMITS = LiftLimits(DOOR_MAX_VELOCITY, DOOR_MAX_ACCELERATION, DOOR_MAX_JERK)
T0 = 7 * NS + 123
TIME_DEFAULTS = (defaults.DOOR_OPEN_TIME, defaults.DOOR_CLOSE_TIME)


def drive(width=0.8, door_type='center'):
    return DoorDrive(width, door_type, LIMITS)


def sample_instants(start_ns, end_ns):
    """Integer ns instants through a motion: every switch time's neighbours and a grid."""
    return list(range(start_ns, end_ns + 2, (end_ns - start_ns) // 997 or 1)) + [end_ns - 1]


@pytest.mark.parametrize('width, door_type, travel', [
    (0.8, 'center', 0.4), (0.8, 'side', 0.8), (1.1, 'side', 1.1), (0.05, 'center', 0.025)])
def test_a_full_opening_and_closing_are_plan_journey_to_the_bit(width, door_type, travel):
    door = PanelDoor(drive(width, door_type), T0)
    assert door.drive.travel == travel and door.drive.joints == DOOR_JOINTS[door_type]
    journey = plan_journey(travel, LIMITS)
    assert door.open_time == door.close_time == journey.duration
    opened = door.open(T0)
    assert opened.motion.journey == journey
    end = T0 + math.ceil(Fraction(journey.duration) * NS)
    assert opened.end_ns == end == T0 + journey_ns(journey.duration) == T0 + door.opening_ns
    assert opened.state(end - 1) == OPENING and opened.state(end) == OPEN
    instants = [t for t in sample_instants(T0, end) if t < end]
    expected = journey.sample(np.array([(t - T0) / NS for t in instants]))
    states = [opened.panel(t) for t in instants]
    assert [s.position for s in states] == list(expected.position)
    assert [s.velocity for s in states] == list(expected.velocity)
    assert [s.acceleration for s in states] == list(expected.acceleration)
    assert opened.panel(end) == (travel, 0.0, 0.0) and opened.fraction(end) == 1.0
    assert opened.transitions == (PanelTransition(T0, OPENING, (0.0, 0.0, 0.0)),
                                  PanelTransition(end, OPEN, (travel, 0.0, 0.0)))
    # Closing from OPEN: plan_journey(-travel) placed at the travel.
    closed = opened.close(end + 5)
    back = plan_journey(-travel, LIMITS)
    assert closed.motion.journey == back and closed.end_ns == end + 5 + journey_ns(back.duration)
    for t in sample_instants(end + 5, closed.end_ns):
        s = closed.panel(t)
        if t < closed.end_ns:
            exact = back.sample((t - end - 5) / NS)
            assert s == (travel + exact.position, exact.velocity, exact.acceleration)
            assert 0.0 <= s.position <= travel
        else:
            assert s == (0.0, 0.0, 0.0) and closed.state(t) == CLOSED
    assert closed.state(closed.end_ns - 1) == CLOSING


def reversal_instants(door):
    """Instants inside each phase of ``door``'s motion and at the ns around each switch."""
    bounds = [0.0, *door.motion.switch_times]
    instants = set()
    for low, high in zip(bounds, bounds[1:]):
        instants.add(door.start_ns + round((low + high) / 2 * NS))
        for edge in (low, high):
            base = door.start_ns + round(edge * NS)
            instants.update((base - 1, base, base + 1))
    return sorted(t for t in instants if door.start_ns < t < door.end_ns)


@pytest.mark.parametrize('door_type', ['center', 'side'])
def test_a_reversal_from_every_phase_is_continuous(door_type):
    opening = PanelDoor(drive(0.9, door_type), T0).open(T0)
    travel = opening.drive.travel
    instants = reversal_instants(opening)
    assert len(instants) >= 3 * len(opening.motion.switch_times)
    for now in instants:
        before = opening.panel(now)
        closing = opening.close(now)
        assert closing.state(now) == CLOSING and closing.motion.state_at(0.0) == before
        assert closing.panel(now) == before  # p, v and a continuous
        s = closing.motion.sample(np.linspace(0.0, closing.motion.duration, 301))
        assert np.all(np.abs(s.velocity) <= LIMITS.max_velocity * (1 + 1e-12))
        assert np.all(np.abs(s.acceleration) <= LIMITS.max_acceleration * (1 + 1e-12))
        assert closing.panel(closing.end_ns) == (0.0, 0.0, 0.0)
        extent = closing.motion.extent
        assert -1e-12 <= extent[0] and extent[1] <= travel + 1e-12
        assert closing.transitions == (PanelTransition(T0, OPENING, (0.0, 0.0, 0.0)),
                                       PanelTransition(now, CLOSING, before),
                                       PanelTransition(closing.end_ns, CLOSED, (0.0, 0.0, 0.0)))
        # and back again, from the closing motion's middle: continuous too
        middle = (now + closing.end_ns) // 2
        again = closing.open(middle)
        assert again.panel(middle) == closing.panel(middle) and again.state(middle) == OPENING
        assert again.panel(again.end_ns) == (travel, 0.0, 0.0)


def test_a_reversal_of_a_closing_door_from_every_phase_is_continuous():
    closing = PanelDoor(drive(), T0).open(T0)
    closing = closing.close(closing.end_ns)
    for now in reversal_instants(closing):
        before = closing.panel(now)
        reopened = closing.open(now)
        assert reopened.panel(now) == before and reopened.state(now) == OPENING
        assert reopened.panel(reopened.end_ns) == (0.4, 0.0, 0.0)
        assert reopened.state(reopened.end_ns) == OPEN


def test_requests_that_change_nothing_and_a_reversal_at_the_start():
    door = PanelDoor(drive(), T0)
    assert door.close(T0 + 1) is door and door.state(T0) == CLOSED
    opening = door.open(T0 + 1)
    assert opening.open(T0 + 2) is opening
    back = opening.close(T0 + 1)  # at the instant it started: at rest at 0 still
    assert back.state(T0 + 1) == CLOSED and back.end_ns == T0 + 1 and back.motion is None
    assert back.transitions == (PanelTransition(T0 + 1, OPENING, (0.0, 0.0, 0.0)),
                                PanelTransition(T0 + 1, CLOSED, (0.0, 0.0, 0.0)))
    assert door.when_closed() == T0 and opening.when_open() == opening.end_ns
    assert opening.when_closed() is None and door.when_open() is None
    with pytest.raises(ValueError, match='before the door'):
        opening.panel(T0)
    reset = opening.closed_at(T0 + 50, said=True)
    assert reset.transitions == (PanelTransition(T0 + 50, CLOSED, (0.0, 0.0, 0.0)),)
    assert reset.state(T0 + 50) == CLOSED and reset.panel(T0 + 50) == (0.0, 0.0, 0.0)


def test_the_rule_of_the_times_against_the_width():
    duration = plan_journey(0.4, LIMITS).duration
    exact = journey_ns(duration) / NS
    assert isinstance(make_door(2.5, 3.0, 0.8, 'center', LIMITS, TIME_DEFAULTS), PanelDoor)
    for given in ((exact, 3.0), (2.5, exact), (exact, exact), (duration, duration)):
        assert isinstance(make_door(*given, 0.8, 'center', LIMITS, TIME_DEFAULTS), PanelDoor)
    with pytest.raises(ValueError, match=r'door_open_time 2\.0 s contradicts door_width 0\.8 m: '
                       r'the door motion takes 4\.531128875 s \(center door, travel 0\.4 m'):
        make_door(2.0, 3.0, 0.8, 'center', LIMITS, TIME_DEFAULTS)
    with pytest.raises(ValueError, match='door_close_time 4.0 s contradicts'):
        make_door(2.5, 4.0, 0.8, 'center', LIMITS, TIME_DEFAULTS)
    one_ns_more = exact + 1e-9
    with pytest.raises(ValueError, match='contradicts'):
        make_door(one_ns_more, 3.0, 0.8, 'center', LIMITS, TIME_DEFAULTS)
    timed = make_door(2.0, 4.0, 0.0, 'side', LIMITS, TIME_DEFAULTS)
    assert timed == Door(2.0, 4.0)


@pytest.mark.parametrize('width, door_type, error, message', [
    (-0.1, 'center', ValueError, 'door_width must be > 0'),
    (float('nan'), 'center', ValueError, 'door_width must be > 0'),
    (float('inf'), 'side', ValueError, 'door_width must be > 0'),
    (10.5, 'side', ValueError, 'at most 10 m'),
    (True, 'side', TypeError, 'door_width must be a number'),
    ('0.8', 'side', TypeError, 'door_width must be a number'),
    (0.8, 'sliding', ValueError, "door_type must be one of 'center', 'side', got 'sliding'"),
    (0.8, '', ValueError, 'door_type must be one of'),
])
def test_bad_door_parameters_are_clear_errors(width, door_type, error, message):
    with pytest.raises(error, match=message):
        DoorDrive(width, door_type, LIMITS)


def test_a_bad_type_is_an_error_with_the_timed_door_too():
    with pytest.raises(ValueError, match='door_type must be one of'):
        make_door(2.5, 3.0, 0.0, 'revolving', LIMITS, TIME_DEFAULTS)


def test_the_car_waits_for_the_panels_and_opens_them_on_arrival():
    door = PanelDoor(drive(), 0)
    car = Car(FIVE_FLOORS, LiftLimits(2.5, 1.0, 2.0), 0.0, door)
    estimate = car.estimate('2', T0)
    assert estimate.door_open_ns == estimate.arrival_ns + door.opening_ns
    assert car.go_to_floor('g', '2', T0, open_door=True) is None
    arrival = car.segment.end_ns()
    assert arrival == estimate.arrival_ns
    assert car.feedback(T0).remaining_time == car.segment.remaining(T0) + door.opening_ns / NS
    open_ns = arrival + door.opening_ns
    assert car.status(open_ns - 1).door == OPENING
    assert car.goal_outcome('g', open_ns - 1) is None
    assert car.goal_outcome('g', open_ns).status == SUCCEEDED
    assert car.door.panel(open_ns) == (0.4, 0.0, 0.0)
    # A goal from the open door waits for the panels to be closed: the motion starts then.
    later = open_ns + NS
    car.go_to_floor('h', '1', later)
    assert car.door.state(later) == CLOSING
    assert car.segment.start_ns == later + door.closing_ns or \
        car.door.when_closed() == later + door.closing_ns


def test_rmf_sees_door_open_only_when_the_panels_are_fully_open():
    door = PanelDoor(drive(), 0)
    car = Car(FIVE_FLOORS, LiftLimits(2.5, 1.0, 2.0), 0.0, door)
    rmf = RmfAdapter('lift_1', FIVE_FLOORS.names)
    answer = rmf.request(car, Request('lift_1', 'fleet/robot', REQUEST_AGV_MODE, '1',
                                      DOOR_OPEN), T0)
    assert answer.decision.action == SERVE
    arrival = car.segment.end_ns()
    open_ns = arrival + door.opening_ns
    assert rmf.status(car, arrival - 1).door_state == DOOR_CLOSED
    for now in (arrival, arrival + 1, (arrival + open_ns) // 2, open_ns - 1):
        assert rmf.status(car, now).door_state == DOOR_MOVING
        assert 0.0 <= car.door.panel(now).position <= 0.4  # 0.4 to rounding 1 ns before
    assert rmf.status(car, open_ns).door_state == DOOR_OPEN
    assert car.door.panel(open_ns) == (0.4, 0.0, 0.0)
    assert car.status(open_ns).door_position == 0.4
