"""The lift across two hosts on a bad network: loss, partitions, a measured car cut off.

The hosts are private network namespaces joined by a veth pair (``support/hosts.py``): the
lift node on ``lift``, its clients (``support/net_client.py`` processes) on ``far``, Fast
DDS on UDPv4 only, discovery over the subnet (and, in one test, by ``ROS_STATIC_PEERS``).
Faults are nftables rules inside the two namespaces: random loss of DDS datagrams, a
partition that heals. What must hold (issue 27): every ``~/plan_journey`` call of a client
that retries by docs/node.md's rule is answered exactly, none twice with different content;
every ``~/go_to_floor`` goal ends with its exact result, its result asked for again while the
network is cut, and its feedback resumes after the heal; a measured car cut off faults
within ``measurement_timeout`` and the reference stops by itself, and the next goal succeeds.

The default run keeps to 20 % loss and 2 s partitions (about a minute). 5 % and 50 % loss and
10 s partitions run with ``LIFT_NETWORK_LONG=1`` (and in ``bench/bench_network.py``).
Needs root, ``ip``, ``unshare`` and ``nft``: otherwise every test is skipped saying which.
"""

import os
import time

from lift_kinematics.car.controller import CAR_STATE_CHECK_NS
from lift_kinematics.plan.journey import plan_journey
from lift_kinematics.plan.move import MotionState, plan_stop
import numpy as np
import pytest
from support.constants import CONFIG, CONFIG_VALUES, NS, PAPER_LIMITS
from support.hosts import goal_cuts, leftovers, Network, unavailable
from support.nodes import LiftNodeProcess, report

UNAVAILABLE = unavailable()
pytestmark = pytest.mark.skipif(bool(UNAVAILABLE), reason=UNAVAILABLE or 'available')
LONG = pytest.mark.skipif(not os.environ.get('LIFT_NETWORK_LONG'),
                          reason='long network fault: set LIFT_NETWORK_LONG=1 '
                                 '(or run bench/bench_network.py)')
NODE = '/bank/lift'
FLOOR_HEIGHT = dict(zip(CONFIG_VALUES['floor_names'], CONFIG_VALUES['floor_heights']))
START = FLOOR_HEIGHT[CONFIG_VALUES['initial_floor']]
RETRY_TIMEOUT_S = 3.0  # docs/node.md's retry rule: no answer in 3 s, send again ...
TRIES = 6  # ... up to 6 sends
CALLS = 5
SUCCEEDED, ABORTED = 4, 6  # action_msgs/GoalStatus
CAR_CUT_S = 2.0  # s the measured car's host is cut off (4 measurement_timeouts)
MEASURED = '/car/joint_states'
# s: what may pass, beyond measurement_timeout and the node's check period, between the last
# joint state heard on the lift's host and the fault there (two processes on a busy machine).
SCHEDULING_S = 0.25
# ns: how late after a motion's end its first set-point at rest may come: the stream's tick
# on a busy machine (seen: 45 ms between set-points of the 100 Hz stream).
STOP_SLACK_NS = 100_000_000


def start_node(network, tmp_path, name='lift', **params):
    """Start the lift node in the lift host (its clients wait for it themselves)."""
    return LiftNodeProcess(name, '/bank', params, network['lift'].env['ROS_DOMAIN_ID'],
                           tmp_path, config=CONFIG,
                           command_prefix=network['lift'].command([]))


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


def plan_calls(network, percent, calls=CALLS):
    """Run a retrying plan client on the far host under ``percent`` % loss; return its calls."""
    network.set_loss(percent)
    client = network['far'].client('plan', NODE, '--calls', calls, '--timeout',
                                   RETRY_TIMEOUT_S, '--tries', TRIES, '--linger',
                                   RETRY_TIMEOUT_S)
    return client.result(timeout=120.0 + calls * RETRY_TIMEOUT_S * TRIES)['calls']


def check_plan_calls(capsys, calls, label):
    """Assert every call answered exactly, none twice differently; report tries, latency."""
    for call in calls:
        assert call['latency_s'] is not None, f'{call} not answered in {TRIES} tries'
        assert call['problems'] == [''] * call['answers'], call
        assert call['distinct'] == 1, f'answered twice with different content: {call}'
    latencies = np.array([call['latency_s'] for call in calls])
    tries = [call['tries'] for call in calls]
    report(capsys, f'{label}: {len(calls)} of {len(calls)} calls answered exactly; tries '
           f'{tries} (answers {[c["answers"] for c in calls]}); latency p50 '
           f'{np.percentile(latencies, 50) * 1e3:.0f} ms, max {latencies.max() * 1e3:.0f} ms')


