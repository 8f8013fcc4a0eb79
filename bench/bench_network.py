"""Benchmark: the lift node across two hosts under packet loss and partitions (as root).

    python bench/bench_network.py [--loss 0 5 20 50] [--cuts 2 10] [--calls 20] [--domain 190]
                                  [--scenarios sim-cut bags] [--rss-minutes 0] [--rss-loss 20]

Two hosts are private network namespaces joined by a veth pair (``test/support/hosts.py``,
Fast DDS on UDPv4, discovery over the subnet); the lift node runs on one, the clients of
``test/support/net_client.py`` on the other. For each loss rate (nftables, random, every DDS
datagram, both directions) on a fresh pair of hosts and node: ``--calls`` ``~/plan_journey``
calls by docs/node.md's retry rule (3 s, up to 6 sends, 16 above 20 % loss: ``--tries``,
``--new-client-every`` to try others): answered, exact, tries, latency p50 / p99 / max,
the calls re-sent; two ``~/go_to_floor`` goals (G to 2 and back, 8 m, 6.2 s each), sent
by the same rule: time from sending to the result; and the ``~/reference`` stream as
received on the far host: samples missing from the writer's sequence numbers (between the
first and last received). For each
partition length: one goal to 5 (18.5 m, 10.4 s) cut 1 s after its acceptance and again
over its end (once if the first reaches so far: ``goal_cuts``): the result's delay, the
``get_result`` asks, when feedback resumed. Then (``--scenarios``) the two scenarios of
``test/support/net_scenarios.py`` the tests assert: ``sim-cut``, the MuJoCo simulator's host
cut off for 5 s while the car moves (the fault, the stop, the heal's re-home, the next
goal's levelling), and ``bags``, a goal under 20 % loss recorded on both hosts and checked
by check-bag (each host's verdict and losses per stream, the ticks the lift host's bag
lacks). With ``--rss-minutes M`` (> 0): a lossy run of M
minutes under ``--rss-loss`` %, rounds of 20 plan calls and two goals (G to 5 and back) from
the far host, the node's resident set size (``VmRSS`` of /proc) sampled every 10 s: printed
after the first round, every minute and at the end, with the growth after the first round
and its slope (least squares, kB/min). Prints figures, gates on nothing. Needs root, ``ip``
and ``nft``.
"""

import argparse
from pathlib import Path
import sys
import tempfile
import threading
import time

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'test'))
from support.hosts import goal_cuts, Network, unavailable  # noqa: E402 - the tests' helpers
from support.net_client import NEW_CLIENT_EVERY, TRIES, tries_for  # noqa: E402
from support.net_scenarios import (  # noqa: E402
    BAG_LOSS, bags_on_both_hosts, NODE, simulator_cut_off, start_node)

RETRY = ('--timeout', 3.0, '--tries', TRIES, '--new-client-every', NEW_CLIENT_EVERY)
RSS_EVERY_S = 10.0  # s between samples of the node's resident set size


def rss_kb(pid):
    """Return the resident set size (kB) of process ``pid`` (VmRSS of /proc/PID/status)."""
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        if line.startswith('VmRSS:'):
            return int(line.split()[1])
    raise RuntimeError(f'no VmRSS for process {pid}')


def percentiles_ms(values):
    """Return 'p50 / p99 / max' of ``values`` (s) in ms."""
    values = np.asarray(values, dtype=float)
    return '/'.join(f'{x * 1e3:.0f}' for x in (
        np.percentile(values, 50), np.percentile(values, 99), values.max()))


