"""sim.launch.py's two processes, started as ``ros2 launch`` would: a goal arrives level.

There is no ``ros2 launch`` here: test/support/launch_description.py evaluates the launch file and
gives the command line of each of its nodes (executable, node name, params files, remaps),
and this starts exactly those, for each command mode, in lockstep (so it holds on a loaded
machine; velocity mode faster than real time). A goal from G to floor 2 must succeed with
the measured car level: the result's measured_position and the simulator's joint state at
the instant the reference arrived within levelling_tolerance of the floor. It prints the
worst tracking error of the measured car against the node's reference car (its
~/joint_states) at the same stamps. ``lift-kinematics record --joint-states /joint_states``
records the run, and check-bag must pass the bag with the node's own max_tracking_error and
report the motion's tracking error this test computes from the joint states it received.
"""

from pathlib import Path
import signal
import subprocess
import sys
import time
import types

from lift_kinematics import cli, LiftLimits, MotionState
from lift_kinematics.car.announcement import KIND_NAMES, rebuild
from lift_kinematics.bags.check import check_bag
from lift_kinematics.ros.topics import MEASURED_TOPIC as MEASURED
import numpy as np
import pytest
from support.car_client import DEEP_JOURNEYS, go_when_ready
from support.launch_description import command_line, describe
from support.sim_process import SimProcess
from support.constants import CONFIG_VALUES as CONFIG, REPO
from support.nodes import LiftNodeProcess, report, START_TIMEOUT_S, STOP_TIMEOUT_S
from support.load_clients import stamp_ns

SIM_LAUNCH = REPO / 'launch' / 'sim.launch.py'
FLOOR = '2'
HEIGHT = CONFIG['floor_heights'][CONFIG['floor_names'].index(FLOOR)]
# What each executable serves once it is up (the wait for it; conftest's node helpers).
READY = {'lift_sim_node': SimProcess.READY_SERVICE,
         'lift_kinematics_node': LiftNodeProcess.READY_SERVICE}
RESULT_TIMEOUT_S = 60.0  # wall s: bounds the wait, never measured


class LaunchedProcess(LiftNodeProcess):
    """A process started from a launch_description.Command (its executable and arguments)."""

    def __init__(self, command, domain_id, log_dir):
        """Start ``command`` (does not wait: see :meth:`wait_ready`)."""
        self.READY_SERVICE = READY[Path(command.executable).name]
        super().__init__(command.name, command.namespace, None, domain_id, log_dir,
                         command.arguments, config=None, executable=command.executable)


@pytest.fixture
def launch(ros_probe, ros_domain_id, tmp_path):
    """Return a function that starts every node of sim.launch.py for its arguments.

    All start at once, as ros2 launch starts them; the call returns once each serves its
    ready service. Those still running at the end get SIGINT and must exit cleanly.
    """
    started = []

    def start(**arguments):
        processes = [LaunchedProcess(command_line(node, tmp_path), ros_domain_id, tmp_path)
                     for node in describe(SIM_LAUNCH, **arguments).nodes]
        started.extend(processes)
        for process in processes:
            process.wait_ready(ros_probe)
        return processes

    yield start
    for process in started:
        process.send_signal(signal.SIGINT)
    for process in started:
        process.wait_exit().assert_clean(process.fqn)


def check_options(**overrides):
    """Check-bag options as the command line's defaults, with ``overrides``."""
    args = cli.build_parser().parse_args(['check-bag', 'BAG'])
    return types.SimpleNamespace(**{**vars(args), **overrides})


class Recorder:
    """``lift-kinematics record BAG --joint-states /joint_states`` as a subprocess."""

    def __init__(self, bag, log_dir):
        self.bag = bag
        self._log = log_dir / 'record.stdout'
        with open(self._log, 'w') as out:
            self.process = subprocess.Popen(
                [sys.executable, '-m', 'lift_kinematics.cli', 'record', str(bag),
                 '--joint-states', MEASURED], stdout=out, stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL, cwd=REPO)

    def output(self):
        return self._log.read_text()

    def wait_recording(self, probe, node):
        """Wait until it records the measured car and subscribes to the node's topics.

        Not ``record: ready``: in trajectory lockstep the node streams nothing until a motion.
        The simulator sends its joint state again to a subscriber that joined while it waits.
        """
        def subscribed(topic):
            return any(info.node_name.startswith('lift_kinematics_recorder_') for info in
                       probe.node.get_subscriptions_info_by_topic(node.topic(topic)))

        def recording():
            return f'first message on {MEASURED}' in self.output() and all(
                subscribed(topic) for topic in ('reference', 'journey'))
        assert probe.spin_until(recording, START_TIMEOUT_S), self.output()

    def stop(self):
        """SIGINT; return its output once it exited cleanly."""
        self.process.send_signal(signal.SIGINT)
        assert self.process.wait(STOP_TIMEOUT_S) == 0, self.output()
        return self.output()


