"""The simulator's door panels, driven by the real lift node over DDS (issue 26), both modes.

One lift node (``use_sim_time``, ``door_width`` 0.8: the center door of urdf/lift_car.urdf,
two panels of 0.4 m, default door limits; ``measured_joint_states`` = the simulator's
/joint_states, so the measured panels lock the door) and one ``lift_sim_node`` (lockstep)
per command mode. A robot-style client sends a goal up with ``open_door`` and one back down
from the open door, and reads /joint_states as a robot waiting to board would: both door
joints move, each within a stated bound of the closed form of the door motion the node's
~/car_state announced (rebuilt here: ``PanelDoor`` opened at the OPENING stamp, closed at the
CLOSING one), fully open at the OPEN stamp; the car's motion down starts at the CLOSED stamp
(the measured panels locked by then: the door lock did not hold it) with the measured
panels within door_lock_tolerance there.

Bounds (the drive of lift_kinematics.sim.car on each panel: w = 30 rad/s, dt = 1 ms; the
door limits a = 0.1 m/s^2, v = 0.3 m/s; h = 10 ms, the node's tick):

- trajectory: a dt / w (3.3e-6 m, the PD loop's lag) plus a door motion taken up to 2 h late
  (sent at the node's tick after it starts): from rest, j (2h)^3 / 6 = 1.1e-6 m in position
  and j (2h)^2 / 2 = 4e-5 m/s in velocity, which the loop turns into at most
  4e-5 / (e w) = 5e-7 m; 0.02 mm states it with margin;
- velocity: each command held for h, h v / 2 = 1.5 mm, the PI loop's a / w^2 = 0.11 mm, and
  a dt / w: 1.62 mm, within door_lock_tolerance (5 mm), so the lock never holds the car.
"""

from types import SimpleNamespace

from lift_kinematics import LiftLimits
from lift_kinematics.car.door_motion import (
    DOOR_LOCK_TOLERANCE, DOOR_MAX_ACCELERATION, DOOR_MAX_JERK, DOOR_MAX_VELOCITY, DoorDrive,
    PanelDoor)
from lift_kinematics_interfaces.action import GoToFloor
from lift_kinematics_interfaces.msg import CarState, Journey
import numpy as np
import pytest
from rclpy.action import ActionClient
from sensor_msgs.msg import JointState
from support.car_client import DEEP, DEEP_JOURNEYS, door_log, go_when_ready
from support.nodes import START_TIMEOUT_S
from support.load_clients import stamp_ns

pytest_plugins = ('support.sim_process',)  # the start_sim fixture

JOINTS = ['lift_car_joint', 'lift_car_door_left', 'lift_car_door_right']
WIDTH, TRAVEL = 0.8, 0.4
LIMITS = LiftLimits(DOOR_MAX_VELOCITY, DOOR_MAX_ACCELERATION, DOOR_MAX_JERK)
H, W, DT = 0.01, 30.0, 1e-3
A, J, V = DOOR_MAX_ACCELERATION, DOOR_MAX_JERK, DOOR_MAX_VELOCITY
BOUNDS = {'trajectory': 2e-5, 'velocity': H * V / 2 + A / W ** 2 + A * DT / W}
RESULT_TIMEOUT_S = 120.0


@pytest.mark.parametrize('mode', ['trajectory', 'velocity'])
def test_a_robot_sees_the_simulated_panels_move_on_the_closed_form(
        mode, ros_probe, start_sim, start_lift_node, capsys):
    node = start_lift_node('lift_kinematics', wait=False, params={
        'use_sim_time': True, 'measured_joint_states': '/joint_states', 'door_width': WIDTH,
        'door_type': 'center', 'publish_markers': False})
    sim = start_sim('lift_sim', command=mode, lockstep=True, real_time_factor=20.0)
    try:
        node.wait_ready(ros_probe)
        check_panels(mode, ros_probe, node, capsys)
    finally:  # one lift node of the name at a time
        node.stop().assert_clean('lift_kinematics')
        sim.stop().assert_clean('lift_sim')


def check_panels(mode, ros_probe, node, capsys):
    """Serve the two goals and check the panels the robot saw (the module docstring)."""
    # Not CarClient: it waits for the stream, which a lockstep trajectory simulator holds
    # until the first motion.
    states = ros_probe.subscribe(JointState, '/joint_states', DEEP)
    car = SimpleNamespace(states=ros_probe.subscribe(CarState, node.topic('car_state'), DEEP),
                          journeys=ros_probe.subscribe(Journey, node.topic('journey'),
                                                       DEEP_JOURNEYS))
    action = ActionClient(ros_probe.node, GoToFloor, node.topic('go_to_floor'))
    assert action.wait_for_server(timeout_sec=START_TIMEOUT_S)
    result = go_when_ready(ros_probe, action, 'G', RESULT_TIMEOUT_S)
    assert result.success, result.message
    for floor, open_door in (('1', True), ('G', False)):
        sent = action.send_goal_async(GoToFloor.Goal(floor=floor, open_door=open_door))
        assert ros_probe.spin_until(sent.done, START_TIMEOUT_S), 'no goal response'
        future = sent.result().get_result_async()
        assert ros_probe.spin_until(future.done, RESULT_TIMEOUT_S), f'no result for {floor}'
        result = future.result().result
        assert result.success, result.message
    log = door_log(car)
    assert [state for _, state in log] == ['OPENING', 'OPEN', 'CLOSING', 'CLOSED']
    (opening, _), (open_ns, _), (closing, _), (closed, _) = log
    door = PanelDoor(DoorDrive(WIDTH, 'center', LIMITS), 0).open(opening).close(closing)
    opened = PanelDoor(DoorDrive(WIDTH, 'center', LIMITS), 0).open(opening)
    rows = {}
    for message in states.messages:
        assert list(message.name) == JOINTS
        rows.setdefault(stamp_ns(message.header.stamp), tuple(message.position[1:]))
    stamps = np.array(sorted(t for t in rows if opening <= t <= closed + 10 ** 9))
    measured = np.array([rows[t] for t in stamps])
    expected = np.array([(opened if t < closing else door).panel(int(t)).position
                         for t in stamps])
    error = np.abs(measured - expected[:, None])
    worst = float(error.max())
    with capsys.disabled():
        print(f'\n{mode}: panels tracked within {worst * 1e3:.4f} mm over {len(stamps)} '
              f'joint states (bound {BOUNDS[mode] * 1e3:.4f} mm); max travel '
              f'{measured.max():.6f} m')
    assert worst <= BOUNDS[mode]
    assert measured.max() >= TRAVEL - BOUNDS[mode]  # they moved: fully open
    at_open = min(t for t in stamps if t >= open_ns)
    assert np.all(np.abs(np.array(rows[at_open]) - TRAVEL) <= BOUNDS[mode])
    # The car's motion down started when the door was CLOSED, the measured panels locked.
    down = car.journeys.messages[-1]
    assert stamp_ns(down.header.stamp) == closed
    locked = max(t for t in rows if t <= closed)
    assert max(abs(x) for x in rows[locked]) <= DOOR_LOCK_TOLERANCE
    for inbox in (states, car.states, car.journeys):
        inbox.close()
    action.destroy()
