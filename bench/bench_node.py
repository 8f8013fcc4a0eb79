"""Service latency and stream timing of a real node process, as test_node.py once printed them.

``python bench/bench_node.py [--domain N] [--parts PART ...]`` (from the repo root, in the
project's .venv; the parts, all by default: service, stream, rate, estimate, goals,
in_process)

A ``lift_kinematics_node`` process (config/lift_kinematics.yaml) is started (its start-up,
from the process's start to its first answered ~/plan_journey, is printed); this process
then prints:

1. ``service``: the round trip of 200 ~/plan_journey calls of 1,000 samples (median, p99,
   max);
2. ``stream``: the stream's header-stamp gaps idle (1 s), then while 10 responses of
   ``max_samples`` (100,000) samples are served back to back;
3. ``rate``: the stream's rate and gap spread (on receipt and of header stamps) over the
   paper's 8 m journey (d = 8 m, v = 2.5 m/s, a = 1 m/s^2, j = 2 m/s^3), started through
   the service.

Then a second node, the same config with a building of 64 floors (3.5 m apart, the car at
the lowest), for:

4. ``estimate``: the round trip of ~/estimate over all 64 floors, 100 calls with the car at
   rest and 100 while it travels (a goal to the top floor; the estimate is then planned
   from the moving state);
5. ``goals``: 40 ~/go_to_floor goals, each sent while the car travels to the one before
   (so each plans from a moving state and preempts): from the send to the goal's
   acceptance on receipt, and from the send to the first ~/reference set-point of the new
   motion on receipt (which waits for the stream's next tick: up to 1 / publish_rate).

And in this process, without ROS:

6. ``in_process``: the planning call a goal makes on acceptance (``Car.go_to_floor``, on a
   car of the 64-floor building, each goal taken while the car travels to the one before)
   and ``Car.estimates`` of the 64 floors (one call) from such moving states.

Figures only; nothing gates. The machine is shared: compare figures of one run.
DDS stays on loopback (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST); the domain is ``--domain``,
else $LIFT_TEST_DOMAIN_ID, else 86.
"""

import argparse
import os
from pathlib import Path
import signal
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / 'config' / 'lift_kinematics.yaml'
CONFIG_VALUES = yaml.safe_load(CONFIG.read_text())['/**']['ros__parameters']
NODE_EXECUTABLE = Path(sys.executable).with_name('lift_kinematics_node')
NAME = 'bench_node'
NS = 1_000_000_000
PAPER = {'distance': 8.0, 'max_velocity': 2.5, 'max_acceleration': 1.0, 'max_jerk': 2.0}
PAPER_DURATION_S = 6.2  # the paper's printed journey time
LATENCY_CALLS = 200
LATENCY_SAMPLES = 1000
BIG_CALLS = 10
FLOORS = 64
FLOOR_SPACING_M = 3.5
ESTIMATE_CALLS = 100
GOALS = 40
PARTS = ('service', 'stream', 'rate', 'estimate', 'goals', 'in_process')


def building(floors=FLOORS):
    """Return (names, heights) of a building of ``floors`` floors FLOOR_SPACING_M apart."""
    return [f'F{i}' for i in range(floors)], [i * FLOOR_SPACING_M for i in range(floors)]


def spread(values_s):
    """Return 'min / median / max / std' of ``values_s`` (s) in ms."""
    ms = np.asarray(values_s) * 1e3
    return (f'min {ms.min():.2f} / median {np.median(ms):.2f} / max {ms.max():.2f} / '
            f'std {ms.std():.2f} ms')


def stamps_s(messages):
    """Return header stamps of ``messages`` in s."""
    return np.array([m.header.stamp.sec * NS + m.header.stamp.nanosec for m in messages]) / NS


