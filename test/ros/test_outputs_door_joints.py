"""A power door's joints in the node's ~/joint_states and ~/joint_trajectory (issue 26).

StandardOutputs on a stand-in node: with door joints, each JointState names the car's joint
then the door's, the panels' travel and velocity at the tick; a door motion's trajectory is
its panels' knots with the car held at rest; a car motion's holds the door closed; with no
door joints (door_width 0) the messages are the car's joint alone, as before; the velocity
command has the car's then each panel's velocity. The markers
draw each panel where it is (a center door two, a side door one).
"""

from lift_kinematics import LiftLimits, plan_journey
from lift_kinematics.car.door import OPENING
from lift_kinematics.plan.knots import trajectory_knots
from lift_kinematics.plan.move import MotionState
from lift_kinematics.plan.placed import PlacedJourney
from lift_kinematics.ros.outputs import CAR_SIZE, DOOR_COLOURS, DOOR_SIZE, StandardOutputs
import pytest
from support.outputs_standin import NoLock, reference, StandInNode

DOOR_JOINTS = ('lift_car_door_left', 'lift_car_door_right')
LIMITS = LiftLimits(0.3, 0.1, 0.2)


def ns(duration):
    return duration.sec * 10**9 + duration.nanosec


def test_joint_states_carry_each_panel():
    node = StandInNode()
    outputs = StandardOutputs(node, None, NoLock(), DOOR_JOINTS)
    outputs.tick(reference(4.5, 10**9), lambda: (OPENING, 0.25),
                 lambda: MotionState(0.1, 0.3, -0.05))
    (state,) = node.published['~/joint_states']
    assert list(state.name) == ['car_joint', *DOOR_JOINTS]
    assert list(state.position) == [4.5, 0.1, 0.1] and list(state.velocity) == [0.0, 0.3, 0.3]
    (command,) = node.published['~/velocity_command']  # the car's, then each panel's
    assert list(command.data) == [0.0, 0.3, 0.3]


def test_a_door_motion_trajectory_is_its_panels_knots_with_the_car_held():
    node = StandInNode()
    outputs = StandardOutputs(node, None, NoLock(), DOOR_JOINTS)
    knots = trajectory_knots(PlacedJourney(plan_journey(0.4, LIMITS), 0.0))
    outputs.door_motion_started(knots, 4.5, reference(0.0, 3 * 10**9).header.stamp, 'shaft')
    car = trajectory_knots(PlacedJourney(plan_journey(3.5, LIMITS), 4.5))
    outputs.motion_started(car, reference(0.0, 9 * 10**9).header.stamp, 'shaft')
    door, moving = node.published['~/joint_trajectory']
    assert list(door.joint_names) == ['car_joint', *DOOR_JOINTS]
    assert [ns(p.time_from_start) for p in door.points] == knots.time_ns.tolist()
    assert [list(p.positions) for p in door.points] == [[4.5, p, p] for p in knots.position]
    assert [list(p.velocities) for p in door.points] == [[0.0, v, v] for v in knots.velocity]
    assert [list(p.accelerations) for p in door.points] == [
        [0.0, a, a] for a in knots.acceleration]
    assert (door.header.stamp.sec, door.header.frame_id) == (3, 'shaft')
    assert [list(p.positions) for p in moving.points] == [[p, 0.0, 0.0] for p in car.position]


def test_without_door_joints_the_messages_are_the_cars_alone():
    node = StandInNode()
    outputs = StandardOutputs(node, None, NoLock())
    outputs.tick(reference(4.5, 10**9), lambda: (OPENING, 0.25))
    car = trajectory_knots(PlacedJourney(plan_journey(3.5, LIMITS), 4.5))
    outputs.motion_started(car, reference(0.0, 9 * 10**9).header.stamp, 'shaft')
    (state,) = node.published['~/joint_states']
    (moving,) = node.published['~/joint_trajectory']
    assert list(state.name) == ['car_joint'] and list(moving.joint_names) == ['car_joint']
    assert [list(p.positions) for p in moving.points] == [[p] for p in car.position]


@pytest.mark.parametrize('joints, width, travel, expected_x', [
    (DOOR_JOINTS, 0.8, 0.1, [-0.2 - 0.1, 0.2 + 0.1]),  # center: 0.4 m panels, outwards
    (DOOR_JOINTS, 0.8, 0.0, [-0.2, 0.2]),  # closed: they meet at x = 0
    (DOOR_JOINTS, 0.8, 0.4, [-0.2 - 0.4, 0.2 + 0.4]),  # fully open
    (('lift_car_door',), 1.1, 0.5, [0.5]),  # side: one 1.1 m panel towards +x
])
def test_the_markers_draw_each_panel_where_it_is(joints, width, travel, expected_x):
    node = StandInNode()
    outputs = StandardOutputs(node, None, NoLock(), joints, width)
    outputs.tick(reference(4.5, 10**9), lambda: (OPENING, travel / (width / len(joints))),
                 lambda: MotionState(travel, 0.3, 0.0))
    (array,) = node.published['~/markers']
    panels = sorted((m for m in array.markers if m.ns == 'door'), key=lambda m: m.id)
    assert [m.id for m in panels] == list(range(len(joints)))
    assert [m.pose.position.x for m in panels] == expected_x
    for marker in panels:
        assert (marker.scale.x, marker.scale.y, marker.scale.z) == (
            width / len(joints), DOOR_SIZE[1], DOOR_SIZE[2])
        assert (marker.pose.position.y, marker.pose.position.z) == (
            -0.5 * CAR_SIZE[1], 4.5 + 0.5 * DOOR_SIZE[2])
        assert tuple(getattr(marker.color, c) for c in 'rgba') == pytest.approx(
            DOOR_COLOURS[OPENING])
