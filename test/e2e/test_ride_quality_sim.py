"""Ride quality end to end: the simulator's car on a rope, recorded, two tunings compared.

``lift_sim_node`` (trajectory mode, lockstep, the rope on: 3 Hz at the bottom floor) and the
lift node under sim time; ``lift-kinematics record --joint-states /joint_states --imu
/lift_sim/imu`` records an up run and a down run B1 <-> 3 at each of two tunings that exist
today, the rated jerk j = 2 m/s^3 and a gentle j = 1 m/s^3 (the four independent jerks of
issue 24 will be compared here once the node has them); ``ride-quality`` must find the four
runs in each source and show the gentler jerk's lower maximum jerk and lower vertical
vibration. The tables are printed ([measure]) for docs/ride_quality.md.
"""

import json
import math
import subprocess
import sys

from lift_kinematics import cli
import pytest
from support.constants import CONFIG_VALUES as CONFIG, REPO
from support.nodes import report, START_TIMEOUT_S, STOP_TIMEOUT_S

pytest_plugins = ('support.sim_process',)

MASS, H = 1000.0, 40.0
EA = MASS * (2 * math.pi * 3.0) ** 2 * (H - -4.0)  # 3 Hz at B1 (-4 m)
TUNINGS = (2.0, 1.0)  # j, m/s^3
IMU = '/lift_sim/imu'


def test_two_tunings_on_a_rope_in_the_report(ros_probe, start_module_sim, start_lift_node,
                                             tmp_path, capsys):
    from lift_kinematics_interfaces.action import GoToFloor
    from rclpy.action import ActionClient
    node = start_lift_node('lift_kinematics', wait=False, params={
        'use_sim_time': True, 'measured_joint_states': '/joint_states',
        'initial_floor': 'B1', 'publish_markers': False})
    start_module_sim('lift_sim', command='trajectory', lockstep=True, real_time_factor=5.0,
                     rope_stiffness=EA, rope_damping=0.05, machine_room_height=H,
                     initial_position=-4.0)
    node = node.wait_ready(ros_probe)
    bag = tmp_path / 'bag'
    log = open(tmp_path / 'record.log', 'w')
    recorder = subprocess.Popen(
        [sys.executable, '-m', 'lift_kinematics.cli', 'record', str(bag), '--joint-states',
         '/joint_states', '--imu', IMU], stdout=log, stderr=subprocess.STDOUT,
        stdin=subprocess.DEVNULL, cwd=REPO)
    action = ActionClient(ros_probe.node, GoToFloor, node.topic('go_to_floor'))
    try:
        assert action.wait_for_server(timeout_sec=START_TIMEOUT_S)
        assert ros_probe.spin_until(lambda: 'first message on /joint_states' in (
            tmp_path / 'record.log').read_text(), START_TIMEOUT_S)
        for jerk in TUNINGS:
            for floor in ('3', 'B1'):
                for _ in range(100):  # refused until the node has its clock and the car
                    sent = action.send_goal_async(GoToFloor.Goal(floor=floor, max_jerk=jerk))
                    assert ros_probe.spin_until(sent.done, START_TIMEOUT_S)
                    future = sent.result().get_result_async()
                    assert ros_probe.spin_until(future.done, 60.0)
                    result = future.result().result
                    if result.success:
                        break
                    ros_probe.spin_for(0.1)
                assert result.success, result.message
        ros_probe.spin_for(2.0)  # the rest after the last stop (B3, the ringing)
    finally:
        action.destroy()
        recorder.send_signal(2)
        assert recorder.wait(STOP_TIMEOUT_S) == 0, (tmp_path / 'record.log').read_text()
        log.close()
    status = cli.main(['ride-quality', str(bag), '--imu', IMU, '--json', '--plot',
                       str(tmp_path / 'ride.png')])
    out = capsys.readouterr().out
    runs = json.loads(out)['runs']
    assert [run['direction'] for run in runs] == ['up', 'down'] * 2, out
    cli.main(['ride-quality', str(bag), '--imu', IMU])
    report(capsys, 'ride quality, rope 3 Hz at B1, j = 2 then j = 1 m/s^3:\n'
           + capsys.readouterr().out)
    assert status == 0, out
    rated, gentle = runs[:2], runs[2:]
    for fast, slow in zip(rated, gentle):
        for run in (fast, slow):
            assert set(run['sources']) == {'reference', 'measured', 'imu'}
            assert run['closed_form']['max_jerk'] in TUNINGS
        assert fast['max_jerk'] == pytest.approx(2.0, rel=0.1)
        assert slow['max_jerk'] == pytest.approx(1.0, rel=0.1)
        z_fast = fast['vibration']['z_non_constant']['max_peak_to_peak']
        z_slow = slow['vibration']['z_non_constant']['max_peak_to_peak']
        assert z_slow < z_fast
    assert CONFIG['floor_heights'][0] == -4.0