class Probe:
    """This process's rclpy node: the clients and the ~/reference subscription of node ``name``."""

    def __init__(self, name=NAME):
        """Create the node, clients and subscription (rclpy initialised)."""
        import rclpy
        from lift_kinematics_interfaces.action import GoToFloor
        from lift_kinematics_interfaces.msg import LiftReference
        from lift_kinematics_interfaces.srv import EstimateArrival, PlanJourney
        from rclpy.action import ActionClient
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        self.node = rclpy.create_node(f'{name}_probe')
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.references, self.received = [], []
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.node.create_subscription(LiftReference, f'/{name}/reference', self._on_reference,
                                      qos)
        self.client = self.node.create_client(PlanJourney, f'/{name}/plan_journey')
        self.request_type = PlanJourney.Request
        self.estimate_client = self.node.create_client(EstimateArrival, f'/{name}/estimate')
        self.goals = ActionClient(self.node, GoToFloor, f'/{name}/go_to_floor')
        self.goal_type = GoToFloor.Goal

    def _on_reference(self, message):
        self.received.append(time.monotonic())
        self.references.append(message)

    def clear(self):
        """Forget the references received so far."""
        self.references.clear()
        self.received.clear()

    def spin(self, seconds):
        """Process callbacks for ``seconds`` (s)."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def plan(self, **fields):
        """Call ~/plan_journey with ``fields``; return the response."""
        return self.wait(self.client.call_async(self.request_type(**fields)))

    def wait(self, future):
        """Spin until ``future`` is done; return its result."""
        while not future.done():
            self.executor.spin_once(timeout_sec=0.05)
        return future.result()

    def estimate(self, floors):
        """Call ~/estimate for ``floors``; return the response."""
        return self.wait(self.estimate_client.call_async(
            self.estimate_client.srv_type.Request(floors=floors)))

    def wait_ready(self, timeout_s=60.0):
        """Wait for the service and an answered ping, then for the stream."""
        if not self.client.wait_for_service(timeout_sec=timeout_s):
            raise RuntimeError(f'{NAME} did not serve plan_journey within {timeout_s} s')
        self.plan(distance=0.0)  # the server has matched this client once it answers
        end = time.monotonic() + timeout_s
        while len(self.references) < 2:
            if time.monotonic() > end:
                raise RuntimeError(f'{NAME} did not stream within {timeout_s} s')
            self.executor.spin_once(timeout_sec=0.01)

    def destroy(self):
        """Destroy the action client, the node and the executor."""
        self.goals.destroy()
        self.node.destroy_node()
        self.executor.shutdown()


def bench_service_latency(probe):
    """Print the round trip of LATENCY_CALLS plans of LATENCY_SAMPLES samples."""
    period = PAPER_DURATION_S / (LATENCY_SAMPLES - 1)
    latencies = []
    for _ in range(LATENCY_CALLS):
        begin = time.perf_counter()
        response = probe.plan(sample_period=period, **PAPER)
        latencies.append(time.perf_counter() - begin)
        assert response.success and len(response.time) == LATENCY_SAMPLES, response.message
    print(f'plan_journey round trip, {LATENCY_SAMPLES:,} samples, {LATENCY_CALLS} calls: '
          f'median {statistics.median(latencies) * 1e3:.2f} ms, p99 '
          f'{np.percentile(latencies, 99) * 1e3:.2f} ms, max {max(latencies) * 1e3:.2f} ms',
          flush=True)


def bench_stream_during_big_responses(probe):
    """Print the stream's stamp gaps idle and while BIG_CALLS of max_samples are served."""
    samples = CONFIG_VALUES['max_samples']
    probe.clear()
    probe.spin(1.0)
    idle = len(probe.references)
    period = PAPER_DURATION_S / (samples - 1)
    for _ in range(BIG_CALLS):
        response = probe.plan(sample_period=period, **PAPER)
        assert response.success and len(response.time) == samples, response.message
        probe.spin(0.05)
    stamps = stamps_s(probe.references)
    print(f'stream stamp gaps idle: {spread(np.diff(stamps[:idle]))}')
    print(f'stream stamp gaps during {BIG_CALLS} responses of {samples} samples: '
          f'{spread(np.diff(stamps[idle:]))}', flush=True)


