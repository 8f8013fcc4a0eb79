"""Benchmark: rounds of many client processes calling a running lift_kinematics_node at once.

    python bench/load_test.py run --node /lift_kinematics --clients 8 --calls 200 \
--rounds 10 [--nice 10] [--client-qos default] [--pid PID]

Set ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and the node's ``ROS_DOMAIN_ID`` first. Each
round starts ``--clients`` client processes (``test/support/load_clients.py client``: every answer
checked against the library exactly) and releases them at once, while this process
subscribes to ``~/reference``. Per round it prints calls, answered, lost (no answer within
``--timeout``), wrong answers, the latency median / p99 / max, the rate (answers per second
of the round), the stream's rate and worst gap and, with the node's ``--pid``, its memory;
then the totals over all rounds. ``--nice`` lowers the clients' CPU priority (on 2 cores
they otherwise starve the node); ``--client-qos``: see ``CLIENT_QOS`` in
test/support/load_clients.py.
It prints figures and gates on nothing.
"""

import argparse
from pathlib import Path
import sys
import time

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))
from support import load_clients  # noqa: E402 - the client processes the tests use too


def run_main(args):
    """Mode ``run``: rounds of client groups while this process watches the stream."""
    from lift_kinematics_interfaces.msg import LiftReference
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    ros = load_clients.RosProcess('load_monitor')
    stream = []  # (receipt time (s, monotonic), header stamp (ns)) of ~/reference

    def on_reference(message):
        stream.append((time.monotonic(), load_clients.stamp_ns(message.header.stamp)))

    ros.node.create_subscription(LiftReference, f'{args.node}/reference', on_reference,
                                 QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))

    def spin(seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            ros.executor.spin_once(timeout_sec=min(0.01, max(end - time.monotonic(), 0.0)))

    if args.pid:
        print(f'node memory at start: {load_clients.memory_kib(args.pid)} KiB')
    totals = {'calls': 0, 'lost': 0, 'wrong': 0, 'seconds': 0.0, 'latencies': []}
    for number in range(1, args.rounds + 1):
        summaries, seconds = load_clients.run_clients(
            args.node, spin, args.clients, args.calls, on_go=stream.clear, samples=args.samples,
            timeout=args.timeout, client_qos=args.client_qos, nice=args.nice)
        latencies, text = load_clients.latency_figures(summaries)
        calls = sum(summary['calls'] for summary in summaries)
        lost = sum(summary['lost'] for summary in summaries)
        wrong = sum(len(summary['failures']) for summary in summaries) - lost
        print(f'round {number}: {args.clients} x {args.calls} calls of {args.samples} samples: '
              f'{calls} calls, {calls - lost} answered, {lost} lost, {wrong} wrong; latency '
              f'{text}; {(calls - lost) / seconds:.1f} answers/s over {seconds:.1f} s')
        for failure in [f for summary in summaries for f in summary['failures']][:5]:
            print(f'  {failure}')
        if len(stream) > 2:
            received, stamps = zip(*stream)
            print(f'  stream: {load_clients.stream_figures(stamps, received)["text"]}')
        if args.pid:
            print(f'  node memory after round {number}: '
                  f'{load_clients.memory_kib(args.pid)} KiB')
        for key, value in (('calls', calls), ('lost', lost), ('wrong', wrong),
                           ('seconds', seconds)):
            totals[key] += value
        totals['latencies'].append(latencies)
    latencies = np.concatenate(totals['latencies']) * 1e3
    print(f'total: {args.rounds} rounds, {totals["calls"]} calls, {totals["lost"]} lost, '
          f'{totals["wrong"]} wrong; latency median {np.median(latencies):.2f} ms, p99 '
          f'{np.percentile(latencies, 99):.2f} ms, max {latencies.max():.2f} ms; '
          f'{(totals["calls"] - totals["lost"]) / totals["seconds"]:.1f} answers/s')
    ros.close()


def parse_arguments(argv):
    """Return the parsed command line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    modes = parser.add_subparsers(dest='mode', required=True)
    run = modes.add_parser('run', help='rounds of client processes (the only mode)')
    run.add_argument('--node', default='/lift_kinematics',
                     help='fully qualified name of the lift_kinematics node')
    run.add_argument('--timeout', type=float, default=120.0,
                     help='longest wait for discovery or one call (s)')
    run.add_argument('--samples', type=int, default=1000, help='samples per response')
    load_clients.add_client_options(run)
    run.add_argument('--clients', type=int, default=8, help='client processes per round')
    run.add_argument('--calls', type=int, default=200, help='calls per client')
    run.add_argument('--rounds', type=int, default=2, help='rounds, one after another')
    run.add_argument('--pid', type=int, help="the node's process id (prints its memory)")
    return parser.parse_args(argv)


if __name__ == '__main__':
    run_main(parse_arguments(sys.argv[1:]))
