"""CPU and stream timing of the idle node at 100 Hz: outputs on/off, two executors.

``python bench/bench_outputs.py [--seconds 10] [--calls 5] [--domain N] [--executors ...]``

For each executor set-up and each output set, a node process is started (mode ``serve``).
Executors: ``split`` is the node's own ``main`` (a MultiThreadedExecutor with 3 threads for
the services and the action, the stream node's timer in a StreamThread of its own);
``one-multi-threaded`` spins both nodes in one MultiThreadedExecutor (the design before);
``events`` spins both in ``rclpy.experimental.events_executor.EventsExecutor`` (C++, one
thread). Output sets: every output on (~/reference, ~/reference_velocity, ~/joint_states,
~/velocity_command, ~/markers, plus ~/car_state and ~/journey, which have no switch); or the
publish_* switches off. This process then:

1. subscribes to every topic the node publishes (a controller and RViz would), waits 2 s;
2. measures the node's CPU over ``--seconds`` from /proc/<pid>/stat (utime + stime, as %
   of one core) and the stream's header-stamp gaps;
3. calls ~/plan_journey ``--calls`` times for 100,000 samples, back to back, and prints the
   call times and the stream's largest gap while they are served (how long a response
   holds up the timer).

Figures only; nothing gates. The machine is shared: compare the rows of one run.
DDS stays on loopback; the domain is ``--domain``, else $LIFT_TEST_DOMAIN_ID, else 85.
``bench/bench_idle.py`` starts its node with :func:`start_node` and subscribes with
:func:`subscribe_outputs`.
"""

import argparse
import os
from pathlib import Path
import signal
import statistics
import subprocess
import sys
import time

import numpy as np

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / 'config' / 'lift_kinematics.yaml'
SWITCHES = ('publish_joint_trajectory', 'publish_joint_states', 'publish_velocity_command',
            'publish_markers')
EXECUTORS = ('split', 'one-multi-threaded', 'events')
NS = 1_000_000_000
BIG_SAMPLES = 100_000


def node_arguments(name, outputs_on=True):
    """Return the ROS arguments of a bench node: the shipped config, ``name``, the switches."""
    value = 'true' if outputs_on else 'false'
    args = ['--ros-args', '--params-file', str(CONFIG), '-r', f'__node:={name}']
    for switch in SWITCHES:
        args += ['-p', f'{switch}:={value}']
    return args


def serve(executor_name, outputs_on, name):
    """Run the node under ``executor_name`` until SIGINT/SIGTERM (the bench's node process).

    ``split`` is the node's own ``main``, so the bench measures what users run.
    """
    from lift_kinematics.ros import node as node_module
    args = node_arguments(name, outputs_on)
    if executor_name == 'split':
        sys.exit(node_module.main(args))
    import rclpy
    from rclpy.executors import MultiThreadedExecutor
    from rclpy.experimental.events_executor import EventsExecutor
    from rclpy.signals import SignalHandlerOptions

    from lift_kinematics.ros.signals import record_stop_signals
    stop_requested = record_stop_signals()  # as the node's main does
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = node_module.LiftKinematicsNode()
    executor = (EventsExecutor() if executor_name == 'events'
                else MultiThreadedExecutor(num_threads=3))
    executor.add_node(node)
    executor.add_node(node.stream_node)
    try:
        while rclpy.ok() and not stop_requested:
            executor.spin_once(timeout_sec=0.1)
    finally:
        executor.remove_node(node.stream_node)
        node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()


def start_node(executor_name, outputs_on, name, env):
    """Start a node process (mode ``serve`` of this script); return its Popen."""
    return subprocess.Popen(
        [sys.executable, __file__, 'serve', '--executor', executor_name, '--name', name,
         '--outputs', 'on' if outputs_on else 'off'], env=env, cwd=REPO)


def stop_process(process):
    """Send ``process`` SIGINT and wait for it to exit."""
    process.send_signal(signal.SIGINT)
    process.wait(timeout=30)


def bench_environment(domain):
    """Keep DDS on loopback in domain ``domain``, here and in children; return their env."""
    settings = dict(ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(domain))
    os.environ.update(settings)
    return dict(os.environ, PYTHONUNBUFFERED='1')


def output_types():
    """Return {topic: message type} of every topic an idle node publishes (its outputs)."""
    from lift_kinematics_interfaces.msg import CarState, Journey, LiftReference
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64, Float64MultiArray
    from visualization_msgs.msg import MarkerArray
    return {'reference': LiftReference, 'reference_velocity': Float64,
            'joint_states': JointState, 'velocity_command': Float64MultiArray,
            'markers': MarkerArray, 'car_state': CarState, 'journey': Journey}


