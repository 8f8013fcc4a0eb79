"""Reliability under faults: signals mid-journey, vanishing and slow clients, CPU starvation.

Each test has a node process of its own (conftest.py starts them and, at the end of the
module, stops the survivors with SIGINT: exit 0, no traceback). The misbehaving peers are
``test/support/load_clients.py`` processes (``abandon``: sends requests for 100,000-sample
answers and is SIGKILLed before it takes any; ``slow-subscriber``: sleeps in every callback with a
history of 1) and busy loops. Every reference message received is checked against the
closed form of its journey (``reference_problems``: 1e-12, the announced limits). Figures
are printed as ``[measure]`` lines; only the signal exit has a time bound (5 s, the time
``ros2 launch`` waits after SIGTERM before it escalates).
"""

import os
import signal
import subprocess
import sys
import time

from lift_kinematics.plan.journey import LiftLimits, plan_journey
from lift_kinematics_interfaces.msg import Journey as JourneyMsg
from lift_kinematics_interfaces.msg import LiftReference
from lift_kinematics_interfaces.srv import PlanJourney
import numpy as np
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from support.constants import CONFIG_VALUES as CONFIG
from support import load_clients
from support.nodes import report, spread


STREAM_QOS = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
JOURNEY_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
LIMITS = load_clients.LOAD_LIMITS  # the paper's v, a, j
PAPER_DISTANCE = 8.0  # m: all seven phases, 6.2 s
SIGNAL_EXIT_DEADLINE_S = 5.0
BIG_SAMPLES = 100_000
BUSY_PROCESSES = 4  # two per core
BUSY_LOOP = 'import sys, time\nend = time.monotonic() + float(sys.argv[1])\n' \
            'while time.monotonic() < end:\n    pass\n'
WATCH_S = 3.0  # how long the stream is watched after a fault
OWN_CLIENT_WAIT_S = 10.0  # s: how long this process's client waits for its first answer
# The starved node runs at nice 19 beside the busy loops at 10: about 1/16 of a core's time
# when two loops compete for its core (CFS weights 15 against 2 x 110), less than its stream
# needs at 100 Hz; at equal priority the scheduler would share the CPU out fairly and the
# node, which needs little, would hardly notice. The loops at 10, not 0, leave the tests
# that run beside this one (the other pytest-xdist worker, at 0) most of a core each.
NODE_NICE = 19
BUSY_NICE = 10


class Lift:
    """One node process and the test process's client of its ~/plan_journey."""

    def __init__(self, ros_probe, process):
        """Create the client once the service is discovered."""
        self.probe, self.process = ros_probe, process
        self.client = ros_probe.plan_client(process.topic('plan_journey'))

    def plan(self, **fields):
        """Send a PlanJourney request with ``fields``; return the response."""
        return self.probe.call(self.client, PlanJourney.Request(**fields))

    def watch(self):
        """Subscribe to ~/reference and ~/journey; return the two inboxes once it streams."""
        references = self.probe.subscribe(LiftReference, self.process.topic('reference'),
                                          STREAM_QOS)
        journeys = self.probe.subscribe(JourneyMsg, self.process.topic('journey'), JOURNEY_QOS)
        self.probe.wait_for_publisher(references, 5)
        return references, journeys

    def assert_answers_right(self, distance=PAPER_DISTANCE, samples=1000, wait_s=None):
        """Assert a plan of ``samples`` samples is exactly the library's; return the latency.

        With ``wait_s`` (s), return None instead of failing when no answer comes within it
        (the call is dropped).
        """
        journey = plan_journey(distance, LiftLimits(**LIMITS))
        period = load_clients.period_for(journey, samples)
        request = PlanJourney.Request(distance=distance, sample_period=period, **LIMITS)
        begin = time.perf_counter()
        if wait_s is None:
            response = self.probe.call(self.client, request)
        else:
            asked = self.client.call_async(request)
            if not self.probe.spin_until(asked.done, wait_s):
                self.client.remove_pending_request(asked)
                return None
            response = asked.result()
        latency = time.perf_counter() - begin
        assert load_clients.answer_problem(response, journey, journey.sample_uniform(period)) == ''
        return latency