def bench_stream_rate(probe):
    """Print the stream's rate and gap spread over the paper's journey, started here."""
    probe.clear()
    started = probe.plan(start=True, **PAPER)
    assert started.success, started.message
    end = time.monotonic() + 60.0

    def past_end():
        last = probe.references[-1] if probe.references else None
        return last is not None and last.journey_id == started.journey_id and (
            last.time_from_start.sec + last.time_from_start.nanosec * 1e-9
            > started.journey_time + 0.3)
    while not past_end():
        if time.monotonic() > end:
            raise RuntimeError('the journey did not end within 60 s')
        probe.executor.spin_once(timeout_sec=0.01)
    indices = [i for i, m in enumerate(probe.references) if m.journey_id == started.journey_id]
    received = np.array(probe.received)[indices]
    stamps = stamps_s([probe.references[i] for i in indices])
    span = stamps[-1] - stamps[0]
    print(f'stream at {CONFIG_VALUES["publish_rate"]} Hz over {span:.2f} s: '
          f'{(len(stamps) - 1) / span:.2f} messages/s')
    print(f'gaps on receipt: {spread(np.diff(received))}')
    gaps = np.diff(stamps)
    worst = int(np.argmax(gaps))
    print(f'gaps of header stamps: {spread(gaps)}; {int((gaps > 0.02).sum())} of {len(gaps)} '
          f'over 20 ms, the longest at t = {stamps[worst] - stamps[0]:.2f} s', flush=True)


def percentiles(values_s):
    """Return 'median / p99 / max' of ``values_s`` (s) in ms."""
    ms = np.asarray(values_s) * 1e3
    return f'median {np.median(ms):.2f} / p99 {np.percentile(ms, 99):.2f} / max {ms.max():.2f} ms'


def bench_estimate(probe):
    """Print the round trip of ~/estimate over every floor, the car at rest and travelling."""
    names, heights = building()
    at_rest = []
    for _ in range(ESTIMATE_CALLS):
        begin = time.perf_counter()
        response = probe.estimate(names)
        at_rest.append(time.perf_counter() - begin)
        assert response.success and len(response.arrival_time) == FLOORS, response.message
    goal = probe.wait(probe.goals.send_goal_async(probe.goal_type(floor=names[-1])))
    assert goal.accepted
    probe.spin(2.0)  # under way
    moving = []
    for _ in range(ESTIMATE_CALLS):
        begin = time.perf_counter()
        response = probe.estimate(names)
        moving.append(time.perf_counter() - begin)
        assert response.success and not any(response.error), response.error
    travelled = probe.references[-1].position
    assert heights[0] < travelled < heights[-1], travelled  # planned from a moving car
    print(f'~/estimate of {FLOORS} floors, {ESTIMATE_CALLS} calls each: at rest '
          f'{percentiles(at_rest)}; travelling {percentiles(moving)}', flush=True)
    probe.wait(goal.cancel_goal_async())


def bench_goals(probe):
    """Print send -> acceptance and send -> the new motion's first set-point of GOALS goals."""
    names, _ = building()
    targets = [names[-1 - 8 * (i % 2)] for i in range(GOALS)]  # a preemption each time
    probe.spin(0.5)
    accepted, first_point = [], []
    for floor in targets:
        journey, sent = probe.references[-1].journey_id, len(probe.references)
        begin = time.monotonic()
        goal = probe.wait(probe.goals.send_goal_async(probe.goal_type(floor=floor)))
        accepted.append(time.monotonic() - begin)
        assert goal.accepted

        def first_of_the_new_motion():
            return next((i for i in range(sent, len(probe.references))
                         if probe.references[i].journey_id != journey), None)
        while first_of_the_new_motion() is None:
            probe.executor.spin_once(timeout_sec=0.001)
        first_point.append(probe.received[first_of_the_new_motion()] - begin)
        probe.spin(0.3)  # moving on to the goal: the next one plans from a moving state
    print(f'~/go_to_floor, {GOALS} goals while travelling: send -> accepted '
          f'{percentiles(accepted)}; send -> first set-point of the new motion '
          f'{percentiles(first_point)} (the stream ticks every '
          f'{1e3 / CONFIG_VALUES["publish_rate"]:.0f} ms)', flush=True)
    probe.wait(goal.cancel_goal_async())


