"""The lift across two hosts on a bad network: loss, partitions, a killed node, a lost car.

The hosts are private network namespaces joined by a veth pair (``support/hosts.py``): the
lift node on ``lift``, its clients (``support/net_client.py`` processes) on ``far``, Fast
DDS on UDPv4 only, discovery over the subnet (and, in one test, by ``ROS_STATIC_PEERS``).
Faults are nftables rules inside the two namespaces: random loss of DDS datagrams, a
partition that heals. What must hold (issue 27): every ``~/plan_journey`` call of a client
that retries by docs/node.md's rule is answered exactly, none twice with different content;
every ``~/go_to_floor`` goal ends with its exact result, its result asked for again while the
network is cut, and its feedback resumes after the heal; the MuJoCo simulator's host cut
off (lift_sim_node on ``far``, both on the wall clock), the node faults within
``measurement_timeout``, the reference takes the shortest stop by itself, re-homes at the
simulated car once it is heard again, and the next goal succeeds level;
an RMF session cut by a partition converges after the heal, served once, no second session
granted meanwhile, never a motion with the door open; the node SIGKILLed and restarted, the
far clients' calls are answered again and a new goal succeeds.

The default run keeps to 20 % loss and 2 s partitions (five tests, 75-130 s on one worker
of a busy machine). The plan calls alone at 5 % and 20 % loss, at 20 % with the Fast DDS
profile for a lossy network (``config/fastdds_lossy.xml``), and the 10 s partition
run with ``LIFT_NETWORK_LONG=1`` (and in ``bench/bench_network.py``).
Needs root, ``ip``, ``unshare`` and ``nft``: otherwise every test is skipped saying which.
"""

import os
import signal
import time

from lift_kinematics.car.controller import CAR_STATE_CHECK_NS
from lift_kinematics.plan.journey import plan_journey
import numpy as np
import pytest
from support.constants import CONFIG_VALUES, NS, PAPER_LIMITS, REPO
from support.hosts import goal_cuts, leftovers, Network, unavailable
from support.net_client import TRIES, tries_for
from support.net_scenarios import (
    BAG_LOSS, bags_on_both_hosts, CUT_FLOOR, FLOOR_HEIGHT, NODE, RETRY_TIMEOUT_S,
    simulator_cut_off, START, start_node)
from support.nodes import report

UNAVAILABLE = unavailable()
pytestmark = pytest.mark.skipif(bool(UNAVAILABLE), reason=UNAVAILABLE or 'available')
LONG = pytest.mark.skipif(not os.environ.get('LIFT_NETWORK_LONG'),
                          reason='long network fault: set LIFT_NETWORK_LONG=1 '
                                 '(or run bench/bench_network.py)')
CALLS = 5
UNKNOWN, SUCCEEDED, ABORTED = 0, 4, 6  # action_msgs/GoalStatus
# Fast DDS profiles for a lossy network (docs/node.md): 100 ms heartbeats, faster discovery.
LOSSY_PROFILE = REPO / 'config' / 'fastdds_lossy.xml'

CAR_CUT_S = 2.0  # s an RMF fleet's host is cut off
# s: what may pass, beyond measurement_timeout and the node's check period, between the last
# joint state heard on the lift's host and the fault there (two processes on a busy machine).
SCHEDULING_S = 0.25
# ns: how late after a motion's end its first set-point at rest may come: the stream's tick
# on a busy machine (seen: 45 ms between set-points of the 100 Hz stream).
STOP_SLACK_NS = 100_000_000
LIFT = 'lift_1'  # the RMF lift's name
ROBOT_A, ROBOT_B = 'tinyRobot/tinyRobot1', 'deliveryRobot/deliveryRobot1'  # RMF sessions
STOPPED, DOOR_CLOSED = 0, 0  # lift_kinematics_interfaces/CarState's
RESTART_LOSS = 20  # % of the datagrams lost while a node is killed and restarted
DOOR_OPEN_RMF = 2  # rmf_lift_msgs/LiftState.DOOR_OPEN


@pytest.fixture
def network(ros_domain_id):
    """Two hosts, discovery over the subnet; torn down (and checked gone) at the end."""
    with Network(ros_domain_id) as made:
        yield made
    assert leftovers(made.tag) == []


@pytest.fixture
def lift(network, tmp_path):
    """Yield the lift node on the lift host; stop it at the end (exit 0, no traceback)."""
    process = start_node(network, tmp_path)
    yield process
    process.stop().assert_clean(process.fqn)