def lower_priority(pid, nice):
    """Set every thread of process ``pid`` to ``nice`` (Linux: niceness is per thread)."""
    for thread in os.listdir(f'/proc/{pid}/task'):
        os.setpriority(os.PRIO_PROCESS, int(thread), nice)


def elapsed_t(references):
    """Return the time_from_start (s) of the newest reference message."""
    return load_clients.stamp_ns(references.messages[-1].time_from_start) * 1e-9


def stream_since(references, first):
    """Return stream_figures of the reference messages from index ``first`` on."""
    stamps = [load_clients.stamp_ns(m.header.stamp) for m in references.messages[first:]]
    return load_clients.stream_figures(stamps, references.received[first:])


def assert_journey_streamed_right(references, journeys, journey_id, distance):
    """Assert journey ``journey_id`` streamed as its closed form and ended at rest at d."""
    moving = [m for m in references.messages if m.journey_id == journey_id]
    assert moving, f'no reference message of journey {journey_id}'
    assert load_clients.reference_problems(moving, journeys.messages) == []
    announced = next(m for m in journeys.messages if m.journey_id == journey_id)
    last = moving[-1]
    assert load_clients.stamp_ns(last.time_from_start) * 1e-9 > announced.journey_time
    assert (last.jerk, last.acceleration, last.velocity) == (0.0, 0.0, 0.0)
    assert last.position == announced.start_position + distance


# ---------------------------------------------------------------- signals
@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_signal_mid_journey_exits_promptly_then_restart_serves(ros_probe, start_lift_node,
                                                               sig, capsys):
    """SIGINT/SIGTERM mid-journey: exit 0 within 5 s, no traceback; restarted, it serves."""
    name, namespace = f'lift_{sig.name.lower()}', '/rel_faults_signal'
    lift = Lift(ros_probe, start_lift_node(name, namespace=namespace, floors=False))
    references, journeys = lift.watch()
    started = lift.plan(distance=PAPER_DISTANCE, start=True, **LIMITS)
    assert started.success, started.message
    assert ros_probe.spin_until(lambda: references.messages[-1].journey_id == started.journey_id
                                and elapsed_t(references) > 1.0)
    ros_probe.wait_for_publisher(journeys, 1)
    assert elapsed_t(references) < started.journey_time  # mid-journey

    begin = time.monotonic()
    lift.process.send_signal(sig)
    result = lift.process.wait_exit(timeout=SIGNAL_EXIT_DEADLINE_S)
    exit_s = time.monotonic() - begin
    for inbox in (references, journeys):
        inbox.close()
    report(capsys, f'{sig.name} at t = {elapsed_t(references):.2f} s into journey '
                   f'{started.journey_id}: exit {result.returncode} after {exit_s:.3f} s')
    result.assert_clean(lift.process.fqn)
    assert 'context is invalid' not in result.stderr, result.stderr
    assert load_clients.reference_problems(references.messages, journeys.messages) == []

    again = Lift(ros_probe, start_lift_node(name, namespace=namespace, floors=False))
    again.assert_answers_right()
    references, journeys = again.watch()
    restarted = again.plan(distance=-0.4, start=True, **LIMITS)
    assert restarted.success and restarted.journey_id == 1, restarted.message
    ros_probe.wait_for_publisher(journeys, 1)
    assert ros_probe.spin_until(lambda: elapsed_t(references) > restarted.journey_time + 0.2)
    for inbox in (references, journeys):
        inbox.close()
    assert_journey_streamed_right(references, journeys, restarted.journey_id, -0.4)


