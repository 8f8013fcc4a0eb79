"""CPU of the idle node at 100 Hz against the floor rclpy allows, measured in one run.

``python bench/bench_idle.py [--seconds 5] [--rounds 6] [--domain N]``

Two processes run side by side, every output of each subscribed by this process (raw, so
the probe spends no time deserialising, under an EventsExecutor):

``node``
    ``lift_kinematics_node`` as users run it (``node.main``, via ``bench_outputs.py serve
    --executor split``), shipped config, publish_rate 100 Hz, every output on, at rest.
``floor``
    a bare rclpy process (mode ``floor`` of this script) publishing what the idle node
    publishes, with the same QoS: a LiftReference, a Float64, a JointState and a
    Float64MultiArray at 100 Hz, a two-marker MarkerArray at 10 Hz, a CarState at 1 Hz (and
    a ~/journey publisher that sends nothing), from one timer under rclpy's
    ``EventsExecutor`` spun by ``spin_once(timeout_sec=0.1)`` in a loop (its ``spin()``
    busy-waits).

Then, ``--rounds`` times, the CPU of both (utime + stime from /proc/<pid>/stat, % of one
core) over the same ``--seconds`` of wall time, the ratio node / floor, the machine's load
(1-minute load average, and busy % of all cores from /proc/stat over the window) and the
rates the probe received. Last, the median and range of each column. Figures only; nothing
gates (the aim of issue 14: a ratio within 1.25). The machine is shared: compare the ratio
of one run, not absolute figures across runs. DDS stays on loopback; the domain is
``--domain``, else $LIFT_TEST_DOMAIN_ID, else 85.
"""

import argparse
import collections
import itertools
import os
from pathlib import Path
import signal
import statistics
import subprocess
import sys
import time

from bench_outputs import (bench_environment, cpu_seconds, output_types, REPO, spin_for,
                           start_node, stop_process, subscribe_outputs)

PERIOD_S = 0.01  # the node's publish_rate of 100 Hz
MARKER_EVERY = 10  # ticks: markers at 10 Hz
CAR_STATE_EVERY = 100  # ticks: car state at 1 Hz
READY_TIMEOUT_S = 60.0
WARM_UP_S = 2.0
# Topics whose rates are printed (the others are at 100 Hz like ~/reference, or silent).
RATE_TOPICS = ('reference', 'markers', 'car_state')


def floor(name):
    """Publish what the idle node publishes, from a bare node, until SIGINT or SIGTERM."""
    import rclpy
    from lift_kinematics.ros.qos import JOURNEY_QOS, REFERENCE_QOS
    from rclpy.experimental.events_executor import EventsExecutor
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import ColorRGBA
    from visualization_msgs.msg import Marker

    stop_requested = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda signum, frame: stop_requested.append(signum))
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(name)
    types = output_types()
    publishers = {topic: node.create_publisher(
        msg_type, f'~/{topic}', JOURNEY_QOS if topic == 'journey' else REFERENCE_QOS)
        for topic, msg_type in types.items()}
    reference = types['reference'](position=0.0, velocity=0.0)
    velocity = types['reference_velocity'](data=0.0)
    joint = types['joint_states'](name=['car_joint'], position=[0.0], velocity=[0.0])
    command = types['velocity_command'](data=[0.0])
    car = Marker(ns='car', type=Marker.CUBE, action=Marker.ADD)
    label = Marker(ns='car_label', type=Marker.TEXT_VIEW_FACING, action=Marker.ADD)
    for marker in (car, label):
        marker.pose.orientation.w = marker.scale.z = marker.color.a = 1.0
        marker.color = ColorRGBA(r=0.2, g=0.7, b=0.3, a=1.0)
    markers = types['markers'](markers=[car, label])
    car_state = types['car_state'](current_floor='G', destination_floor='G',
                                   next_stoppable_floor='G')
    for message in (reference, joint, car, label, car_state):
        message.header.frame_id = 'lift_shaft'
    clock = node.get_clock()
    ticks = itertools.count()

    def tick():
        count = next(ticks)
        stamp = clock.now().to_msg()
        reference.header.stamp = joint.header.stamp = stamp
        publishers['reference'].publish(reference)
        publishers['reference_velocity'].publish(velocity)
        publishers['joint_states'].publish(joint)
        publishers['velocity_command'].publish(command)
        if count % MARKER_EVERY == 0:
            car.header.stamp = label.header.stamp = stamp
            label.text = f'journey 0: at rest, {reference.position:.2f} m, +0.00 m/s'
            publishers['markers'].publish(markers)
        if count % CAR_STATE_EVERY == 0:
            car_state.header.stamp = stamp
            publishers['car_state'].publish(car_state)

    node.create_timer(PERIOD_S, tick)
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok() and not stop_requested:
            executor.spin_once(timeout_sec=0.1)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