def assert_succeeded_at(goal, floor):
    """Assert that a goal client's ``goal`` succeeded at ``floor``, exactly at its height."""
    result = goal['result']
    assert result is not None, f'no result: {goal}'
    # The message first: pytest cuts a long dict short (seen: an ABORTED goal's why lost).
    assert (result['status'], result['floor'], result['position']) == (
        SUCCEEDED, floor, FLOOR_HEIGHT[floor]), f'{result["message"]!r}; {goal}'


def plan_calls(network, percent, calls=CALLS):
    """Run a retrying plan client on the far host under ``percent`` % loss; return its calls.

    It sends up to as often as the retry rule says for that loss (``tries_for``).
    """
    tries = tries_for(percent)
    network.set_loss(percent)
    client = network['far'].client('plan', NODE, '--calls', calls, '--timeout',
                                   RETRY_TIMEOUT_S, '--tries', tries, '--linger',
                                   RETRY_TIMEOUT_S)
    return client.result(timeout=120.0 + calls * RETRY_TIMEOUT_S * tries)['calls']


def check_plan_calls(capsys, calls, label):
    """Assert every call answered exactly, none twice differently; report tries, latency."""
    for call in calls:
        assert call['latency_s'] is not None, f'{call} not answered in its {call["tries"]} sends'
        assert call['problems'] == [''] * call['answers'], call
        assert call['distinct'] == 1, f'answered twice with different content: {call}'
    latencies = np.array([call['latency_s'] for call in calls])
    tries = [call['tries'] for call in calls]
    report(capsys, f'{label}: {len(calls)} of {len(calls)} calls answered exactly; tries '
           f'{tries} (answers {[c["answers"] for c in calls]}); latency p50 '
           f'{np.percentile(latencies, 50) * 1e3:.0f} ms, max {latencies.max() * 1e3:.0f} ms')


@pytest.mark.parametrize('percent', [pytest.param(percent, marks=LONG) for percent in (5, 20)])
def test_plan_calls_under_loss(network, lift, capsys, percent):
    """Every call of a retrying client is answered exactly under random loss.

    At 20 % the default run has this in test_node_killed_and_restarted (its calls, under
    that loss, across the restart). At 50 % Fast DDS's defaults do not keep the promise
    (bench: 7 of 10 calls answered in 6 sends); with docs/node.md's profile for a lossy
    network and the rule's 16 sends there, test_plan_calls_with_the_lossy_profile has it.
    """
    check_plan_calls(capsys, plan_calls(network, percent), f'{percent} % loss')


@pytest.mark.parametrize('percent', [pytest.param(percent, marks=LONG) for percent in (20, 50)])
def test_plan_calls_with_the_lossy_profile(ros_domain_id, tmp_path, capsys, percent):
    """The same calls, every process of both hosts on config/fastdds_lossy.xml.

    Its 100 ms heartbeats repair a lost request or answer within a few hundred ms, where
    Fast DDS's default 3 s heartbeat costs a re-send of 3 s or more (docs/node.md). At 50 %
    the retry rule sends up to 16 times (48 s): a fresh client process's first call there
    went unanswered for up to about 30 s (docs/benchmarks.md: 10 sends missed it 2 times in
    18), later calls took 1-4 sends.
    """
    with Network(ros_domain_id, profile=LOSSY_PROFILE) as network:
        node = start_node(network, tmp_path)
        check_plan_calls(capsys, plan_calls(network, percent), f'{percent} % loss, '
                         f'{LOSSY_PROFILE.name}, up to {tries_for(percent)} sends')
        node.stop().assert_clean(node.fqn)
    assert leftovers(network.tag) == []


def goal_through_partitions(network, capsys, cut_s):
    """Send a goal to '2' from the far host; cut the network mid-journey and over its end."""
    floor = '2'
    duration = plan_journey(FLOOR_HEIGHT[floor] - START, PAPER_LIMITS).duration
    client = network['far'].client('goal', NODE, '--floors', floor, '--timeout',
                                   RETRY_TIMEOUT_S, '--result-timeout', 60.0 + 2 * cut_s)
    accepted = client.wait_event('accepted')
    cuts = goal_cuts(accepted, duration, cut_s)
    network.cut_at(cuts)
    (goal,) = client.result(timeout=60.0 + 2 * cut_s)['goals']
    result = goal['result']
    assert result is not None, f'no result in {goal["result_asks"]} asks: {goal}'
    assert (result['status'], result['success'], result['floor']) == (SUCCEEDED, True, floor)
    assert result['position'] == FLOOR_HEIGHT[floor]
    assert result['journey_time'] >= duration
    feedback = np.array(goal['feedback_times'])
    heal = cuts[0][1]
    resumed = feedback[feedback > heal]
    assert resumed.size > 0 and resumed[0] < goal['done_at'], 'no feedback after the heal'
    report(capsys, f'goal across {len(cuts)} {cut_s:g} s partitions: result after '
           f'{goal["done_at"] - accepted:.2f} s (journey {duration:.2f} s, its journey_time '
           f'{result["journey_time"]:.3f} s), get_result asked {goal["result_asks"]} times; '
           f'feedback resumed {resumed[0] - heal:.2f} s after the heal')