# ---------------------------------------------------------------- misbehaving peers
def test_client_killed_mid_call_stalls_neither_stream_nor_service(ros_probe, start_lift_node,
                                                                  capsys):
    """A client SIGKILLed mid-call stalls neither the stream nor the service.

    The client asks for 5 answers of 100,000 samples (the first starts a journey) and is
    killed before it takes any. The stream keeps its rate and follows that journey, and a new
    client process's 20 calls are answered exactly.

    This process's own client, made before the kill, is measured and reported on, not
    asserted: with rmw_fastrtps 8.4.3 (Fast DDS 2.14; UDP alone too), in about 1 run in 20
    (1 in 5 for a client made within the killed client's lease, 20 s) the 100,000-sample
    answer to it never arrives, and nothing after it (reliable, in order), while the node
    answers each request in milliseconds (measured with the node logging every answer: 4
    later calls of that client unanswered in 45 s; a new client process served). docs/node.md
    says what a client should do about it.
    """
    lift = Lift(ros_probe, start_lift_node('lift_kinematics', namespace='/rel_faults_client',
                                           floors=False))
    references, journeys = lift.watch()
    abandoning = load_clients.spawn('abandon', lift.process.fqn, samples=BIG_SAMPLES,
                                    requests=5, distance=PAPER_DISTANCE, timeout=60)
    try:
        assert load_clients.wait_for_line(abandoning, 'sent', ros_probe.spin_for, 60.0), \
            load_clients.stderr_of(abandoning)
        ros_probe.wait_for_publisher(journeys, 1)  # the node took its first request
        abandoning.send_signal(signal.SIGKILL)
        assert abandoning.wait(timeout=30) == -signal.SIGKILL
    finally:
        load_clients.stop(abandoning)
    killed_at = len(references)

    latencies = own_client_calls(lift)
    (summary,), _ = load_clients.run_clients(lift.process.fqn, ros_probe.spin_for, 1, 20,
                                             timeout=120.0)
    assert ros_probe.spin_until(
        lambda: elapsed_t(references) > journeys.messages[0].journey_time + 0.2, 60.0)
    for inbox in (references, journeys):
        inbox.close()

    stream = stream_since(references, killed_at)
    report(capsys, f'after a client was SIGKILLed mid-call ({BIG_SAMPLES} samples x 5): '
                   f'stream {stream["text"]}')
    report(capsys, 'next calls from this process\'s client: ' + (
        f'first ({BIG_SAMPLES} samples) {latencies[0] * 1e3:.1f} ms, then '
        f'{len(latencies) - 1} of 1000 samples: {spread(latencies[1:])}' if latencies else
        f'no answer in {OWN_CLIENT_WAIT_S} s (lost in the middleware: see the docstring)'))
    report(capsys, f'a new client process: {summary["answered"]} of 20 answered, '
                   f'{len(summary["failures"])} wrong')
    assert summary['failures'] == [] and summary['answered'] == 20
    assert stream['rate'] > 0.5 * CONFIG['publish_rate'], stream['text']
    assert stream['worst_gap'] < 1.0, stream['text']
    assert_journey_streamed_right(references, journeys, journeys.messages[0].journey_id,
                                  PAPER_DISTANCE)


def own_client_calls(lift):
    """Call from this process's client: a big answer, then small ones for WATCH_S.

    Return the latencies (s), each answer checked exactly, or [] if the big answer did not
    come within OWN_CLIENT_WAIT_S (the middleware's loss, see the test's docstring).
    """
    first = lift.assert_answers_right(samples=BIG_SAMPLES, wait_s=OWN_CLIENT_WAIT_S)
    if first is None:
        return []
    latencies = [first]
    deadline = time.monotonic() + WATCH_S
    while time.monotonic() < deadline:
        latencies.append(lift.assert_answers_right())
        lift.probe.spin_for(0.05)
    return latencies


