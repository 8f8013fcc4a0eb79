"""Ride quality end to end: the simulator's car on a rope, recorded, two tunings compared.

``lift_sim_node`` (trajectory mode, lockstep, the rope on: 3 Hz at the bottom floor) and the
lift node under sim time; ``lift-kinematics record --joint-states /joint_states --imu
/lift_sim/imu`` records an up run and a down run B1 <-> 1 (8.5 m at v = 1.6 m/s, 3 s of
cruise: V95 is computed) at each of two tunings: one jerk, the rated j = 2 m/s^3, and four
jerks (issue 24) with a gentle start and stop, j1 = j4 = 1 and j2 = j3 = 1.5 m/s^3 (ramps of
1 s and 0.67 s at a = 1 m/s^2: about three and two periods of the rope's 3 Hz at B1, where a
ramp leaves the car ringing least). ``ride-quality`` must find the four runs in each source,
read each phase's jerk near its own tuning's (j1..j4 within 10 %: the rope's ringing adds its
slope to the ramp's) and show the four jerks' lower vertical vibration: a jerk ramp of
length T leaves the car ringing at f with an amplitude of about 2 j |sin(pi f T)| / (2 pi f),
at most 2 j / (2 pi f), so the lower jerks, nearer whole periods, ring less. Before each run
and after the last the car rests :data:`REST_S` of sim time, as a measurement does (the doors
open and close between runs; this car has none): the report's B0 and filters' settling, the
ringing's decay and the rest gravity is taken from. The tables are printed ([measure]) for
docs/ride_quality.md.
"""

import json
import math
import subprocess
import sys

from lift_kinematics import cli
from lift_kinematics.ride.report import text
import pytest
from support.constants import CONFIG_VALUES as CONFIG, REPO
from support.nodes import report, START_TIMEOUT_S, STOP_TIMEOUT_S

pytest_plugins = ('support.sim_process',)

MASS, H = 1000.0, 40.0
EA = MASS * (2 * math.pi * 3.0) ** 2 * (H - -4.0)  # 3 Hz at B1 (-4 m)
# The goals' limits (m/s^3) and each phase's jerk j1..j4 they give: one jerk, then four.
TUNINGS = (({'max_jerk': 2.0}, (2.0, 2.0, 2.0, 2.0)),
           ({'jerk_start': 1.0, 'jerk_end_accel': 1.5, 'jerk_start_decel': 1.5,
             'jerk_stop': 1.0}, (1.0, 1.5, 1.5, 1.0)))
IMU = '/lift_sim/imu'
REST_S = 2.5  # s of sim time at rest before each run and after the last: B0 and the settling
FLOORS, SPEED = ('1', 'B1'), 1.6  # B1 <-> 1: 8.5 m; m/s
RESETS, RESET_WAIT_S = 10, 3.0  # simulator resets to start its clock; wall s after each
# Wall s a journey (8 s of sim time) or a rest may take: lockstep paces the simulator by the
# lift node's ticks, and on a loaded machine (every process starved of CPU) one journey was
# measured at 65 s of wall time.
SIM_WAIT_S = 300.0


