"""The power door through the real node, over DDS (issue 26).

A node with ``door_width`` 0.4 m (a center door: two panels of 0.2 m) and quick door limits
(0.5 m/s, 1 m/s^2, 10 m/s^3) takes a goal with ``open_door`` and then one with the door
open: each door transition on ~/car_state is stamped where the panels' plan_journey ends,
with the panels' travel in it; ~/joint_states carries both door joints at every tick, each
the closed form of the door motion at its stamp; ~/joint_trajectory carries each door
motion's knots (the car held at rest) and the car motions' (the door held closed). A width
whose door time contradicts a given door_open_time refuses to start, saying why.
"""

from lift_kinematics import LiftLimits, plan_journey
from lift_kinematics.car.door import CLOSED, OPEN
from lift_kinematics.car.door_motion import DoorDrive, journey_ns, PanelDoor
from lift_kinematics.plan.knots import trajectory_knots
from lift_kinematics.plan.placed import PlacedJourney
import pytest
from sensor_msgs.msg import JointState
from support.car_client import CarClient, DEEP, door_log, end_ns
from support.load_clients import stamp_ns

LIMITS = LiftLimits(0.5, 1.0, 10.0)
PARAMS = {'door_width': 0.4, 'door_type': 'center', 'door_max_velocity': 0.5,
          'door_max_acceleration': 1.0, 'door_max_jerk': 10.0}
JOINTS = ['lift_car_joint', 'lift_car_door_left', 'lift_car_door_right']
TRAVEL = 0.2
DOOR_NS = journey_ns(plan_journey(TRAVEL, LIMITS).duration)


@pytest.fixture(scope='module')
def lift(start_lift_node):
    return start_lift_node('lift_kinematics', namespace='/test_power_door', params=PARAMS)


@pytest.fixture(scope='module')
def car(ros_probe, lift):
    return CarClient(ros_probe, lift)


def test_the_panels_move_on_their_journeys_through_the_node(ros_probe, lift, car):
    states = ros_probe.subscribe(JointState, lift.topic('joint_states'), DEEP)
    ros_probe.wait_for_publisher(states, 5)
    goal = car.send('1', open_door=True)
    assert car.wait_result(goal).result.success
    first = car.journeys.messages[-1]
    arrival = end_ns(first)
    goal = car.send('G')  # from the open door: it closes, then the car moves
    assert car.wait_result(goal).result.success
    second = car.journeys.messages[-1]
    closed = stamp_ns(second.header.stamp)
    assert door_log(car) == [(arrival, 'OPENING'), (arrival + DOOR_NS, 'OPEN'),
                             (closed - DOOR_NS, 'CLOSING'), (closed, 'CLOSED')]
    # ~/car_state at the transitions carries the panels' travel then.
    said = {(stamp_ns(m.header.stamp), m.door_state): (m.door_position, m.door_velocity)
            for m in car.states.messages}
    assert said[(arrival + DOOR_NS, 2)] == (TRAVEL, 0.0)  # DOOR_OPEN: fully open
    assert said[(closed, 0)] == (0.0, 0.0)
    # The door the node followed, rebuilt here: its panels at every tick's stamp, exactly.
    door = PanelDoor(DoorDrive(0.4, 'center', LIMITS), 0).open(arrival).close(closed - DOOR_NS)
    opening = PanelDoor(DoorDrive(0.4, 'center', LIMITS), 0).open(arrival)
    checked = 0
    for message in states.messages:
        t = stamp_ns(message.header.stamp)
        assert list(message.name) == JOINTS
        left, right = message.position[1:], message.velocity[1:]
        assert left[0] == left[1] and right[0] == right[1]
        if arrival <= t < closed - DOOR_NS:
            expected = opening.panel(t)
        elif t >= closed - DOOR_NS:
            expected = door.panel(t)
        else:  # closed, before the first door motion
            assert (left[0], right[0]) == (0.0, 0.0), t
            continue
        assert (left[0], right[0]) == (expected.position, expected.velocity), t
        assert 0.0 <= left[0] <= TRAVEL
        checked += arrival < t < arrival + DOOR_NS or closed - DOOR_NS < t < closed
    assert checked > 10  # ticks inside both door motions
    # ~/joint_trajectory: the car's motions with the door held closed, each door motion's
    # panel knots with the car held at rest, stamped with its start.
    trajectories = car.trajectories.messages
    assert all(list(m.joint_names) == JOINTS for m in trajectories)
    doors = [m for m in trajectories if any(p.positions[1] for p in m.points)]
    assert [stamp_ns(m.header.stamp) for m in doors] == [arrival, closed - DOOR_NS]
    for message, (start, end) in zip(doors, ((0.0, TRAVEL), (TRAVEL, 0.0))):
        knots = trajectory_knots(PlacedJourney(plan_journey(end - start, LIMITS), start))
        assert [p.time_from_start.sec * 10**9 + p.time_from_start.nanosec
                for p in message.points] == knots.time_ns.tolist()
        assert [p.positions[1] for p in message.points] == knots.position.tolist()
        assert [p.velocities[2] for p in message.points] == knots.velocity.tolist()
        assert [p.accelerations[1] for p in message.points] == knots.acceleration.tolist()
        assert {p.positions[0] for p in message.points} == {first.target_position}
    cars = [m for m in trajectories if m not in doors]
    assert len(cars) == 2
    assert all(list(p.positions[1:]) == [0.0, 0.0] for m in cars for p in m.points)
    assert door.state(closed) == CLOSED and opening.state(arrival + DOOR_NS) == OPEN


def test_a_door_time_that_contradicts_the_width_refuses_to_start(start_lift_node):
    process = start_lift_node('lift_power_door_bad', namespace='/test_power_door',
                              params={**PARAMS, 'door_open_time': 2.0}, wait=False)
    result = process.wait_exit()
    assert result.returncode == 1, result.stderr
    (line,) = [line.split(']: ', 1)[1] for line in result.stderr.splitlines()
               if line.startswith('[FATAL]')]
    assert line.startswith('door_open_time 2.0 s contradicts door_width 0.4 m: the door '
                           f'motion takes {DOOR_NS / 1e9!r} s (center door, travel 0.2 m'), line