@pytest.mark.parametrize('cut_s, discovery', [(2.0, 'static'),
                                              pytest.param(10.0, 'subnet', marks=LONG)])
def test_goal_through_partitions(ros_domain_id, tmp_path, capsys, cut_s, discovery):
    """A goal's exact result reaches the far client across partitions; feedback resumes.

    The default run's hosts find each other by ROS_STATIC_PEERS alone (no multicast
    discovery), as across routed networks; the other tests' over the subnet.
    """
    with Network(ros_domain_id, discovery=discovery) as network:
        peer = network['far'].env.get('ROS_STATIC_PEERS')
        assert peer == (network['lift'].address if discovery == 'static' else None)
        node = start_node(network, tmp_path)
        goal_through_partitions(network, capsys, cut_s)
        node.stop().assert_clean(node.fqn)
    assert leftovers(network.tag) == []


def test_simulator_cut_off(network, tmp_path, capsys):
    """The MuJoCo car's host cut off mid-journey: fault, shortest stop, re-home, next goal.

    The real simulator (lift_sim_node, trajectory mode) on the far host, the lift node and
    its clients on the lift host. Both on the wall clock (the simulator's ``wall_clock``):
    under sim time the cut would stop the lift node's clock with the simulator's /clock,
    and its watchdog with it. The cut outlasts the simulated car's journey and the node's
    stop, so the simulator is heard again with its car at rest at the goal's floor (it
    followed the journey it had; the stop it is sent after the heal has ended and is
    refused), where the node, its reference resting at the stop's end, re-homes.
    """
    timeout_s = CONFIG_VALUES['measurement_timeout']
    tolerance = CONFIG_VALUES['levelling_tolerance']
    run = simulator_cut_off(network, tmp_path)
    with run.explained():  # a failure says every goal's result and the logs' tails
        for name, stopped in run.stopped:
            stopped.assert_clean(name)
        healed, aborted, back, rest, after = run.healed, run.aborted, run.back, run.rest, run.after
        # The fault: decided by the lift node's clock within measurement_timeout of the last
        # joint state heard on its host, plus one tick of its stream (it looks at each) and what
        # two processes on a busy machine add (SCHEDULING_S).
        assert run.fault is not None, 'no fault after the cut'
        assert run.fault.startswith('no measured state for '), run.fault
        tick_s = 1.0 / CONFIG_VALUES['publish_rate']
        # The message says the silence to the ms (more than the timeout, one ns more suffices:
        # test/car/test_measured.py): 0.500 s at the least.
        assert timeout_s <= run.said_s <= timeout_s + tick_s + SCHEDULING_S, run.fault
        assert run.silence <= timeout_s + CAR_STATE_CHECK_NS / NS + SCHEDULING_S, run.silence
        assert run.speed is not None and run.speed > 0.5, 'the car was not moving at the cut'
        stop, expected = run.stop, run.expected
        assert stop, f'no motion after the cut one from the fault on ({run.fault_ns} ns)'
        assert rest is not None, (f'the stop (journey {stop[0][1]}, {len(stop)} set-points) never '
                                  f'at rest; its last: {stop[-3:]}')
        assert rest[2] - stop[0][2] <= round(expected.duration * NS) + STOP_SLACK_NS
        assert rest[3] == pytest.approx(expected.end_position, abs=1e-9)
        assert aborted['result']['status'] == ABORTED and not aborted['result']['success']
        assert aborted['result']['message'].startswith('no measured state for '), aborted
        # The design: the cut outlasts the journey and the stop (the simulator's car rests at
        # the goal's floor when it is heard again; the node's reference rests at the stop's end).
        assert after, 'the simulator was not heard again after the heal'
        assert abs(after[0][2]) < 1e-3 and abs(
            after[0][1] - FLOOR_HEIGHT[CUT_FLOOR]) < tolerance, (
            f'the cut did not outlast the journey: {after[0]}')
        assert rest[0] < healed, 'the cut did not outlast the stop'
        # The re-home: the reference at rest exactly at a measured position heard after the heal
        # (journey_id 0), before the next goal's motion.
        rehome = run.rehome
        assert rehome is not None and (rehome[1], rehome[4]) == (0, 0.0), rehome
        assert rehome[3] in {j[1] for j in after}, (rehome, after[:3])
        assert_succeeded_at(back, CONFIG_VALUES['initial_floor'])
        assert abs(run.level) <= tolerance, back
    report(capsys, f'simulator {run.summary()} (timeout {timeout_s:g} s)')