def bench_in_process():
    """Print Car.go_to_floor (a goal's planning) and Car.estimates, from moving states."""
    from lift_kinematics import LiftLimits
    from lift_kinematics.car.rules import Car
    from lift_kinematics.plan.floors import Floors
    names, heights = building()
    ratings = LiftLimits(CONFIG_VALUES['max_velocity'], CONFIG_VALUES['max_acceleration'],
                         CONFIG_VALUES['max_jerk'])
    car = Car(Floors(names, heights), ratings, heights[0])
    now_ns = 0
    car.go_to_floor('first', names[-1], now_ns)
    plans, estimates = [], []
    for i in range(GOALS):
        now_ns += 300_000_000  # 0.3 s on, the car travelling
        begin = time.perf_counter()
        assert car.go_to_floor(i, names[-1 - 8 * (i % 2)], now_ns) is None
        plans.append(time.perf_counter() - begin)
        begin = time.perf_counter()
        car.estimates(names, now_ns)
        estimates.append(time.perf_counter() - begin)
    print(f'in process, {GOALS} goals while travelling: Car.go_to_floor {percentiles(plans)}; '
          f'Car.estimates of all {FLOORS} floors {percentiles(estimates)}', flush=True)


def start_node(name, extra_parameters=None):
    """Start a node called ``name`` on the config (and ``extra_parameters``); return it."""
    arguments = [str(NODE_EXECUTABLE), '--ros-args', '--params-file', str(CONFIG)]
    if extra_parameters is not None:
        arguments += ['--params-file', str(extra_parameters)]
    return subprocess.Popen(arguments + ['-r', f'__node:={name}'],
                            env=dict(os.environ, PYTHONUNBUFFERED='1'), cwd=REPO)


def stop_node(process):
    """Stop a node started by :func:`start_node`."""
    process.send_signal(signal.SIGINT)
    process.wait(timeout=30)


def with_node(name, parts, extra_parameters=None):
    """Start node ``name``, print its start-up, run ``parts`` (functions of a Probe), stop it."""
    import rclpy
    started = time.monotonic()
    process = start_node(name, extra_parameters)
    rclpy.init()
    probe = Probe(name)
    try:
        probe.wait_ready()
        print(f'{name}: started and answering ~/plan_journey after '
              f'{time.monotonic() - started:.2f} s', flush=True)
        for part in parts:
            part(probe)
    finally:
        probe.destroy()
        rclpy.try_shutdown()
        stop_node(process)


def run(domain, parts=PARTS):
    """Run the benchmarks of ``parts`` on the nodes they need."""
    os.environ.update(ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(domain))
    import rclpy  # noqa: F401 (it re-executes the interpreter once: before any output)
    print(f'{NAME} (domain {domain}, loopback only)', flush=True)
    first = {'service': bench_service_latency, 'stream': bench_stream_during_big_responses,
             'rate': bench_stream_rate}
    if any(part in parts for part in first):
        with_node(NAME, [function for part, function in first.items() if part in parts])
    tall = {'estimate': bench_estimate, 'goals': bench_goals}
    if any(part in parts for part in tall):
        names, heights = building()
        with tempfile.TemporaryDirectory() as folder:
            parameters = Path(folder) / 'building.yaml'
            parameters.write_text(yaml.safe_dump({'/**': {'ros__parameters': {
                'floor_names': names, 'floor_heights': heights, 'initial_floor': names[0]}}}))
            with_node(f'{NAME}_{FLOORS}',
                      [function for part, function in tall.items() if part in parts],
                      parameters)
    if 'in_process' in parts:
        bench_in_process()


def main():
    """Parse the arguments and run."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--domain', type=int,
                        default=int(os.environ.get('LIFT_TEST_DOMAIN_ID', '86')))
    parser.add_argument('--parts', nargs='+', choices=PARTS, default=PARTS)
    arguments = parser.parse_args()
    run(arguments.domain, arguments.parts)


if __name__ == '__main__':
    main()
