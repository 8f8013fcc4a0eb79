"""Two lifts of bank.launch.py for real, and examples/dispatch_hall_call.py choosing between them.

The nodes are the ones bank.launch.py starts for ``lifts:=2`` (names, namespaces, their
parameters; conftest.py's ``start_lift_node`` runs them on loopback with the config YAML),
each started at a floor of its own: lift_1 at 8, lift_2 at G. A hall call at 7 goes to
lift_1 (3.5 m away, not 25.5 m), which arrives with its door open; lift_2 stays where it is.
"""

import subprocess
import sys

from lift_kinematics import plan_journey
from lift_kinematics_interfaces.msg import CarState
from rclpy.qos import QoSProfile, ReliabilityPolicy
from support.constants import CONFIG_VALUES, PAPER_LIMITS, REPO
from support.launch_description import describe

DISPATCHER = REPO / 'examples' / 'dispatch_hall_call.py'
STARTS = {'lift_1': '8', 'lift_2': 'G'}
CALL = '7'


def test_hall_call_goes_to_the_car_there_first(start_lift_node, ros_probe, capsys):
    nodes = describe(REPO / 'launch' / 'bank.launch.py', lifts='2').nodes
    lifts = [start_lift_node(node.name, f'/{node.namespace}', {
        **node.parameters[1], 'initial_floor': STARTS[node.namespace]}) for node in nodes]
    states = {lift.fqn: ros_probe.subscribe(CarState, lift.topic('car_state'), QoSProfile(
        depth=100, reliability=ReliabilityPolicy.RELIABLE)) for lift in lifts}
    done = subprocess.run([sys.executable, str(DISPATCHER), CALL, *(lift.fqn for lift in lifts)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    lines = done.stdout.splitlines()
    offered = {line.split(':')[0]: float(line.split(' in ')[1].rstrip(' s'))
               for line in lines if 'door open at' in line}
    # The estimates: the journey from each start to 7, then the door's opening time.
    heights = dict(zip(CONFIG_VALUES['floor_names'], CONFIG_VALUES['floor_heights']))
    for lift in lifts:
        journey = plan_journey(heights[CALL] - heights[STARTS[lift.namespace.strip('/')]],
                               PAPER_LIMITS).duration
        # printed to the ms
        assert abs(offered[lift.fqn] - journey - CONFIG_VALUES['door_open_time']) <= 5e-4
    first, second = (lift.fqn for lift in lifts)
    assert offered[first] < offered[second]
    assert f'dispatched to {first}' in lines
    assert lines[-1].startswith(f'{first}: arrived')
    ros_probe.spin_until(lambda: states[first].messages and
                         states[first].messages[-1].door_state == CarState.DOOR_OPEN, 10.0)
    at_call = states[first].messages[-1]
    assert (at_call.current_floor, at_call.position, at_call.door_state) == (
        CALL, heights[CALL], CarState.DOOR_OPEN)
    assert {m.position for m in states[second].messages} == {heights['G']}
    with capsys.disabled():
        print('\n[measure] hall call at 7: ' + '; '.join(
            f'{fqn} offered {t:.3f} s' for fqn, t in offered.items()))