def subscribe_outputs(node, name, callbacks=None, raw=False):
    """Subscribe ``node`` to every output of node ``/name``, as a controller and RViz would.

    :param callbacks: {topic: callback}; other topics get one that drops the message
    :param raw: take serialised messages (the probe then spends no time deserialising)
    :return: the subscriptions, by topic
    """
    from lift_kinematics.ros.qos import JOURNEY_QOS
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    callbacks = callbacks or {}
    return {topic: node.create_subscription(
        msg_type, f'/{name}/{topic}', callbacks.get(topic, lambda message: None),
        JOURNEY_QOS if topic == 'journey' else qos, raw=raw)
        for topic, msg_type in output_types().items()}


def spin_for(executor, seconds):
    """Spin ``executor`` for ``seconds`` of wall time."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.01)


def cpu_seconds(pid):
    """Return utime + stime of process ``pid`` in s (/proc/<pid>/stat)."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def stamps_s(messages):
    """Return header stamps of ``messages`` in s."""
    return np.array([m.header.stamp.sec * NS + m.header.stamp.nanosec for m in messages]) / NS


def gap_text(gaps_s):
    """Return 'median / max ms, N over 20 ms' of stamp gaps (s)."""
    if gaps_s.size == 0:
        return 'no gaps'
    return (f'median {np.median(gaps_s) * 1e3:.2f} / max {gaps_s.max() * 1e3:.1f} ms, '
            f'{int((gaps_s > 0.02).sum())} of {gaps_s.size} over 20 ms')


def measure(executor_name, outputs_on, seconds, calls, env):
    """Start a node, measure it (see the module docstring); return a dict of figures."""
    import rclpy
    from lift_kinematics_interfaces.srv import PlanJourney
    from rclpy.executors import SingleThreadedExecutor

    name = f'bench_{executor_name.replace("-", "_")}_{"on" if outputs_on else "off"}'
    process = start_node(executor_name, outputs_on, name, env)
    node = rclpy.create_node(f'{name}_probe')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    references = []
    subscribe_outputs(node, name, {'reference': references.append})
    client = node.create_client(PlanJourney, f'/{name}/plan_journey')
    try:
        if not client.wait_for_service(timeout_sec=60.0):
            raise RuntimeError(f'{name} did not start')
        spin_for(executor, 2.0)
        references.clear()
        cpu_0, wall_0 = cpu_seconds(process.pid), time.monotonic()
        spin_for(executor, seconds)
        cpu = (cpu_seconds(process.pid) - cpu_0) / (time.monotonic() - wall_0) * 100.0
        idle_gaps = np.diff(stamps_s(references))
        references.clear()
        period = 6.2 / (BIG_SAMPLES - 1)  # the paper's 8 m journey at the node's limits
        durations = []
        for _ in range(calls):
            begin = time.perf_counter()
            future = client.call_async(PlanJourney.Request(distance=8.0, sample_period=period))
            while not future.done():
                executor.spin_once(timeout_sec=0.01)
            durations.append(time.perf_counter() - begin)
            assert future.result().success and len(future.result().time) == BIG_SAMPLES
        spin_for(executor, 0.2)
        busy_gaps = np.diff(stamps_s(references))
        return {'cpu': cpu, 'idle': idle_gaps, 'busy': busy_gaps, 'calls': durations}
    finally:
        node.destroy_node()
        executor.shutdown()
        stop_process(process)


def run(seconds, calls, domain, executors):
    """Measure each of ``executors`` with each output set; print a table."""
    import rclpy
    env = bench_environment(domain)
    rclpy.init()
    try:
        print(f'idle node at 100 Hz, {seconds:g} s each, then {calls} responses of '
              f'{BIG_SAMPLES} samples (domain {domain})')
        for executor_name in executors:
            for outputs_on in (True, False):
                figures = measure(executor_name, outputs_on, seconds, calls, env)
                print(f'{executor_name:>18} outputs {"on " if outputs_on else "off"}: '
                      f'CPU {figures["cpu"]:5.1f} % of a core; idle gaps '
                      f'{gap_text(figures["idle"])}; during responses: gaps '
                      f'{gap_text(figures["busy"])}, call median '
                      f'{statistics.median(figures["calls"]) * 1e3:.0f} ms', flush=True)
    finally:
        rclpy.try_shutdown()


def main():
    """Parse the arguments and run a mode."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    sub = parser.add_subparsers(dest='mode')
    serve_parser = sub.add_parser('serve')
    serve_parser.add_argument('--executor', choices=EXECUTORS, required=True)
    serve_parser.add_argument('--outputs', choices=('on', 'off'), required=True)
    serve_parser.add_argument('--name', required=True)
    parser.add_argument('--seconds', type=float, default=10.0)
    parser.add_argument('--calls', type=int, default=5)
    parser.add_argument('--executors', nargs='+', choices=EXECUTORS, default=EXECUTORS,
                        help='executor set-ups to measure (default: all)')
    parser.add_argument('--domain', type=int,
                        default=int(os.environ.get('LIFT_TEST_DOMAIN_ID', '85')))
    args = parser.parse_args()
    if args.mode == 'serve':
        serve(args.executor, args.outputs == 'on', args.name)
    else:
        run(args.seconds, args.calls, args.domain, args.executors)


if __name__ == '__main__':
    main()