def expected_tracking(journeys, measured):
    """Return (worst |measured - reference| m, instants) over the one motion's span.

    The reference is rebuilt with the library from the node's announcement (~/journey).
    """
    (message,) = journeys.messages
    start = MotionState(message.start_position, message.start_velocity,
                        message.start_acceleration)
    motion = rebuild(KIND_NAMES[message.kind], start, message.target_position,
                     message.distance, LiftLimits(message.max_velocity,
                                                  message.max_acceleration, message.max_jerk))
    start_ns = stamp_ns(message.header.stamp)
    end_ns = start_ns + round(motion.duration * 1e9)
    at = {stamp_ns(m.header.stamp): m.position[0] for m in measured.messages}  # (resent)
    t_ns = np.array(sorted(t for t in at if start_ns <= t <= end_ns))
    position = np.array([at[t] for t in t_ns])
    error = np.abs(position - motion.sample((t_ns - start_ns) / 1e9).position)
    return float(error.max()), t_ns.size


# Trajectory mode's lockstep holds only between motions: within one the simulator runs at its
# pace whatever the node does, and a node starved for measurement_timeout / real_time_factor
# of wall time faults (seen at 10x under load 14: 0.5 s of sim time is 50 ms). Velocity mode
# advances one command per tick of the node, so it runs as fast as the loop allows.
@pytest.mark.parametrize('command, real_time_factor', [('trajectory', '1.0'),
                                                       ('velocity', '10.0')])
def test_launched_nodes_bring_a_goal_level(ros_probe, launch, command, real_time_factor,
                                           tmp_path, capsys):
    from lift_kinematics_interfaces.action import GoToFloor
    from lift_kinematics_interfaces.msg import Journey
    from rclpy.action import ActionClient
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import JointState
    deep = QoSProfile(depth=5000)  # every message of the run (reliable, volatile)
    measured = ros_probe.subscribe(JointState, MEASURED, deep)
    began = time.monotonic()
    arguments = {'command': command, 'lockstep': 'true', 'real_time_factor': real_time_factor}
    sim, lift = launch(**arguments)
    reference = ros_probe.subscribe(JointState, lift.topic('joint_states'), deep)
    journeys = ros_probe.subscribe(Journey, lift.topic('journey'), DEEP_JOURNEYS)
    action = ActionClient(ros_probe.node, GoToFloor, lift.topic('go_to_floor'))
    recorder = Recorder(tmp_path / 'bag', tmp_path)
    try:
        assert action.wait_for_server(timeout_sec=START_TIMEOUT_S)
        recorder.wait_recording(ros_probe, lift)
        moved = time.monotonic()
        result = go_when_ready(ros_probe, action, FLOOR, RESULT_TIMEOUT_S)
        wall = time.monotonic() - moved
        assert result.success, result.message
        # The instant the reference arrived: its first tick at rest at the floor (which may
        # come in after the result).

        def arrival():
            return next((stamp_ns(m.header.stamp) for m in reference.messages
                         if m.position[0] == HEIGHT and m.velocity[0] == 0.0), None)
        assert ros_probe.spin_until(lambda: arrival() is not None), 'the reference never arrived'
        arrived_ns = arrival()
        assert ros_probe.spin_until(lambda: any(
            stamp_ns(m.header.stamp) == arrived_ns for m in measured.messages)), \
            'no measured state at the arrival'
        recorded = recorder.stop()
    finally:
        recorder.process.kill()  # (if it has not exited)
        action.destroy()
        for inbox in (measured, reference, journeys):
            inbox.close()
    tolerance = CONFIG['levelling_tolerance']
    assert abs(result.measured_position - HEIGHT) <= tolerance
    # The measured car against the reference car at the same stamps (the node's tick and the
    # simulator's joint states are both on the 10 ms grid of the simulator's clock).
    car = {stamp_ns(m.header.stamp): m.position[0] for m in measured.messages}
    assert abs(car[arrived_ns] - HEIGHT) <= tolerance
    pairs = np.array([(car[t], m.position[0]) for m in reference.messages
                      if (t := stamp_ns(m.header.stamp)) in car])
    assert len(pairs) > 100
    error = pairs[:, 0] - pairs[:, 1]
    report(capsys, f'sim.launch.py command:={command} (lockstep, {real_time_factor}x): G to '
           f'{FLOOR} ({HEIGHT:g} m) in {wall:.2f} wall s ({time.monotonic() - began:.2f} with '
           f'start-up); worst tracking error {np.abs(error).max() * 1e3:.3f} mm over '
           f'{len(pairs)} ticks; at arrival {(car[arrived_ns] - HEIGHT) * 1e3:+.2e} mm, '
           f'result measured_position {(result.measured_position - HEIGHT) * 1e3:+.2e} mm')
    assert np.abs(error).max() <= CONFIG['max_tracking_error']
    # The bag: check-bag passes it with the node's own max_tracking_error, and reports the
    # motion's tracking error over exactly the measured states this test received.
    (launched,) = [node for node in describe(SIM_LAUNCH, **arguments).nodes
                   if node.executable == 'lift_kinematics_node']
    limit = launched.parameters[1].get('max_tracking_error', CONFIG['max_tracking_error'])
    bag_report = check_bag(recorder.bag, check_options(max_tracking_error=limit))
    text = bag_report.text()
    assert not bag_report.problems, recorded + text
    worst, instants = expected_tracking(journeys, measured)
    assert f"    journey 1 (goal to floor '{FLOOR}'): tracking error {worst * 1e3:.3f} mm " \
        f'over {instants} instant(s)' in text, text