def machine_ticks():
    """Return (busy, total) clock ticks of all cores since boot (/proc/stat)."""
    values = [int(v) for v in Path('/proc/stat').read_text().split('\n', 1)[0].split()[1:]]
    idle = values[3] + values[4]  # idle and iowait
    return sum(values) - idle, sum(values)


def run(seconds, rounds, domain):
    """Start the node and the floor, measure ``rounds`` windows of ``seconds``; print."""
    import rclpy
    from rclpy.experimental.events_executor import EventsExecutor

    env = bench_environment(domain)
    names = {'node': 'bench_idle_node', 'floor': 'bench_idle_floor'}
    processes = {
        'node': start_node('split', True, names['node'], env),
        'floor': subprocess.Popen([sys.executable, __file__, 'floor', '--name', names['floor']],
                                  env=env, cwd=REPO)}
    rclpy.init()
    probe = rclpy.create_node('bench_idle_probe')
    executor = EventsExecutor()  # the lightest probe: it competes for the same cores
    executor.add_node(probe)
    received = {who: collections.Counter() for who in names}

    def counter(who, topic):
        def count(message):
            received[who][topic] += 1
        return count

    for who, name in names.items():
        subscribe_outputs(probe, name, {topic: counter(who, topic) for topic in output_types()},
                          raw=True)
    try:
        deadline = time.monotonic() + READY_TIMEOUT_S
        while not all(received[who]['car_state'] for who in names):
            if time.monotonic() > deadline:
                raise RuntimeError(f'no ~/car_state within {READY_TIMEOUT_S:g} s: {received}')
            executor.spin_once(timeout_sec=0.1)
        spin_for(executor, WARM_UP_S)
        print(f'idle node vs floor at 100 Hz, every output subscribed, {rounds} rounds of '
              f'{seconds:g} s, both over the same windows (domain {domain}, '
              f'{os.cpu_count()} cores)')
        table = collections.defaultdict(list)
        for number in range(1, rounds + 1):
            order = list(names) if number % 2 else list(reversed(names))  # read in turn
            for counts in received.values():
                counts.clear()
            busy_0, total_0 = machine_ticks()
            cpu_0 = {who: cpu_seconds(processes[who].pid) for who in order}
            wall_0 = time.monotonic()
            spin_for(executor, seconds)
            cpu_1 = {who: cpu_seconds(processes[who].pid) for who in order}
            wall = time.monotonic() - wall_0
            busy_1, total_1 = machine_ticks()
            row = {who: (cpu_1[who] - cpu_0[who]) / wall * 100.0 for who in names}
            row['ratio'] = row['node'] / row['floor']
            row['machine'] = (busy_1 - busy_0) / (total_1 - total_0) * 100.0
            row['load'] = os.getloadavg()[0]
            for key, value in row.items():
                table[key].append(value)
            rates = '; '.join(
                f'{who} ' + ' '.join(f'{topic} {received[who][topic] / wall:.1f}'
                                     for topic in RATE_TOPICS) + ' Hz' for who in names)
            print(f'round {number}: node {row["node"]:5.1f} %, floor {row["floor"]:5.1f} % '
                  f'of a core, ratio {row["ratio"]:.2f}; machine busy {row["machine"]:3.0f} % '
                  f'of all cores, load {row["load"]:.2f}; received {rates}', flush=True)
        print('median (range): ' + ', '.join(
            f'{key} {statistics.median(values):.2f} ({min(values):.2f}-{max(values):.2f})'
            for key, values in table.items()))
    finally:
        probe.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()
        for process in processes.values():
            stop_process(process)


def main():
    """Parse the arguments and run a mode."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    sub = parser.add_subparsers(dest='mode')
    floor_parser = sub.add_parser('floor')
    floor_parser.add_argument('--name', required=True)
    parser.add_argument('--seconds', type=float, default=5.0)
    parser.add_argument('--rounds', type=int, default=6)
    parser.add_argument('--domain', type=int,
                        default=int(os.environ.get('LIFT_TEST_DOMAIN_ID', '85')))
    args = parser.parse_args()
    if args.mode == 'floor':
        floor(args.name)
    else:
        run(args.seconds, args.rounds, args.domain)


if __name__ == '__main__':
    main()