def door_open_spans(car_states):
    """Return the (begin, end) stamps (ns) over which the door is not CLOSED, from car_state.

    Every door transition is said on ``~/car_state`` stamped with its exact instant; a span
    still open at the last state ends at infinity.
    """
    spans, begin = [], None
    for _, _, _, door, _, stamp, _ in car_states:
        if door != DOOR_CLOSED and begin is None:
            begin = stamp
        elif door == DOOR_CLOSED and begin is not None:
            spans.append((begin, stamp))
            begin = None
    return spans + ([(begin, np.inf)] if begin is not None else [])


def test_rmf_session_across_partition(network, tmp_path, capsys):
    """An RMF fleet's session cut by a partition converges after the heal, served once.

    Fleet A (on the far host) asks lift_1 for '2' with the door open, re-sending every second
    and on every LiftState; 1 s after it is granted the hosts are cut for CUT_S. Fleet B asks
    for '1' from before the cut on. What the lift host sees (its ~/car_state, /lift_states,
    ~/reference, none of them lossy there) must show: one motion in A's session (its
    re-sends, also the ones queued over the cut, served once), A's arrival (door OPEN at '2'
    in its session) seen by A itself after the heal, B granted only after A ended its
    session, and no set-point in motion while the door is not closed.
    """
    node = start_node(network, tmp_path, rmf_lift_name=LIFT, door_open_time=0.5,
                      door_close_time=0.5)
    observer = network['lift'].client('observe', NODE, '--lift-states', '--duration', 60.0)
    observer.wait_event('ready')
    fleet_a = network['far'].client('fleet', NODE, '--lift-name', LIFT, '--session', ROBOT_A,
                                    '--floors', '2', '--duration', 60.0)
    granted = fleet_a.wait_event('granted')
    fleet_b = network['far'].client('fleet', NODE, '--lift-name', LIFT, '--session', ROBOT_B,
                                    '--floors', '1', '--duration', 60.0)
    time.sleep(max(granted + 1.0 - time.monotonic(), 0))
    network.cut_at([(time.monotonic(), time.monotonic() + CAR_CUT_S)])
    healed = time.monotonic()
    a, b = fleet_a.result(timeout=60.0), fleet_b.result(timeout=60.0)
    observer.process.send_signal(2)
    seen = observer.result(timeout=30.0)
    node.stop().assert_clean(node.fqn)
    assert a['arrived_at'] is not None and a['released_at'] is not None, a
    assert b['arrived_at'] is not None, b
    states = seen['car_state']
    sessions = [s for _, _, _, _, s, _, _ in states if s]
    assert [s for i, s in enumerate(sessions) if i == 0 or s != sessions[i - 1]] == [
        ROBOT_A, ROBOT_B], 'a second session granted while one held the lift'
    moving = np.array([motion != STOPPED for *_, motion in states])
    starts = np.count_nonzero(moving[1:] & ~moving[:-1]) + int(moving[0])
    assert starts == 2, f'{starts} motions, not one per session: a re-send served again'
    a_states = [state for state in a['states'] if state[1] == ROBOT_A]
    assert (a_states[-1][2], a_states[-1][3]) == ('2', DOOR_OPEN_RMF), a_states[-1]
    spans = door_open_spans(states)
    moving_open = [r for r in seen['reference'] if r[4] != 0.0 and any(
        begin <= r[7] < end for begin, end in spans)]
    assert spans and moving_open == [], f'moving with the door open: {moving_open[:3]}'
    report(capsys, f'RMF session across a {CAR_CUT_S:g} s partition: arrival seen by the '
           f'fleet {a["arrived_at"] - healed:.2f} s after the heal ({a["sends"]} requests '
           f'sent, one motion); the second fleet granted {b["granted_at"] - a["arrived_at"]:.2f}'
           f' s after the first arrived ({b["sends"]} requests); {len(seen["reference"])} '
           f'set-points, none in motion over {len(spans)} door-open spans')