def test_two_tunings_on_a_rope_in_the_report(ros_probe, start_module_sim, start_lift_node,
                                             tmp_path, capsys):
    from lift_kinematics_interfaces.action import GoToFloor
    from rclpy.action import ActionClient
    from rclpy.qos import QoSProfile
    from rosgraph_msgs.msg import Clock
    from std_srvs.srv import Trigger
    node = start_lift_node('lift_kinematics', wait=False, params={
        'use_sim_time': True, 'measured_joint_states': '/joint_states',
        'initial_floor': 'B1', 'publish_markers': False})
    sim = start_module_sim('lift_sim', command='trajectory', lockstep=True,
                           real_time_factor=5.0, rope_stiffness=EA, rope_damping=0.05,
                           machine_room_height=H, initial_position=-4.0)
    node = node.wait_ready(ros_probe)
    clock = ros_probe.subscribe(Clock, '/clock', QoSProfile(depth=10))

    def rest(seconds=REST_S):
        """Spin until ``seconds`` of sim time have passed (the car at rest)."""
        assert ros_probe.spin_until(lambda: clock.messages, START_TIMEOUT_S)
        until = _seconds(clock.messages[-1]) + seconds
        assert ros_probe.spin_until(lambda: _seconds(clock.messages[-1]) >= until,
                                    SIM_WAIT_S)
    # In lockstep the trajectory mode's clock stands until a trajectory comes: a goal away
    # and back (refused until the node has the clock and the car; no goal to the floor the
    # car rests at: it may need no trajectory) sends one; failing that, a simulator reset
    # makes the lift node re-home (its clock went back) and send one holding the car. From
    # then on its ticks pace the simulation, so the car rests in sim time. Not recorded.
    action = ActionClient(ros_probe.node, GoToFloor, node.topic('go_to_floor'))
    assert action.wait_for_server(timeout_sec=START_TIMEOUT_S)

    def go(floor, **limits):
        """Send a goal; return its result, or None if it took none in SIM_WAIT_S."""
        sent = action.send_goal_async(GoToFloor.Goal(floor=floor, **limits))
        assert ros_probe.spin_until(sent.done, START_TIMEOUT_S)
        future = sent.result().get_result_async()
        return (future.result().result if ros_probe.spin_until(future.done, SIM_WAIT_S)
                else None)

    def clock_runs():
        """Return whether the simulator's clock gets past 0.1 s within RESET_WAIT_S."""
        return ros_probe.spin_until(lambda: clock.messages
                                    and _seconds(clock.messages[-1]) >= 0.1, RESET_WAIT_S)

    reset = ros_probe.client(Trigger, sim.topic('reset'))
    failed = []  # goals back that failed in the warm-up (not recorded): tried again
    for _ in range(RESETS):
        away = go(FLOORS[0])
        if away is not None and away.success and clock_runs():
            back = go(FLOORS[1])
            if back is not None and back.success:
                break
            # Measured once on a machine at a load of 24: the way back ended in a tracking
            # fault (the simulator's car left at floor 1). The node re-homes at the measured
            # car; the next goal away (to where it stands) and back tries again.
            failed.append(back)
            continue
        ros_probe.spin_for(0.1)
        if clock_runs():
            continue  # the clock runs now: the next goal away is taken
        assert ros_probe.call(reset, Trigger.Request()).success
    else:
        pytest.fail(f'the simulator\'s clock stood still after {RESETS} goals and resets '
                    f'(goals back that failed: {failed})')
    ros_probe.node.destroy_client(reset)
    bag = tmp_path / 'bag'
    log = open(tmp_path / 'record.log', 'w')
    recorder = subprocess.Popen(
        [sys.executable, '-m', 'lift_kinematics.cli', 'record', str(bag), '--joint-states',
         '/joint_states', '--imu', IMU], stdout=log, stderr=subprocess.STDOUT,
        stdin=subprocess.DEVNULL, cwd=REPO)
    try:
        assert ros_probe.spin_until(lambda: 'first message on /joint_states' in (
            tmp_path / 'record.log').read_text(), START_TIMEOUT_S)
        for limits, _ in TUNINGS:
            for floor in FLOORS:
                rest()
                result = go(floor, max_velocity=SPEED, **limits)
                assert result is not None and result.success, result
        rest()  # after the last stop (B3, the ringing)
    finally:
        clock.close()
        action.destroy()
        recorder.send_signal(2)
        assert recorder.wait(STOP_TIMEOUT_S) == 0, (tmp_path / 'record.log').read_text()
        log.close()
    status = cli.main(['ride-quality', str(bag), '--imu', IMU, '--json', '--plot',
                       str(tmp_path / 'ride.png')])
    out = capsys.readouterr().out
    result = json.loads(out)
    runs = result['runs']
    report(capsys, 'ride quality, rope 3 Hz at B1, j = 2 m/s^3, then j1..j4 = 1, 1.5, 1.5, '
           '1 m/s^3:\n' + text(result))
    assert [run['direction'] for run in runs] == ['up', 'down'] * 2, out
    assert status == 0, out
    rated, four = runs[:2], runs[2:]
    compared = 0
    for fast, slow in zip(rated, four):
        for run, (_, jerks) in ((fast, TUNINGS[0]), (slow, TUNINGS[1])):
            assert set(run['sources']) == {'reference', 'measured', 'imu'}
            assert run['closed_form']['jerks'] == list(jerks)
            assert run['closed_form']['max_jerk'] == max(jerks)
            # The car on its rope rings about the reference: its jerk reads a little more.
            # A recording that lost samples in a run (a loaded machine's recorder; gaps up
            # to 0.1 s are bridged, the notes say so) may leave a figure not computable:
            # then the run's missing says why, never silence.
            if _known(run, 'max_jerk'):
                assert run['max_jerk'] == pytest.approx(max(jerks), rel=0.1)
            for phase, jerk in enumerate(jerks):
                if _known(run, f'j{phase + 1}'):
                    assert run['jerks'][phase] == pytest.approx(jerk, rel=0.1), (phase, run)
        # The vertical vibration where the acceleration is constant (the z): the
        # ringing each jerk phase leaves, less after the lower jerks. The four-jerk run's
        # constant-acceleration region is shorter (its 1 s ramps and their padding), and
        # Wk's tail after the speed-up can keep its signal from crossing 0 there: then the
        # figure is marked not computed, never invented.
        if not _known(fast, 'vibration z'):
            continue
        assert fast['vibration']['z'] is not None, fast
        if slow['vibration']['z'] is None:
            assert not _known(slow, 'vibration z') or (
                'vibration z: no whole cycle in its region' in slow['missing']), slow
        else:
            assert (slow['vibration']['z']['max_peak_to_peak']
                    < fast['vibration']['z']['max_peak_to_peak'])
            compared += 1
    assert compared, 'no gentle run with a vertical vibration figure to compare'
    assert CONFIG['floor_heights'][0] == -4.0


# The reason a run's figures of the accelerometer are not computed at all: a gap longer than
# the figures are taken across (lift_kinematics.bags.ride_quality.MAX_BRIDGE_S).
LOST = 'a gap of '


def _known(run, figure):
    """Return True unless the run's figures are refused for a gap (asserted with its reason).

    A figure a lost stretch of samples leaves uncomputed is None, and the run's missing says
    so: its own reason (``max_jerk: the 0.5 s window ...``, ``j2: ...``) or the gap the run's
    figures were refused for.
    """
    refused = [why for why in run['missing'] if why.startswith(LOST)
               and why.endswith('within the run: its figures are not computed')]
    if refused:
        assert run['max_jerk'] is None and run['vibration']['z'] is None, run
        return False
    value = (run['max_jerk'] if figure == 'max_jerk' else run['jerks'][int(figure[1]) - 1]
             if figure in ('j1', 'j2', 'j3', 'j4') else True)
    if value is None:
        assert any(why.startswith(f'{figure}: the 0.5 s window at ')
                   for why in run['missing']), (figure, run['missing'])
        return False
    return True


def _seconds(clock):
    """Return a rosgraph_msgs/Clock's time (s)."""
    return clock.clock.sec + clock.clock.nanosec * 1e-9