def loss_run(domain, percent, calls, log_dir, profile=None, retry=RETRY):
    """One loss rate: plan calls, two goals, the stream on the far host; print a row.

    ``retry``: the clients' retry options (RETRY, or ``--tries`` and ``--new-client-every``).
    """
    with Network(domain, profile=profile) as network:
        node = start_node(network, log_dir)
        network.set_loss(percent)
        started = time.monotonic()
        observer = network['far'].client('observe', NODE, '--duration', 600.0)
        plan = network['far'].client('plan', NODE, '--calls', calls, *retry).result(
            timeout=60.0 + calls * retry[1] * retry[3])['calls']
        goals = network['far'].client('goal', NODE, '--floors', '2', 'G', *retry,
                                      '--result-timeout', 120.0).result(timeout=400.0)['goals']
        observer.process.send_signal(2)
        references = observer.result(timeout=30.0)['reference']
        node.stop()
    refused = node.stderr().count('failed to send response')
    answered = [c for c in plan if c['latency_s'] is not None]
    exact = [c for c in answered if c['problems'] == [''] * c['answers'] and c['distinct'] == 1]
    numbers = np.unique([r[6] for r in references])  # the writer's sequence numbers
    expected = numbers[-1] - numbers[0] + 1 if numbers.size else 0
    goal_times = [f'{g["done_at"] - g["sent"]:.1f}' if g.get('result') else 'none'
                  for g in goals]
    resent = [f'{index}: {c["tries"]}, '
              + ('none' if c['latency_s'] is None else f'{c["latency_s"]:.1f}')
              for index, c in enumerate(plan) if c['tries'] > 1]
    latency = percentiles_ms([c['latency_s'] for c in answered]) if answered else '-'
    print(f'{percent:>4} % | sends {retry[3]}, new client every {retry[5]} | '
          f'{len(answered):>2}/{len(plan)} answered, {len(exact)} exact | '
          f'tries max {max(c["tries"] for c in plan)}, mean '
          f'{np.mean([c["tries"] for c in plan]):.2f} | latency ms p50/p99/max {latency} | '
          f'goals s {", ".join(goal_times)} | stream lost {expected - numbers.size} of '
          f'{expected} | node: {refused} "failed to send response" | run '
          f'{time.monotonic() - started:.0f} s | re-sent calls (index: sends, s) '
          f'{", ".join(resent) or "none"}', flush=True)


def cut_run(domain, cut_s, log_dir):
    """One partition length: a goal to 5 cut mid-journey and over its end; print a row."""
    with Network(domain) as network:
        node = start_node(network, log_dir)
        client = network['far'].client('goal', NODE, '--floors', '5', *RETRY,
                                       '--result-timeout', 60.0 + 2 * cut_s)
        accepted = client.wait_event('accepted')
        duration = 10.4  # s: G (0 m) to 5 (18.5 m) at the paper's limits
        cuts = goal_cuts(accepted, duration, cut_s)
        network.cut_at(cuts)
        (goal,) = client.result(timeout=120.0 + 2 * cut_s)['goals']
        node.stop()
    feedback = np.array(goal['feedback_times'])
    resumed = feedback[feedback > cuts[0][1]]
    result = goal['result'] or {}
    print(f'cut {cut_s:>4g} s | result {result.get("success")} at {result.get("floor")} '
          f'{goal["done_at"] - cuts[-1][1]:.2f} s after the last heal ({len(cuts)} cuts) | '
          f'get_result asks '
          f'{goal["result_asks"]} | feedback resumed '
          f'{(resumed[0] - cuts[0][1]) if resumed.size else float("nan"):.2f} s after the '
          f'first heal', flush=True)


def sim_cut_run(domain, log_dir):
    """Cut the simulator's host off while the car moves (test_simulator_cut_off); print a row."""
    with Network(domain) as network:
        run = simulator_cut_off(network, Path(log_dir))
    exits = ', '.join(f'{name} exit {stopped.returncode}' for name, stopped in run.stopped)
    print(f'sim cut | {run.summary()} | {exits}', flush=True)


def bags_run(domain, log_dir):
    """Record bags on both hosts under loss, check them (test_bags_on_both_hosts); a row."""
    with Network(domain) as network:
        node = start_node(network, Path(log_dir))
        run = bags_on_both_hosts(network, Path(log_dir))
        node.stop()
    result = run.goal.get('result') or {}
    print(f'bags {BAG_LOSS} % | goal {result.get("success")} at {result.get("floor")} | '
          f'{run.summary()}', flush=True)