def test_node_killed_and_restarted(network, tmp_path, capsys):
    """The lift host's node SIGKILLed mid-goal and started again: the far clients recover.

    Under 20 % loss from just before the kill on, what a client on the far host sees: plan
    calls sent while no node runs go unanswered and are sent again by the retry rule,
    answered exactly by the new node; the goal in flight at the kill never gets its result
    (its get_result asks go unanswered, then the new node, which knows no such goal, answers
    them with status UNKNOWN); a new goal is accepted by the new node (the car starts again
    at its initial floor) and succeeds.
    """
    node = start_node(network, tmp_path)
    goals = network['far'].client('goal', NODE, '--floors', '5', '1', '--timeout',
                                  RETRY_TIMEOUT_S, '--tries', TRIES, '--result-timeout',
                                  30.0)
    # Its first call sent just after the kill (SIGUSR1), while no node runs: under load the
    # client's start can take longer than the goal's acceptance, so it waits to be told.
    plan = network['far'].client('plan', NODE, '--calls', 3, '--pause', 1.0, '--timeout',
                                 RETRY_TIMEOUT_S, '--tries', TRIES, '--linger', 1.0,
                                 '--go-signal')
    accepted = goals.wait_event('accepted')
    plan.wait_event('ready')
    # The loss from here on: the kill, the outage, the new node's discovery and its answers.
    # (From the start, the first goal was once not accepted in 6 sends: a fresh client's
    # matching under loss, not what this test is about.)
    network.set_loss(RESTART_LOSS)
    node.send_signal(signal.SIGKILL)
    killed = time.monotonic()
    assert node.wait_exit().returncode == -signal.SIGKILL
    plan.process.send_signal(signal.SIGUSR1)
    (tmp_path / 'restart').mkdir()
    restarted = start_node(network, tmp_path / 'restart')
    calls = plan.result(timeout=200.0)['calls']
    lost, second = goals.result(timeout=120.0)['goals']
    restarted.stop().assert_clean(restarted.fqn)
    check_plan_calls(capsys, calls, f'{RESTART_LOSS} % loss, node killed and restarted')
    assert lost.get('result') is not None and lost['result']['status'] == UNKNOWN, lost
    # The first call, sent after the kill and before the new node started, went nowhere (a
    # volatile request reaches no reader matched later): answered after a re-send.
    first = calls[0]
    assert first['sent'] > killed and first['tries'] >= 2, first
    assert_succeeded_at(second, '1')
    report(capsys, f'{RESTART_LOSS} % loss, node killed {killed - accepted:.2f} s into a '
           f'goal, restarted: the call sent while no node ran took {first["tries"]} sends, '
           f'answered {first["latency_s"]:.2f} s after it was sent; the lost goal\'s '
           f'get_result answered UNKNOWN after {lost["result_asks"]} asks, '
           f'{lost["done_at"] - killed:.2f} s after the kill; the next goal accepted after '
           f'{second["sends"]} sends, succeeded in '
           f'{second["done_at"] - second["accepted_at"]:.2f} s')


def test_bags_on_both_hosts(network, lift, tmp_path, capsys):
    """check-bag on bags recorded on the lift's host and on the far host, under loss.

    A goal (G to 2, the paper's 8 m journey) under BAG_LOSS % loss, recorded by
    ``lift-kinematics record`` on each host. Both bags pass: the lift host's with its
    losses (none on its own loopback; a loaded recorder may still lose some), the far host's
    with the set-points the network lost counted as lost and its velocity values delivered
    apart from the set-points paired by their order only (docs/bags.md).
    """
    run = bags_on_both_hosts(network, tmp_path)
    assert_succeeded_at(run.goal, CUT_FLOOR)
    for role, (result, text) in run.checked.items():
        assert not result.problems, f'{role} host bag:\n{text}'
    assert run.lost()['far']['reference'][0] > 0, 'no set-point lost on the far host under loss'
    # A loaded node's timer skips ticks (its own loss, which check-bag counts as ticks with
    # no message on any topic: docs/bags.md); the summary says the lift host's.
    report(capsys, f'bags under {BAG_LOSS} % loss: {run.summary()}')
