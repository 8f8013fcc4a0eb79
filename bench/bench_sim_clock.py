"""How fast the node follows /clock under sim time: the lag from /clock to its tick, and CPU.

``python bench/bench_sim_clock.py [--ticks 1000] [--steps 1] [--domain N]``

A ``lift_kinematics_node`` process (shipped config, ``use_sim_time:=true``, every output on)
is driven by this process in lockstep, as the tests and a simulator in lockstep drive it:
/clock moves on by one tick of the node (10 ms at 100 Hz) in ``--steps`` messages, then this
process waits for the node's ``~/reference`` stamped at that time. Printed: the lag from the
last /clock message to that reference (median, p90, max, ms), the ticks per wall second, and
the node's CPU per tick (utime + stime from /proc, ms). Figures only; nothing gates. The
machine is shared: compare runs made side by side. DDS stays on loopback; the domain is
``--domain``, else $LIFT_TEST_DOMAIN_ID, else 85.
"""

import argparse
import os
from pathlib import Path
import subprocess
import sys
import time

from bench_outputs import bench_environment, cpu_seconds, node_arguments, REPO, stop_process
import numpy as np

NS = 1_000_000_000
TICK_NS = 10_000_000  # one tick of the shipped config's 100 Hz stream
START_NS = 1000 * NS  # sim time of the first tick
WAIT_S = 10.0  # longest wait for one tick (wall s)
NAME = 'bench_sim_clock'
NODE_EXECUTABLE = Path(sys.executable).with_name('lift_kinematics_node')  # the venv's


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--ticks', type=int, default=1000)
    parser.add_argument('--steps', type=int, default=1, help='/clock messages per tick')
    parser.add_argument('--domain', type=int,
                        default=int(os.environ.get('LIFT_TEST_DOMAIN_ID', 85)))
    options = parser.parse_args()
    env = bench_environment(options.domain)
    import rclpy
    from lift_kinematics_interfaces.msg import LiftReference
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    node_process = subprocess.Popen(
        [str(NODE_EXECUTABLE), *node_arguments(NAME), '-p', 'use_sim_time:=true'], env=env,
        cwd=REPO)
    rclpy.init()
    probe = rclpy.create_node('bench_sim_clock_driver')
    executor = SingleThreadedExecutor()
    executor.add_node(probe)
    stamps = []
    probe.create_subscription(
        LiftReference, f'/{NAME}/reference',
        lambda m: stamps.append(m.header.stamp.sec * NS + m.header.stamp.nanosec),
        QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    clock = probe.create_publisher(Clock, '/clock', 10)

    def publish(t_ns):
        message = Clock()
        message.clock.sec, message.clock.nanosec = divmod(t_ns, NS)
        clock.publish(message)

    def wait_tick(t_ns):
        deadline = time.monotonic() + WAIT_S
        while not (stamps and stamps[-1] == t_ns):
            if time.monotonic() > deadline:
                raise SystemExit(f'no tick of the node at sim time {t_ns} ns')
            executor.spin_once(timeout_sec=0.01)

    try:
        t_ns = START_NS
        while not stamps:  # the node up and matched: its first tick at START_NS
            publish(t_ns)
            executor.spin_once(timeout_sec=0.5)
        wait_tick(t_ns)
        lags_s = []
        cpu_before, wall_before = cpu_seconds(node_process.pid), time.monotonic()
        for _ in range(options.ticks):
            for step in range(options.steps):
                publish(t_ns + (step + 1) * TICK_NS // options.steps)
            sent = time.monotonic()
            t_ns += TICK_NS
            wait_tick(t_ns)
            lags_s.append(time.monotonic() - sent)
        wall_s = time.monotonic() - wall_before
        cpu_s = cpu_seconds(node_process.pid) - cpu_before
        lags_ms = np.array(lags_s) * 1e3
        print(f'{options.ticks} ticks, {options.steps} /clock message(s) a tick: lag '
              f'median {np.median(lags_ms):.2f} / p90 {np.percentile(lags_ms, 90):.2f} / '
              f'max {lags_ms.max():.2f} ms; {options.ticks / wall_s:.0f} ticks per wall s; '
              f'node CPU {cpu_s / options.ticks * 1e3:.2f} ms per tick; '
              f'load {os.getloadavg()[0]:.2f}')
    finally:
        stop_process(node_process)
        probe.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
