"""Test helpers: client processes that load or abuse lift_kinematics_node, and their checks.

Every mode is a separate process (``python -m support.load_clients MODE ...`` from test/)
with its own rclpy context (one DDS participant each), so the node sees real concurrent
clients. Set
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and the node's ``ROS_DOMAIN_ID`` first. Modes:

``client``
    calls ``~/plan_journey`` ``--calls`` times, one journey of ``--samples`` samples each
    (distances vary per call, both signs, conditions A, B and C), ``--concurrent`` calls in
    flight at once (default 1), checks every answer against the library exactly and writes a
    JSON summary (latencies in s, lost calls, failures) to ``--result``. It prints ``ready``
    once the service is discovered and, with ``--wait-go``, starts calling only after a line
    on stdin, so a group of clients calls at once. ``--announce-first-send`` prints ``sent``
    after its first request, for a parent that stops it there (a client descheduled before
    its answer arrives).
``abandon``
    sends ``--requests`` requests of ``--samples`` samples each (the first with
    ``start: true``), prints ``sent`` and then never spins, so it takes no reply; the caller
    kills it with SIGKILL while the node is still answering.
``slow-subscriber``
    subscribes to ``~/reference`` with history depth 1 and sleeps ``--sleep`` s in every
    callback, so its queue is always full; prints ``receiving`` after the first message.

The reliability tests (``test/e2e/test_reliability_*.py``) use this module
for :class:`ClientGroup`, :func:`spawn`, :func:`reference_problems`, :func:`stream_figures`
and :func:`memory_kib`; the benchmark ``bench/load_test.py`` runs its :class:`ClientGroup`.
It imports no rclpy at its top level.
"""

import argparse
import json
import math
import os
from pathlib import Path
import select
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from support.constants import NS

# The limits every load request names explicitly (the paper's worked example), so an answer
# can be checked without knowing the node's parameters.
LOAD_LIMITS = {'max_velocity': 2.5, 'max_acceleration': 1.0, 'max_jerk': 2.0}
# The folder that holds the support package: a child runs this module from it (python -m).
TEST_DIR = Path(__file__).resolve().parents[1]
# Wall seconds a client may take to end after writing its summary (it destroys its node and
# shuts its context down); then it is killed (ClientGroup.wait_done).
TEARDOWN_S = 10.0
# rmw_fastrtps sends every response of a service to the response reader of every client of
# it; each client's listener keeps its own and drops the rest (custom_client_info.hpp). With
# the default service QoS (keep last 10) a client's own response can be pushed out of its
# reader by other clients' responses before it is taken: seen here, 4 of 1,600 calls lost in
# each of three rounds of 8 concurrent clients, none with keep-all. The load clients keep
# all; ``--client-qos default`` shows the loss.
CLIENT_QOS = ('keep-all', 'default')


# ---------------------------------------------------------------- requests and answers
# The shortest load journey (m): the draws are 0.5 to 20.45 m, both signs.
SHORTEST_LOAD_M = 0.5


def load_distance(seed, index, room=(-math.inf, math.inf)):
    """Return the distance (m) of call ``index`` of client ``seed``: 0.5..20.45 m, both signs.

    :param room: (down, up), m: how far the car can travel from where it stands (down <= 0 <=
        up; the shaft's ends less its position). A draw beyond it is folded back into it, so
        that every journey fits the shaft; a direction with less room than the shortest
        journey is not drawn.
    """
    step = (seed * 7919 + index * 104729) % 400
    distance = SHORTEST_LOAD_M + 0.05 * step
    down, up = -room[0], room[1]
    upward = (seed + index) % 2 == 0 if min(down, up) >= SHORTEST_LOAD_M else up >= down
    span = up if upward else down
    if distance > span:
        distance = SHORTEST_LOAD_M + math.fmod(distance - SHORTEST_LOAD_M,
                                               span - SHORTEST_LOAD_M)
    return distance if upward else -distance


def period_for(journey, samples):
    """Return the sample period (s) that gives ``journey`` exactly ``samples`` samples."""
    period = journey.duration / (samples - 1)
    count = journey.sample_count(period)
    if count != samples:
        raise ValueError(f'{samples} samples not reachable: {count}')
    return period