def test_slow_subscriber_stalls_neither_stream_nor_service(ros_probe, start_lift_node, capsys):
    """A slow subscriber stalls neither the stream nor the service.

    It sleeps 0.5 s per ~/reference message with a history of 1, so its queue is always
    full. The stream keeps its rate for everyone else and calls are answered exactly.
    """
    lift = Lift(ros_probe, start_lift_node('lift_kinematics', namespace='/rel_faults_slow',
                                           floors=False))
    slow = load_clients.spawn('slow-subscriber', lift.process.fqn, sleep=0.5, timeout=120)
    try:
        assert load_clients.wait_for_line(slow, 'receiving', ros_probe.spin_for, 60.0), \
            load_clients.stderr_of(slow)
        references, journeys = lift.watch()
        started = lift.plan(distance=PAPER_DISTANCE, start=True, **LIMITS)
        assert started.success, started.message
        first = len(references)
        latencies = []
        while elapsed_t(references) < started.journey_time + 0.2:
            latencies.append(lift.assert_answers_right())
            ros_probe.spin_for(0.05)
        assert slow.poll() is None, 'the slow subscriber died'
    finally:
        load_clients.stop(slow)
    ros_probe.wait_for_publisher(journeys, 1)
    for inbox in (references, journeys):
        inbox.close()

    stream = stream_since(references, first)
    report(capsys, f'with a subscriber sleeping 0.5 s per message (depth 1): stream '
                   f'{stream["text"]}; {len(latencies)} calls meanwhile: {spread(latencies)}')
    assert stream['rate'] > 0.5 * CONFIG['publish_rate'], stream['text']
    assert stream['worst_gap'] < 1.0, stream['text']
    assert_journey_streamed_right(references, journeys, started.journey_id, PAPER_DISTANCE)


# ---------------------------------------------------------------- CPU starvation
def test_stream_exact_when_starved_of_cpu(ros_probe, start_lift_node, capsys):
    """Starved of CPU, the stream stays on the closed form and within the limits.

    Four busy loops on two cores at nice 10, the node at nice 19, while the paper's journey
    streams: every message received is the closed form at its time_from_start (1e-12),
    within the announced limits, and the journey ends at rest at 8 m. The gap spread is
    printed, idle and starved.
    """
    lift = Lift(ros_probe, start_lift_node('lift_kinematics', namespace='/rel_faults_cpu',
                                           floors=False))
    references, journeys = lift.watch()
    ros_probe.spin_for(1.0)
    idle = stream_since(references, 0)
    busy = [subprocess.Popen([sys.executable, '-c', BUSY_LOOP, '60'], stdin=subprocess.DEVNULL,
                             preexec_fn=lambda: os.nice(BUSY_NICE))
            for _ in range(BUSY_PROCESSES)]
    lower_priority(lift.process.process.pid, NODE_NICE)
    try:
        ros_probe.spin_for(0.5)
        loaded_from = len(references)
        started = lift.plan(distance=PAPER_DISTANCE, start=True, **LIMITS)
        assert started.success, started.message
        ros_probe.wait_for_publisher(journeys, 1)
        assert ros_probe.spin_until(lambda: elapsed_t(references) > started.journey_time + 0.5,
                                    120.0)
        assert all(process.poll() is None for process in busy), 'a busy loop ended early'
    finally:
        for process in busy:
            os.kill(process.pid, signal.SIGKILL)
            process.wait()
    for inbox in (references, journeys):
        inbox.close()

    loaded = stream_since(references, loaded_from)
    stamps = np.array([load_clients.stamp_ns(m.header.stamp)
                       for m in references.messages[loaded_from:]]) * 1e-9
    report(capsys, f'stream idle: {idle["text"]}')
    report(capsys, f'stream with {BUSY_PROCESSES} busy loops at nice {BUSY_NICE} on '
                   f'{os.cpu_count()} cores, node at nice {NODE_NICE}: '
                   f'{loaded["text"]}; stamp gaps {spread(np.diff(stamps))}; receipt gaps '
                   f'{spread(np.diff(references.received[loaded_from:]))}')
    assert np.all(np.diff(stamps) > 0.0)
    assert_journey_streamed_right(references, journeys, started.journey_id, PAPER_DISTANCE)
