"""Benchmark the MuJoCo car: simulated seconds per wall second and tracking error per mode.

Run: LIFT_TEST_DOMAIN_ID=<id> AMENT_PREFIX_PATH=$PWD/.venv .venv/bin/python bench/bench_sim.py

1. The core alone (lift_kinematics.sim.car in process): the paper's 8 m journey plus 1 s at
   rest, per command mode (velocity: a command every 10 ms, as the lift node at 100 Hz).
2. The whole loop over DDS: lift_sim_node and lift_kinematics_node (use_sim_time, following
   the simulator's /joint_states) as processes, the journey started with ~/plan_journey,
   per mode in lockstep at real_time_factor 1000 (as fast as the loop goes: the node's
   ticks pace the simulator), and velocity mode free-running at real_time_factor 1 and 5
   (there a command's latency costs sim time: the error grows with the factor and the
   machine's load; the node's max_tracking_error is raised to FREE_MAX_ERROR so that it
   does not stop the car on it). Speed from /clock over the journey's second half; error
   and levelling (REST_S after the journey's end) from /joint_states against the closed
   form.

Starts its processes on LIFT_TEST_DOMAIN_ID (DDS on loopback). Prints; gates on nothing. The
machine is shared: compare the rows of one run.
"""

from pathlib import Path
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))
from support import nodes  # noqa: E402 - the tests' node processes (sets DDS to loopback)
from support.constants import REPO  # noqa: E402
from support.load_clients import stamp_ns  # noqa: E402
from support.sim_process import SimProcess  # noqa: E402

from lift_kinematics import LiftLimits, plan_journey  # noqa: E402
from lift_kinematics.sim.car import SimCar  # noqa: E402
from lift_kinematics.plan.knots import trajectory_knots  # noqa: E402

JOURNEY = plan_journey(8.0, LiftLimits(2.5, 1.0, 2.0))
URDF = (REPO / 'urdf' / 'lift_car.urdf').read_text()
REST_S = 1.0  # simulated after the journey
FREE_MAX_ERROR = 1.0  # m: the node's max_tracking_error when the simulator runs freely
PERIOD_NS = 10_000_000


def bench_core():
    """Print the in-process car's speed and tracking error per mode."""
    for command in ('trajectory', 'velocity'):
        car = SimCar(URDF, command=command)
        if command == 'trajectory':
            car.set_trajectory(trajectory_knots(JOURNEY))
        end_ns = round((JOURNEY.duration + REST_S) * 1e9)
        times, positions = [], []
        began = time.perf_counter()
        while car.time_ns < end_ns:
            if command == 'velocity':
                car.set_velocity(float(JOURNEY.sample(car.time_ns * 1e-9).velocity))
            car.advance(PERIOD_NS // car.step_ns)
            times.append(car.time_ns)
            positions.append(car.position)
        wall = time.perf_counter() - began
        error = np.array(positions) - JOURNEY.sample(np.array(times) * 1e-9).position
        print(f'core       {command:10s}  {end_ns * 1e-9 / wall:7.1f} sim s/wall s  worst '
              f'{np.abs(error).max() * 1e3:8.4f} mm  levelling {error[-1] * 1e3:+.2e} mm')


def bench_loop(probe, log_dir, command, lockstep, rtf):
    """Run the sim and the lift node over DDS; print speed and tracking error."""
    from lift_kinematics_interfaces.srv import PlanJourney
    from lift_kinematics.ros.qos import RECORD_STREAM_QOS
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    clock = probe.subscribe(Clock, '/clock', RECORD_STREAM_QOS)
    states = probe.subscribe(JointState, '/joint_states', RECORD_STREAM_QOS)
    sim = SimProcess('lift_sim', {'command': command, 'lockstep': lockstep,
                                  'real_time_factor': rtf}, nodes.DOMAIN_ID, log_dir)
    params = {'use_sim_time': True, 'measured_joint_states': '/joint_states'}
    if not lockstep:
        params['max_tracking_error'] = FREE_MAX_ERROR
    node = nodes.LiftNodeProcess('lift_kinematics', '', params, nodes.DOMAIN_ID, log_dir)
    try:
        sim.wait_ready(probe)
        node.wait_ready(probe)
        plan = probe.plan_client(node.topic('plan_journey'))
        # Refused until the node has its clock and its first measured state (the simulator
        # in lockstep may stand at its first tick, sending it again every 0.1 s).
        deadline = time.monotonic() + nodes.START_TIMEOUT_S
        while not (answer := probe.call(plan, PlanJourney.Request(distance=8.0, start=True))
                   ).success and time.monotonic() < deadline:
            probe.spin_for(0.1)
        assert answer.success, answer.message
        start_ns = stamp_ns(answer.start_time)
        # Speed over the journey's second half (in trajectory mode the simulator runs freely
        # from the start until the node's first tick paces it); levelling after REST_S.
        end_ns = start_ns + round(JOURNEY.duration * 1e9)
        rest_ns = end_ns + round(REST_S * 1e9)
        probe.spin_until(lambda: clock.messages and stamp_ns(
            clock.messages[-1].clock) >= (start_ns + end_ns) // 2, 120.0)
        first = len(clock)
        probe.spin_until(lambda: stamp_ns(clock.messages[-1].clock) >= end_ns, 120.0)
        last = len(clock)
        probe.spin_until(lambda: stamp_ns(clock.messages[-1].clock) >= rest_ns, 120.0)
        ticks = [stamp_ns(m.clock) for m in clock.messages[first:last]]
        wall = clock.received[last - 1] - clock.received[first]
        rows = [(stamp_ns(m.header.stamp), m.position[0]) for m in states.messages
                if start_ns <= stamp_ns(m.header.stamp) <= rest_ns]
        t_ns, position = (np.array(x) for x in zip(*rows))
        error = position - JOURNEY.sample((t_ns - start_ns) * 1e-9).position
        mode = f'{command}, {"lockstep" if lockstep else "free"}, rtf {rtf:g}'
        print(f'loop       {mode:30s}  {(ticks[-1] - ticks[0]) * 1e-9 / wall:7.1f} sim s/wall s'
              f'  worst {np.abs(error).max() * 1e3:8.4f} mm  levelling '
              f'{error[-1] * 1e3:+.2e} mm')
    finally:
        for process in (node, sim):
            process.stop()
        clock.close()
        states.close()


def main():
    """Run both parts."""
    bench_core()
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=nodes.DOMAIN_ID,
               signal_handler_options=SignalHandlerOptions.NO)
    probe = nodes.RosProbe(context, 'bench_sim')
    try:
        with tempfile.TemporaryDirectory() as log_dir:
            for command, lockstep, rtf in (('trajectory', True, 1000.0),
                                           ('velocity', True, 1000.0),
                                           ('velocity', False, 1.0),
                                           ('velocity', False, 5.0)):
                bench_loop(probe, log_dir, command, lockstep, rtf)
    finally:
        probe.destroy()
        context.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
