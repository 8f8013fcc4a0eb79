"""The car's door through the real node, over DDS (issue 15, section 1).

Short door times (0.3 s open, 0.4 s close) keep it quick. A goal with ``open_door``, then a
goal taken with the door open, then ~/door: every transition on ~/car_state stamped with its
exact instant (from the announced motions' own end instants), the goals' results counting the
door, ~/door's and ~/plan_journey's refusals, and no set-point moving while the door is not
CLOSED.
"""

from support.car_client import CarClient
from support.load_clients import stamp_ns
from lift_kinematics_interfaces.srv import PlanJourney
import pytest
from std_srvs.srv import SetBool
from support.car_client import door_log, end_ns

OPEN_NS, CLOSE_NS = 300_000_000, 400_000_000


@pytest.fixture(scope='module')
def lift(start_lift_node):
    return start_lift_node('lift_kinematics', namespace='/test_door',
                           params={'door_open_time': 0.3, 'door_close_time': 0.4})


@pytest.fixture(scope='module')
def car(ros_probe, lift):
    return CarClient(ros_probe, lift)


def test_the_door_through_the_node(ros_probe, lift, car):
    door = ros_probe.client(SetBool, lift.topic('door'))
    plan = ros_probe.plan_client(lift.topic('plan_journey'))
    # 1. G to 1 with the door opened on arrival.
    goal = car.send('1', open_door=True)
    status = car.wait_result(goal)
    first = car.journeys.messages[-1]
    arrival = end_ns(first)
    assert status.result.success and status.result.message == "arrived at floor '1', door open"
    accepted = stamp_ns(first.header.stamp)  # taken with the door closed: it started at once
    assert abs(status.result.journey_time - (arrival + OPEN_NS - accepted) * 1e-9) < 1e-12
    # At rest with the door open: a journey is refused, and so is ~/door while a goal moves.
    refused = ros_probe.call(plan, PlanJourney.Request(distance=3.5, start=True))
    assert not refused.success and 'the door is OPEN' in refused.message, refused.message
    # 2. A goal taken with the door open: it closes, then the car moves.
    goal = car.send('2')
    # The car has the goal once it is accepted: ~/door is refused at once.
    moving = ros_probe.call(door, SetBool.Request(data=True))
    assert not moving.success and moving.message.startswith('door refused: '), moving.message
    status = car.wait_result(goal)
    second = car.journeys.messages[-1]
    closed = stamp_ns(second.header.stamp)  # the motion started the instant the door closed
    assert status.result.success and status.result.message == "arrived at floor '2'"
    # 3. ~/door opens it at floor 2, then closes it.
    opened = ros_probe.call(door, SetBool.Request(data=True))
    assert opened.success and opened.message.startswith("door opening at floor '2'")
    assert car.probe.spin_until(lambda: door_log(car)[-1:] and door_log(car)[-1][1] == 'OPEN')
    shut = ros_probe.call(door, SetBool.Request(data=False))
    assert shut.success
    assert car.probe.spin_until(lambda: door_log(car)[-1][1] == 'CLOSED')
    log = door_log(car)
    assert log[:4] == [(arrival, 'OPENING'), (arrival + OPEN_NS, 'OPEN'),
                       (closed - CLOSE_NS, 'CLOSING'), (closed, 'CLOSED')]
    opening_at = log[4][0]
    assert log[4:] == [(opening_at, 'OPENING'), (opening_at + OPEN_NS, 'OPEN'),
                       (log[6][0], 'CLOSING'), (log[6][0] + CLOSE_NS, 'CLOSED')]
    # No set-point moves while the door is not CLOSED.
    for reference in car.references.messages:
        t = stamp_ns(reference.header.stamp)
        before = [state for stamp, state in log if stamp <= t]
        if before and before[-1] != 'CLOSED':
            assert (reference.velocity, reference.acceleration) == (0.0, 0.0), t
    moved = [r for r in car.references.messages if r.velocity != 0.0]
    assert moved and stamp_ns(moved[0].header.stamp) > accepted