def rss_run(domain, minutes, percent, log_dir):
    """Run rounds of plan calls and goals for ``minutes`` under loss; print the node's RSS."""
    with Network(domain) as network:
        node = start_node(network, log_dir)
        network.set_loss(percent)
        samples, done = [], threading.Event()  # (s since the start, kB)
        started = time.monotonic()

        def sample():
            while not done.wait(RSS_EVERY_S if samples else 0.0):
                samples.append((time.monotonic() - started, rss_kb(node.process.pid)))
        sampler = threading.Thread(target=sample, daemon=True)
        sampler.start()
        rounds, calls, goals, first_round = 0, 0, 0, None
        while time.monotonic() - started < minutes * 60.0:
            plan = network['far'].client('plan', NODE, '--calls', 20, *RETRY,
                                         '--linger', 0.5).result(timeout=600.0)['calls']
            run = network['far'].client('goal', NODE, '--floors', '5', 'G', *RETRY,
                                        '--result-timeout', 120.0).result(timeout=400.0)
            rounds += 1
            calls += sum(c['latency_s'] is not None for c in plan)
            goals += sum(bool(g.get('result')) and g['result']['success']
                         for g in run['goals'])
            if first_round is None:
                first_round = (time.monotonic() - started, rss_kb(node.process.pid))
        done.set()
        sampler.join()
        end = (time.monotonic() - started, rss_kb(node.process.pid))
        node.stop()
    later = np.array([s for s in samples if s[0] >= first_round[0]] + [end])
    slope = np.polyfit(later[:, 0] / 60.0, later[:, 1], 1)[0] if len(later) > 1 else 0.0
    minute_marks = [f'{t / 60:.0f} min {kb / 1024:.1f}' for t, kb in samples
                    if round(t) % 60 < RSS_EVERY_S and t >= 60.0]
    print(f'rss {percent} % loss, {end[0] / 60:.1f} min, {rounds} rounds ({calls} calls '
          f'answered, {goals} goals succeeded) | node RSS MiB: start {samples[0][1] / 1024:.1f}'
          f', after the first round ({first_round[0]:.0f} s) {first_round[1] / 1024:.1f}, '
          f'{", ".join(minute_marks)}, end {end[1] / 1024:.1f} | growth after the first '
          f'round {(end[1] - first_round[1]) / 1024:+.1f} MiB, slope {slope:+.0f} kB/min '
          f'({len(later)} samples)', flush=True)


def main():
    """Parse the options; run every loss rate, then every partition length."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--loss', type=int, nargs='*', default=[0, 5, 20, 50])
    parser.add_argument('--cuts', type=float, nargs='*', default=[2.0, 10.0])
    parser.add_argument('--calls', type=int, default=20)
    parser.add_argument('--domain', type=int, default=190)
    parser.add_argument('--profile', type=Path, default=None,
                        help='a Fast DDS XML profiles file for every process of the loss runs '
                             '(config/fastdds_lossy.xml: the one for a bad network)')
    parser.add_argument('--scenarios', nargs='*', default=['sim-cut', 'bags'],
                        choices=['sim-cut', 'bags'],
                        help='after the cuts: the simulator cut off, the bags on both hosts')
    parser.add_argument('--tries', type=int, default=None,
                        help="the loss runs' clients: sends per call (default: docs/node.md's "
                             "rule for the loss rate)")
    parser.add_argument('--new-client-every', type=int, default=NEW_CLIENT_EVERY,
                        help="the loss runs' clients: each N-th send from a new client")
    parser.add_argument('--rss-minutes', type=float, default=0.0,
                        help='> 0: only the lossy run measuring the node\'s RSS')
    parser.add_argument('--rss-loss', type=int, default=20)
    args = parser.parse_args()
    reason = unavailable()
    if reason:
        sys.exit(f'bench_network: {reason}')
    with tempfile.TemporaryDirectory() as log_dir:
        if args.rss_minutes > 0:
            rss_run(args.domain, args.rss_minutes, args.rss_loss, log_dir)
            return
        for percent in args.loss:
            retry = (*RETRY[:2], '--tries', args.tries or tries_for(percent),
                     '--new-client-every', args.new_client_every)
            loss_run(args.domain, percent, args.calls, log_dir, args.profile, retry)
        for cut_s in args.cuts:
            cut_run(args.domain, cut_s, log_dir)
        if 'sim-cut' in args.scenarios:
            sim_cut_run(args.domain, log_dir)
        if 'bags' in args.scenarios:
            bags_run(args.domain, log_dir)


if __name__ == '__main__':
    main()