def planned(distance, samples):
    """Plan a load journey with the library; return (journey, period, samples)."""
    from lift_kinematics import LiftLimits, plan_journey
    journey = plan_journey(distance, LiftLimits(**LOAD_LIMITS))
    period = period_for(journey, samples)
    return journey, period, journey.sample_uniform(period)


def answer_problem(response, journey, expected, fits=True):
    """Return why ``response`` differs from the library's answer, or '' if it is exact.

    :param fits: whether the journey stays in the node's shaft (a refusal of one that does
        not is the right answer)
    """
    if not response.success:
        return '' if not fits else f'refused: {response.message}'
    if not fits:
        return 'planned a journey that leaves the shaft'
    if (response.condition, response.journey_time) != (journey.condition, journey.duration):
        return f'condition/time {response.condition} {response.journey_time!r}'
    if not np.array_equal(response.switch_times, journey.switch_times):
        return 'switch_times differ'
    for field in ('time', 'jerk', 'acceleration', 'velocity', 'position'):
        if not np.array_equal(np.asarray(getattr(response, field)), getattr(expected, field)):
            return f'{field} differs from the library'
    return ''


# ---------------------------------------------------------------- child processes
class RosProcess:
    """One rclpy context with one node and executor (the body of every child mode)."""

    def __init__(self, name):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
        self.context = rclpy.Context()
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(f'{name}_{os.getpid()}', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def plan_client(self, node_fqn, timeout, qos='keep-all'):
        """Return a ~/plan_journey client of ``node_fqn``, or exit 3 if it is not found.

        :param qos: one of :data:`CLIENT_QOS`
        """
        from lift_kinematics_interfaces.srv import PlanJourney
        from rclpy.qos import HistoryPolicy, qos_profile_services_default, QoSProfile
        profile = qos_profile_services_default
        if qos == 'keep-all':
            profile = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=1,
                                 reliability=profile.reliability, durability=profile.durability)
        client = self.node.create_client(PlanJourney, f'{node_fqn}/plan_journey',
                                         qos_profile=profile)
        if not client.wait_for_service(timeout_sec=timeout):
            print(f'no service {node_fqn}/plan_journey within {timeout} s', file=sys.stderr)
            sys.exit(3)
        return client

    def car_room(self, node_fqn, timeout):
        """Return (position, floors) of ``node_fqn``'s car: where it stands, its floor table.

        The position (m) from its ``~/car_state``; the floors from its ``floor_names`` and
        ``floor_heights`` parameters (none: an unbounded shaft). Exits 3 if
        either is not had within ``timeout`` s.
        """
        from lift_kinematics.plan.floors import Floors
        from lift_kinematics_interfaces.msg import CarState
        from rcl_interfaces.srv import GetParameters
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        states = []
        self.node.create_subscription(CarState, f'{node_fqn}/car_state', states.append,
                                      QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))
        client = self.node.create_client(GetParameters, f'{node_fqn}/get_parameters')
        deadline = time.monotonic() + timeout
        future = None
        while time.monotonic() < deadline and not (states and future and future.done()):
            if future is None and client.service_is_ready():
                future = client.call_async(GetParameters.Request(
                    names=['floor_names', 'floor_heights']))
            self.executor.spin_once(timeout_sec=0.05)
        if not (states and future and future.done()):
            print(f'no ~/car_state or parameters of {node_fqn} within {timeout} s',
                  file=sys.stderr)
            sys.exit(3)
        values = future.result().values  # none: floors of [], an unset parameter in rclpy
        names, heights = values or (None, None)
        return states[-1].position, Floors(list(names.string_array_value) if names else [],
                                           list(heights.double_array_value) if heights else [])

    def close(self):
        """Destroy the node and executor, then shut the context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


def _announce(word):
    """Tell the parent process how far this child got (one line on stdout)."""
    print(word, flush=True)


def client_main(args):
    """Mode ``client``: timed, checked calls; the summary goes to ``args.result`` as JSON.

    Keeps ``args.concurrent`` calls in flight (1: one after another). With
    ``args.announce_first_send`` it prints ``sent`` 0.2 s after sending its first request
    (time for DDS to put it on the wire), for a parent that stops it there (SIGSTOP).
    """
    from lift_kinematics_interfaces.srv import PlanJourney
    os.nice(args.nice)
    ros = RosProcess('load_client')
    client = ros.plan_client(args.node, args.timeout, args.client_qos)
    position, floors = ros.car_room(args.node, args.timeout)
    low, high = floors.bounds
    distances = [load_distance(args.seed, i, (low - position, high - position))
                 for i in range(args.calls)]
    cases = [(d,) + planned(d, args.samples) for d in distances]  # before the clock starts
    _announce('ready')
    if args.wait_go:
        sys.stdin.readline()
    latencies, failures, lost = [], [], 0
    pending = {}  # future -> (index, send time)
    sent = 0
    while sent < len(cases) or pending:
        while sent < len(cases) and len(pending) < args.concurrent:
            distance, _, period, _ = cases[sent]
            future = client.call_async(PlanJourney.Request(
                distance=distance, sample_period=period, **LOAD_LIMITS))
            pending[future] = (sent, time.perf_counter())
            sent += 1
            if sent == 1 and args.announce_first_send:
                time.sleep(0.2)
                _announce('sent')
        ros.executor.spin_once(timeout_sec=0.05)
        now = time.perf_counter()
        for future, (index, begin) in list(pending.items()):
            distance, journey, _, expected = cases[index]
            if future.done():
                del pending[future]
                latencies.append(now - begin)
                problem = answer_problem(future.result(), journey, expected,
                                         floors.inside(position + distance))
                if problem:
                    failures.append(f'call {index} ({distance!r} m): {problem}')
            elif now - begin > args.timeout:
                del pending[future]
                client.remove_pending_request(future)
                lost += 1
                failures.append(f'call {index} ({distance!r} m): no answer in {args.timeout} s')
    partial = Path(f'{args.result}.partial')  # renamed: the parent never reads half a file
    partial.write_text(json.dumps({
        'pid': os.getpid(), 'calls': args.calls, 'answered': len(latencies), 'lost': lost,
        'latencies': latencies, 'failures': failures}))
    partial.replace(args.result)
    ros.close()


def abandon_main(args):
    """Mode ``abandon``: send big requests, then never spin (the caller SIGKILLs us)."""
    from lift_kinematics_interfaces.srv import PlanJourney
    ros = RosProcess('abandoning_client')
    client = ros.plan_client(args.node, args.timeout)
    _, period, _ = planned(args.distance, args.samples)
    for index in range(args.requests):
        client.call_async(PlanJourney.Request(
            distance=args.distance, sample_period=period, start=index == 0, **LOAD_LIMITS))
    _announce('sent')
    time.sleep(args.timeout)  # no spin: no reply is ever taken
    ros.close()


def slow_subscriber_main(args):
    """Mode ``slow-subscriber``: a ~/reference subscription whose callback sleeps."""
    from lift_kinematics_interfaces.msg import LiftReference
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    ros = RosProcess('slow_subscriber')
    received = []

    def on_reference(message):
        if not received:
            _announce('receiving')
        received.append(message)
        time.sleep(args.sleep)

    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE)
    ros.node.create_subscription(LiftReference, f'{args.node}/reference', on_reference, qos)
    deadline = time.monotonic() + args.timeout
    while time.monotonic() < deadline:
        ros.executor.spin_once(timeout_sec=0.1)
    ros.close()


# ---------------------------------------------------------------- the parent's side
def _child_args(mode, node_fqn, **options):
    """Return the argv that runs this script in ``mode`` against ``node_fqn``."""
    argv = [sys.executable, '-m', 'support.load_clients', mode, '--node', node_fqn]
    for key, value in options.items():
        if value is True:
            argv.append(f'--{key.replace("_", "-")}')
        elif value is not False:
            argv += [f'--{key.replace("_", "-")}', str(value)]
    return argv


def spawn(mode, node_fqn, **options):
    """Start this script in ``mode``; return the Popen (stdin, stdout: text pipes).

    Its stderr goes to a temporary file (a pipe nobody reads could fill and block the
    child); :func:`stderr_of` returns it.
    """
    log = tempfile.TemporaryFile(mode='w+')
    path = os.pathsep.join(p for p in (str(TEST_DIR), os.environ.get('PYTHONPATH')) if p)
    process = subprocess.Popen(_child_args(mode, node_fqn, **options), stdin=subprocess.PIPE,
                               env=dict(os.environ, PYTHONPATH=path),
                               stdout=subprocess.PIPE, stderr=log, text=True, bufsize=1)
    process.stderr_log = log
    return process


def stderr_of(process):
    """Return what a process started by :func:`spawn` wrote on stderr so far."""
    process.stderr_log.seek(0)
    return process.stderr_log.read()


def stop(process):
    """Kill a process started by :func:`spawn` if it still runs; close its pipes and log."""
    if process.poll() is None:
        process.kill()
    process.wait()
    for stream in (process.stdin, process.stdout, process.stderr_log):
        stream.close()


def wait_for_line(process, word, spin, timeout):
    """Wait until ``process`` prints ``word``, calling ``spin(s)`` meanwhile; False on timeout.

    :param spin: called with a number of seconds to pass (the caller's executor spins there)
    """
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        readable, _, _ = select.select([process.stdout], [], [], 0)
        if readable:
            line = process.stdout.readline()
            if line.strip() == word:
                return True
            if not line:  # end of file: the process ended
                return False
        elif process.poll() is not None:
            return False
        spin(0.02)
    return False


class ClientGroup:
    """``count`` ``client`` processes started together and released at once by :meth:`go`."""

    def __init__(self, node_fqn, count, calls, samples=1000, timeout=120.0,
                 client_qos='keep-all', nice=0, round_timeout=600.0, **options):
        """Start the processes (each plans its journeys, finds the service, then waits).

        :param timeout: longest wait (s) for discovery and for one call
        :param nice: CPU priority decrement of the clients (0-19)
        :param round_timeout: longest wait (s) for all calls of all clients
        :param options: further options of mode ``client`` (``concurrent=50``, ...)
        """
        self._folder = tempfile.TemporaryDirectory(prefix='lift_load_')
        self.timeout, self.round_timeout = timeout, round_timeout
        self.results = [Path(self._folder.name) / f'client_{i}.json' for i in range(count)]
        self.processes = [
            spawn('client', node_fqn, calls=calls, samples=samples, seed=i, timeout=timeout,
                  result=path, wait_go=True, client_qos=client_qos, nice=nice, **options)
            for i, path in enumerate(self.results)]

    def wait_ready(self, spin):
        """Wait until every client found the service; raise RuntimeError if one did not."""
        for process in self.processes:
            if not wait_for_line(process, 'ready', spin, self.timeout):
                raise RuntimeError(f'load client {process.pid} not ready:\n{stderr_of(process)}')

    def go(self):
        """Release every client at once."""
        for process in self.processes:
            process.stdin.write('go\n')
            process.stdin.flush()

    def wait_done(self, spin):
        """Wait for every client to end; return their summaries (dicts, see ``client``).

        A client still running TEARDOWN_S after it wrote its summary is killed, and its
        summary says so (``hung_in_teardown``): seen once in 8 clients x 100 calls, a client
        busy in Fast DDS's DomainParticipant::set_listener, called from rclpy's
        Node.destroy_node, for minutes (the middleware's defect; its calls were all answered).
        """
        deadline = time.monotonic() + self.round_timeout
        summarised = {}  # process -> when its summary was first seen (monotonic s)
        hung = set()
        while True:
            now = time.monotonic()
            running = [p for p in self.processes if p.poll() is None]
            for process, path in zip(self.processes, self.results):
                if process in running and path.exists():
                    summarised.setdefault(process, now)
                    if now - summarised[process] > TEARDOWN_S:
                        process.kill()
                        process.wait()
                        hung.add(process)
            if not running:
                break
            if now > deadline:
                raise RuntimeError(f'load clients still running after {self.round_timeout} s')
            spin(0.05)
        summaries = []
        for process, path in zip(self.processes, self.results):
            if process not in hung and (process.returncode != 0 or not path.exists()):
                raise RuntimeError(f'load client {process.pid} exited with '
                                   f'{process.returncode}:\n{stderr_of(process)}')
            summaries.append({**json.loads(path.read_text()),
                              'hung_in_teardown': process in hung})
        return summaries

    def close(self):
        """Kill what still runs and remove the result files."""
        for process in self.processes:
            stop(process)
        self._folder.cleanup()


def run_clients(node_fqn, spin, count, calls, on_go=None, **options):
    """Run ``count`` client processes of ``calls`` calls each, released at once.

    :param spin: called with seconds to pass while waiting (the caller's executor spins)
    :param on_go: called just before the release, if given
    :param options: further arguments of :class:`ClientGroup`
    :return: (the clients' summaries, seconds from the release to the last one's end)
    """
    group = ClientGroup(node_fqn, count, calls, **options)
    try:
        group.wait_ready(spin)
        if on_go is not None:
            on_go()
        begin = time.monotonic()
        group.go()
        summaries = group.wait_done(spin)
        return summaries, time.monotonic() - begin
    finally:
        group.close()


def latency_figures(summaries):
    """Return (all latencies in s, 'median / p99 / max' text) over client summaries.

    The text also counts the clients killed after their summary (``hung_in_teardown``).
    """
    latencies = np.array([t for summary in summaries for t in summary['latencies']])
    hung = sum(summary['hung_in_teardown'] for summary in summaries)
    killed = (f'; {hung} client(s) killed, hung in DDS teardown after the last answer'
              if hung else '')
    if latencies.size == 0:
        return latencies, 'no answer at all' + killed
    text = (f'median {statistics.median(latencies) * 1e3:.2f} ms, p99 '
            f'{np.percentile(latencies, 99) * 1e3:.2f} ms, max {latencies.max() * 1e3:.2f} ms')
    return latencies, text + killed


def stream_figures(stamps_ns, received_s):
    """Summarise a stream: header stamps (ns, node clock) and receipt times (s, monotonic).

    :return: dict with ``count``, ``span`` (s), ``rate`` (Hz), ``worst_gap``, ``median_gap``
        and ``worst_receipt_gap`` (s), and a one-line ``text``
    """
    stamps = np.asarray(stamps_ns, dtype=np.int64)
    gaps = np.diff(stamps) * 1e-9
    receipt_gaps = np.diff(np.asarray(received_s, dtype=np.float64))
    span = (stamps[-1] - stamps[0]) * 1e-9
    figures = {'count': int(stamps.size), 'span': span, 'rate': (stamps.size - 1) / span,
               'worst_gap': float(gaps.max()), 'median_gap': float(np.median(gaps)),
               'worst_receipt_gap': float(receipt_gaps.max())}
    figures['text'] = (
        f"{figures['count']} messages over {span:.2f} s = {figures['rate']:.1f} Hz; stamp "
        f"gaps median {figures['median_gap'] * 1e3:.1f} ms / worst "
        f"{figures['worst_gap'] * 1e3:.1f} ms; worst gap on receipt "
        f"{figures['worst_receipt_gap'] * 1e3:.1f} ms")
    return figures


def memory_kib(pid):
    """Return {'VmRSS': KiB, 'VmHWM': KiB} of process ``pid`` from /proc (Linux)."""
    values = {}
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        key, _, rest = line.partition(':')
        if key in ('VmRSS', 'VmHWM'):
            values[key] = int(rest.split()[0])
    return values


def stamp_ns(stamp):
    """Return a builtin_interfaces Time or Duration message as integer nanoseconds."""
    return stamp.sec * NS + stamp.nanosec


def reference_problems(references, announcements, atol=1e-12):
    """Check ~/reference messages against the closed form of the journeys they belong to.

    A message of journey 0 must be at rest with ``time_from_start`` 0. A message of journey
    k must be, within ``atol``, the library's sample of the journey announced on ~/journey
    (``announcements``) at exactly its ``time_from_start``; its stamp minus
    ``time_from_start`` must be the announced start; |J| <= j, |A| <= a (1 + 1e-9) and
    |V| <= v (1 + 1e-9) with the announced limits.

    :return: descriptions of the first few bad messages (empty if all are right)
    """
    from lift_kinematics import LiftLimits, plan_journey
    announced = {message.journey_id: message for message in announcements}
    problems = []
    for journey_id in sorted({message.journey_id for message in references}):
        group = [message for message in references if message.journey_id == journey_id]
        got = np.array([[m.jerk, m.acceleration, m.velocity, m.distance, m.position]
                        for m in group]).T
        t_ns = np.array([stamp_ns(m.time_from_start) for m in group], dtype=np.int64)
        if journey_id == 0:
            bad = (t_ns != 0) | np.any(got[:4] != 0.0, axis=0) | (got[4] != got[4, 0])
            want = np.zeros_like(got)
            want[4] = got[4, 0]
        elif journey_id not in announced:
            problems.append(f'journey {journey_id}: {len(group)} messages, never announced')
            continue
        else:
            message = announced[journey_id]
            limits = LiftLimits(message.max_velocity, message.max_acceleration, message.max_jerk)
            state = plan_journey(message.distance, limits).sample(t_ns * 1e-9)
            want = np.array([state.jerk, state.acceleration, state.velocity, state.position,
                             message.start_position + state.position])
            stamps = np.array([stamp_ns(m.header.stamp) for m in group], dtype=np.int64)
            bad = ((np.abs(got - want).max(axis=0) > atol)
                   | (stamps - t_ns != stamp_ns(message.header.stamp))
                   | (np.abs(got[0]) > limits.max_jerk)
                   | (np.abs(got[1]) > limits.max_acceleration * (1.0 + 1e-9))
                   | (np.abs(got[2]) > limits.max_velocity * (1.0 + 1e-9)))
        for index in np.flatnonzero(bad)[:3]:
            problems.append(f'journey {journey_id} at t = {t_ns[index]} ns: J, A, V, D, position '
                            f'{got[:, index].tolist()}, expected {want[:, index].tolist()}')
    return problems


def add_client_options(parser):
    """Add the options of the client processes (QoS, niceness) to an argparse ``parser``."""
    parser.add_argument('--client-qos', choices=CLIENT_QOS, default=CLIENT_QOS[0],
                        help='history of the service clients (default %(default)s; see '
                             'CLIENT_QOS in the source)')
    parser.add_argument('--nice', type=int, default=0,
                        help='lower the CPU priority of the client processes (0-19)')


def parse_arguments(argv):
    """Return the parsed command line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    modes = parser.add_subparsers(dest='mode', required=True)
    for name in ('client', 'abandon', 'slow-subscriber'):
        mode = modes.add_parser(name)
        mode.add_argument('--node', default='/lift_kinematics',
                          help='fully qualified name of the lift_kinematics node')
        mode.add_argument('--timeout', type=float, default=120.0,
                          help='longest wait for discovery, one call or the mode (s)')
        mode.add_argument('--samples', type=int, default=1000, help='samples per response')
    client = modes.choices['client']
    add_client_options(client)
    client.add_argument('--calls', type=int, default=200, help='calls to make')
    client.add_argument('--concurrent', type=int, default=1, help='calls in flight at once')
    client.add_argument('--announce-first-send', action='store_true',
                        help='print "sent" 0.2 s after sending the first request')
    client.add_argument('--seed', type=int, default=0, help='varies the distances')
    client.add_argument('--result', required=True, help='JSON summary file to write')
    client.add_argument('--wait-go', action='store_true',
                        help='after "ready", wait for a line on stdin before calling')
    abandon = modes.choices['abandon']
    abandon.add_argument('--requests', type=int, default=5, help='requests to send')
    abandon.add_argument('--distance', type=float, default=8.0, help='journey distance (m)')
    modes.choices['slow-subscriber'].add_argument(
        '--sleep', type=float, default=0.5, help='time each callback sleeps (s)')
    return parser.parse_args(argv)


def main(argv=None):
    """Run one mode (see the module docstring)."""
    args = parse_arguments(argv)
    handlers = {'client': client_main, 'abandon': abandon_main,
                'slow-subscriber': slow_subscriber_main}
    handlers[args.mode](args)


if __name__ == '__main__':
    main()
