"""~/estimate through the real node over DDS, under a paused sim clock (issue 15 section 3).

The test owns /clock (sim_clock.py): while it stands still the node's clock is the last
/clock, so an estimate and a goal sent after it are taken at the same instant of the node
clock. The clock then steps on in lockstep with ~/reference until the goal ends: the
announced motion starts at the estimate's stamp (or the instant the door closed) and ends
at ``arrival_stamp``, the door's transitions on ~/car_state are stamped at ``arrival_stamp``
and ``door_open_stamp``, every feedback's ``remaining_time`` counts down to it from the
instant of its step, and the result's ``journey_time`` is the estimate's, to the
nanosecond. Short door times (0.3 s open, 0.4 s close) and brisk ratings keep it quick.
"""

import math

from support.car_client import CarClient
from support.load_clients import stamp_ns
from support.nodes import START_TIMEOUT_S
from lift_kinematics_interfaces.msg import CarState
from lift_kinematics_interfaces.srv import EstimateArrival
import pytest
from support.sim_clock import SimClock
from support.car_client import door_log, end_ns
from support.constants import NS

OPEN_NS, CLOSE_NS = 300_000_000, 400_000_000


@pytest.fixture(scope='module')
def lift(start_lift_node):
    return start_lift_node('lift_kinematics', namespace='/test_estimate', params={
        'use_sim_time': True, 'door_open_time': OPEN_NS / NS, 'door_close_time': CLOSE_NS / NS,
        'max_velocity': 3.0, 'max_acceleration': 2.0, 'max_jerk': 8.0})


def estimated(probe, client, clock, floors, **limits):
    """Call ~/estimate for ``floors``; return {floor: (error, arrival ns, door open ns, s, s)}.

    ``limits``: the request's limit fields (max_velocity, ...).

    The answer is stamped with the paused clock's time.
    """
    answer = probe.call(client, EstimateArrival.Request(floors=floors, **limits))
    assert answer.success, answer.message
    stamp = stamp_ns(answer.stamp)
    assert stamp == clock.published[-1]
    assert len(answer.error) == len(answer.arrival_time) == len(answer.door_open_stamp) \
        == len(floors)
    return stamp, {floor: (error, stamp_ns(arrival), stamp_ns(door_open), arrival_s, door_s)
                   for floor, error, arrival, door_open, arrival_s, door_s in zip(
                       floors, answer.error, answer.arrival_stamp, answer.door_open_stamp,
                       answer.arrival_time, answer.door_open_time)}


def assert_counts_down_to(goal, clock, end_ns):
    """Each feedback's remaining_time ends at ``end_ns``, from an instant the clock stood at.

    Feedback comes every 50 ms of the node clock but never twice within 40 ms of wall time,
    and the lockstep runs the clock at up to ~600 ticks a wall second: a 3.3 s goal got 9.
    """
    assert len(goal.feedback) >= 3
    for _, feedback in goal.feedback:
        assert any(abs(feedback.remaining_time - (end_ns - t_ns) * 1e-9) < 1e-9
                   for t_ns in clock.published), feedback


def door_log_to(probe, car, state):
    """Return the car's door log once its last transition is to ``state``.

    The goal's result and ~/car_state are topics apart: the state said at the goal's end may
    arrive after the result.
    """
    assert probe.spin_until(lambda: door_log(car)[-1:] and door_log(car)[-1][1] == state,
                            START_TIMEOUT_S), door_log(car)
    return door_log(car)


def test_the_estimate_is_what_the_node_then_does_to_the_nanosecond(ros_probe, lift):
    clock = SimClock(ros_probe)
    car = CarClient(ros_probe, lift, clock)
    client = ros_probe.client(EstimateArrival, lift.topic('estimate'))
    # 1. At rest at G, door closed: to 1 with the door opened there; an unknown floor.
    stamp, answer = estimated(ros_probe, client, clock, ['1', 'nowhere', '2'])
    error, arrival, door_open, arrival_s, door_s = answer['1']
    assert error == '' and arrival - stamp > NS and door_open == arrival + OPEN_NS
    assert (arrival_s, door_s) == ((arrival - stamp) * 1e-9, (door_open - stamp) * 1e-9)
    unknown = answer['nowhere']
    assert unknown[0].startswith("goal to floor 'nowhere' refused: unknown floor")
    assert unknown[1:3] == (0, 0) and math.isnan(unknown[3]) and math.isnan(unknown[4])
    assert answer['2'][0] == '' and answer['2'][1] > arrival
    goal = car.send('1', open_door=True)  # the clock has not moved: taken at ``stamp``
    status = car.wait_result(goal)
    assert status.result.success, status.result.message
    journey = car.journeys.messages[-1]
    assert (stamp_ns(journey.header.stamp), end_ns(journey)) == (stamp, arrival)
    assert round(status.result.journey_time * NS) == door_open - stamp
    assert_counts_down_to(goal, clock, door_open)
    opened = door_log_to(ros_probe, car, 'OPEN')
    assert opened[-2:] == [(arrival, 'OPENING'), (door_open, 'OPEN')]
    # 2. The door open at 1: to 2 it closes first (0.4 s), then moves; to 1 it is there.
    stamp, answer = estimated(ros_probe, client, clock, ['2', '1'])
    error, arrival, door_open, arrival_s, door_s = answer['2']
    assert error == '' and door_open == arrival + OPEN_NS
    assert answer['1'][:3] == ('', stamp, stamp)
    goal = car.send('2')
    status = car.wait_result(goal)
    assert status.result.success, status.result.message
    journey = car.journeys.messages[-1]
    assert (stamp_ns(journey.header.stamp), end_ns(journey)) == (stamp + CLOSE_NS, arrival)
    assert abs(status.result.journey_time - arrival_s) < 1e-9
    assert_counts_down_to(goal, clock, arrival)
    closed = door_log_to(ros_probe, car, 'CLOSED')
    assert closed[-2:] == [(stamp, 'CLOSING'), (stamp + CLOSE_NS, 'CLOSED')]
    assert car.states.messages[-1].door_state == CarState.DOOR_CLOSED
    # 3. At 1e-15 m/s the door would open some 1e15 s on, beyond what a stamp holds (2262):
    # that floor's error, the others estimated.
    stamp, answer = estimated(ros_probe, client, clock, ['1', '2'], max_velocity=1e-15)
    error, arrival, door_open, arrival_s, door_s = answer['1']
    assert error.startswith('the door would open 3.5') and error.endswith(
        'beyond the last instant a ROS time stamp holds (9223372036854775807 ns, in 2262)')
    assert (arrival, door_open) == (0, 0) and math.isnan(arrival_s) and math.isnan(door_s)
    assert answer['2'][:3] == ('', stamp, stamp + OPEN_NS)  # there, the door closed
    clock.close()