@pytest.mark.parametrize('percent', [20, pytest.param(5, marks=LONG),
                                     pytest.param(50, marks=LONG)])
def test_plan_calls_under_loss(network, lift, capsys, percent):
    """Every call of a retrying client is answered exactly under random loss."""
    check_plan_calls(capsys, plan_calls(network, percent), f'{percent} % loss')


def test_static_peers_discovery(ros_domain_id, tmp_path, capsys):
    """With ROS_STATIC_PEERS (no multicast discovery) the far host is served as well."""
    with Network(ros_domain_id, discovery='static') as network:
        assert network['far'].env['ROS_STATIC_PEERS'] == network['lift'].address
        node = start_node(network, tmp_path)
        check_plan_calls(capsys, plan_calls(network, 0, calls=3), 'static peers')
        node.stop().assert_clean(node.fqn)
    assert leftovers(network.tag) == []


def goal_through_partitions(network, capsys, cut_s):
    """Send a goal to '5' from the far host; cut the network mid-journey and over its end."""
    floor = '5'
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


@pytest.mark.parametrize('cut_s', [2.0, pytest.param(10.0, marks=LONG)])
def test_goal_through_partitions(network, lift, capsys, cut_s):
    """A goal's exact result reaches the far client across partitions; feedback resumes."""
    goal_through_partitions(network, capsys, cut_s)


def test_measured_car_cut_off(network, tmp_path, capsys):
    """The car's host cut off mid-journey: fault within the watchdog, the reference stops."""
    timeout_s = CONFIG_VALUES['measurement_timeout']
    car = network['far'].client('car', NODE, '--topic', MEASURED, '--start', START)
    car.wait_event('ready')
    node = start_node(network, tmp_path, measured_joint_states=MEASURED)
    observer = network['lift'].client('observe', NODE, '--topic', MEASURED, '--duration',
                                      40.0)
    observer.wait_event('ready')
    client = network['far'].client('goal', NODE, '--floors', '5', '3', '--timeout',
                                   RETRY_TIMEOUT_S, '--result-timeout', 30.0)
    accepted = client.wait_event('accepted')
    time.sleep(max(accepted + 2.0 - time.monotonic(), 0))
    network.partition()
    cut = time.monotonic()
    time.sleep(CAR_CUT_S)
    network.heal()
    goals = client.result(timeout=90.0)['goals']
    car.stop()
    observer.process.send_signal(2)
    seen = observer.result(timeout=30.0)
    node.stop().assert_clean(node.fqn)
    states = seen['car_state']
    faults = [(t, fault) for t, fault, _ in states if fault and t > cut]
    assert faults, 'no fault after the cut'
    fault_at, fault = faults[0]
    heard = [t for t in seen['joint_states'] if t < fault_at]
    silence = fault_at - heard[-1]
    assert 'no measured state' in fault, fault
    assert silence <= timeout_s + CAR_STATE_CHECK_NS / NS + SCHEDULING_S, silence
    moving = [r[4] for r in seen['reference'] if cut - 0.1 < r[0] < cut]
    assert moving and abs(moving[-1]) > 0.5, 'the car was not moving at the cut'
    # The stop: the first motion the reference follows after the fault; from its first
    # set-point on it is plan_stop's shortest stop, to rest at the stopping position.
    after = [r for r in seen['reference'] if r[0] > fault_at]
    stop = [r for r in after if r[1] == after[0][1]]
    _, _, first_ns, position, velocity, acceleration, _ = stop[0]
    expected = plan_stop(MotionState(position, velocity, acceleration), PAPER_LIMITS)
    rest = next(r for r in stop if r[4] == 0.0)
    # The first set-point at rest: by the stop's planned end and the stream's next tick.
    assert rest[2] - first_ns <= round(expected.duration * NS) + STOP_SLACK_NS
    assert rest[3] == pytest.approx(expected.end_position, abs=1e-9)
    first, second = goals
    assert first['result']['status'] == ABORTED and not first['result']['success']
    assert 'no measured state' in first['result']['message'], first
    assert (second['result']['status'], second['result']['floor'],
            second['result']['position']) == (SUCCEEDED, '3', FLOOR_HEIGHT['3']), second
    report(capsys, f'car cut off at {abs(moving[-1]):.2f} m/s: fault {fault_at - cut:.3f} s '
           f'after the cut, {silence:.3f} s after the last joint state heard (timeout '
           f'{timeout_s:g} s); the stop at rest {rest[0] - fault_at:.2f} s after the fault '
           f'(planned {expected.duration:.2f} s), at {rest[3]:.4f} m; '
           f'next goal succeeded in {second["done_at"] - second["accepted_at"]:.2f} s')
