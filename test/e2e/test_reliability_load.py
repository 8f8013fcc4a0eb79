"""Reliability under load: many client processes call ``~/plan_journey`` at once while it streams.

One node (``/rel_load/lift_kinematics``) for the module. The client processes are
``test/support/load_clients.py client`` (each its own rclpy context and DDS participant);
each checks every answer against the library exactly and reports its latencies. This
process watches ``~/reference`` meanwhile and the node's memory from
``/proc/<pid>/status``. Figures are printed (``[measure]`` lines, shown with or without
``-s``); the assertions are generous bounds on ratios and counts, never on absolute latency.
"""


from pathlib import Path
import signal
import time

from lift_kinematics.plan.journey import LiftLimits, plan_journey
from lift_kinematics_interfaces.msg import Journey as JourneyMsg
from lift_kinematics_interfaces.msg import LiftReference
from lift_kinematics_interfaces.srv import PlanJourney
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from support.constants import CONFIG_VALUES as CONFIG
from support import load_clients
from support.nodes import report


# 8 client processes x 100 calls of 1,000-sample journeys, two equal rounds. rmw_fastrtps
# delivers every response to every client, so a call costs about N times more with N clients:
# 8 x 100 takes about 30 s a round here (8 x 200, the benchmark's default, about 55 s).
CLIENTS = 8
CALLS = 100
SAMPLES = 1000
# The clients run at nice 10: on 2 cores, 8 load generators that each also receive and drop
# every other client's response would otherwise take the CPU from the node under test (its
# starvation is the subject of test_reliability_faults.py).
CLIENT_NICE = 10
ROUND_TIMEOUT_S = 300.0
STREAM_QOS = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
JOURNEY_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
MIB = 1024  # KiB
# Second-round growth allowed when the first round grew little (allocator noise, DDS pools).
RSS_GROWTH_ALLOWANCE_KIB = 16 * MIB


@pytest.fixture(scope='module')
def lift(start_lift_node):
    """Start the node under load."""
    return start_lift_node('lift_kinematics', namespace='/rel_load', floors=False)


@pytest.fixture(scope='module')
def plan(ros_probe, lift):
    """Return a function that sends one ~/plan_journey request (keyword fields) and answers."""
    client = ros_probe.plan_client(lift.topic('plan_journey'))
    return lambda **fields: ros_probe.call(client, PlanJourney.Request(**fields))


def assert_paper_example_answers(plan):
    """Assert a known request still gets the library's exact answer."""
    response = plan(distance=8.0, sample_period=0.01, **load_clients.LOAD_LIMITS)
    journey = plan_journey(8.0, LiftLimits(**load_clients.LOAD_LIMITS))
    expected = journey.sample_uniform(0.01)
    assert response.success, response.message
    assert load_clients.answer_problem(response, journey, expected) == ''


# ---------------------------------------------------------------- the sample cap
def test_huge_response_refused_before_memory_is_spent(lift, plan, capsys):
    """Requests for 4e14, 4e7 and 6e6 samples are refused by max_samples; peak RSS stays put.

    The peak (VmHWM) would show even a transient allocation: 4e7 samples are 320 MB an array.
    Then the cap's edge: exactly max_samples samples are served, one more is refused.
    """
    limits = LiftLimits(**load_clients.LOAD_LIMITS)
    before = load_clients.memory_kib(lift.process.pid)
    for distance, period in ((1e6, 1e-9), (1e3, 1e-5), (8.0, 1e-6)):
        count = plan_journey(distance, limits).sample_count(period)
        response = plan(distance=distance, sample_period=period, start=True,
                        **load_clients.LOAD_LIMITS)
        assert not response.success and response.journey_id == 0
        assert len(response.time) == 0
        words = ['max_samples', str(CONFIG['max_samples']), repr(period), 'samples']
        if count < 10 ** 12:  # the message writes larger counts in e-notation
            words.append(str(count))
        for word in words:
            assert word in response.message, response.message
    after = load_clients.memory_kib(lift.process.pid)
    report(capsys, f'node memory before / after 3 oversized requests: {before} / {after} KiB')
    assert after['VmHWM'] - before['VmHWM'] < RSS_GROWTH_ALLOWANCE_KIB

    journey = plan_journey(8.0, limits)
    at_cap = load_clients.period_for(journey, CONFIG['max_samples'])
    over_cap = load_clients.period_for(journey, CONFIG['max_samples'] + 1)
    response = plan(distance=8.0, sample_period=at_cap, **load_clients.LOAD_LIMITS)
    assert load_clients.answer_problem(response, journey, journey.sample_uniform(at_cap)) == ''
    refused = plan(distance=8.0, sample_period=over_cap, **load_clients.LOAD_LIMITS)
    assert not refused.success and str(CONFIG['max_samples'] + 1) in refused.message


# ---------------------------------------------------------------- no answer lost
# Calls one client keeps in flight at once: five times the request history of rclpy's
# default service QoS (keep last 10), which answered 13 of a burst of 30 here.
BURST = 50
# Calls the node answers while a stalled client waits for its own answer: more than the
# response history of that default (10).
CALLS_WHILE_STALLED = 30
CONFIG_LIMITS = {name: CONFIG[name] for name in load_clients.LOAD_LIMITS}  # the ratings


def test_burst_of_calls_beyond_a_history_depth_all_answered(ros_probe, lift, capsys):
    """One client process sends 50 requests at once: every one is answered, exactly."""
    (summary,), _ = load_clients.run_clients(lift.fqn, ros_probe.spin_for, 1, BURST,
                                             timeout=30.0, concurrent=BURST)
    _, latency = load_clients.latency_figures([summary])
    report(capsys, f'a burst of {BURST} calls from one client: {summary["answered"]} answered, '
                   f'{summary["lost"]} lost; latency {latency}')
    assert summary['failures'] == [] and summary['answered'] == BURST


@pytest.mark.parametrize('room', [(-4.0, 36.0), (0.0, 3.0), (-2.0, 0.0), (-0.3, 0.3)])
def test_load_distances_fit_the_room_the_car_has(room):
    """Every drawn distance keeps the car in its shaft; with room both ways, both signs."""
    distances = [load_clients.load_distance(seed, i, room) for seed in range(4)
                 for i in range(300)]
    low, high = room
    fits = [low <= d <= high and abs(d) >= load_clients.SHORTEST_LOAD_M for d in distances]
    if max(-low, high) < load_clients.SHORTEST_LOAD_M:  # no journey fits: the longer side
        assert {d > 0 for d in distances} == {high >= -low}
        return
    assert all(fits), [d for d, fit in zip(distances, fits) if not fit][:5]
    both = min(-low, high) >= load_clients.SHORTEST_LOAD_M
    assert {d > 0 for d in distances} == ({True, False} if both else {high > -low})
    span = high if both or high > -low else -low  # the longest journey the room allows
    grid = min(400, int((span - load_clients.SHORTEST_LOAD_M) / 0.05))  # steps of 5 cm
    assert len({round(abs(d), 9) for d in distances}) >= grid // 2  # spread, not piled up


def test_load_in_the_shipped_building_gets_no_refusal(ros_probe, start_lift_node, capsys):
    """The load clients in the config's building draw journeys that fit: none is refused.

    (bench/load_test.py against the default node counted 1,986 of 4,800 shaft refusals as
    wrong answers when its distances ignored the shaft.)
    """
    lift = start_lift_node('lift_kinematics', namespace='/rel_load_building')
    summaries, _ = load_clients.run_clients(lift.fqn, ros_probe.spin_for, 2, 60, timeout=30.0)
    report(capsys, f'2 clients x 60 calls in the shipped building: '
                   f'{sum(s["answered"] for s in summaries)} answered, '
                   f'{sum(len(s["failures"]) for s in summaries)} failures')
    for summary in summaries:
        assert summary['failures'] == [] and summary['answered'] == 60


def test_a_refusal_outside_the_shaft_is_the_right_answer():
    """answer_problem: refusing a journey that leaves the shaft is right, planning it wrong."""
    journey = plan_journey(8.0, LiftLimits(**load_clients.LOAD_LIMITS))
    expected = journey.sample_uniform(0.01)
    refused = PlanJourney.Response(success=False, message='leaves the shaft')
    assert load_clients.answer_problem(refused, journey, expected, fits=False) == ''
    assert load_clients.answer_problem(refused, journey, expected) == 'refused: leaves the shaft'
    planned = PlanJourney.Response(success=True, condition=journey.condition,
                                   journey_time=journey.duration)
    assert load_clients.answer_problem(planned, journey, expected, fits=False) == (
        'planned a journey that leaves the shaft')


def wait_stopped(pid, spin, timeout=30.0):
    """Wait until process ``pid`` is stopped (state T in /proc); False on timeout."""
    deadline = time.monotonic() + timeout
    while Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()[0] != 'T':
        if time.monotonic() > deadline:
            return False
        spin(0.01)
    return True


def test_client_stalled_before_its_answer_still_gets_it(ros_probe, start_lift_node, capsys):
    """A client stopped between its request and its answer gets the answer when it resumes.

    The node is stopped (SIGSTOP) while the client sends, then the client is stopped and the
    node resumed: the answer goes out to a client that cannot take it. The node then answers
    30 calls of this process. Fast DDS sends every response of a service to every client's
    reader, so those 30 are queued for the stopped client too; a response writer that keeps
    the last 10 (the default) drops the stopped client's own answer, unacknowledged, for
    good. A client descheduled on a loaded machine is the same case.
    """
    lift = start_lift_node('lift_kinematics', namespace='/rel_load_stall')
    # 1,000 samples, 40 kB an answer: 30 of them fill Fast DDS's shared-memory segment
    # (512 kB) twice over, so a dropped answer's buffer is reused, not read late by luck.
    period = load_clients.period_for(plan_journey(8.0, LiftLimits(**CONFIG_LIMITS)), SAMPLES)
    client = ros_probe.plan_client(lift.topic('plan_journey'))
    group = load_clients.ClientGroup(lift.fqn, 1, 1, timeout=30.0, announce_first_send=True)
    (stalled,) = group.processes
    answered = 0
    try:
        group.wait_ready(ros_probe.spin_for)
        lift.send_signal(signal.SIGSTOP)
        group.go()
        assert load_clients.wait_for_line(stalled, 'sent', ros_probe.spin_for, 30.0), \
            load_clients.stderr_of(stalled)
        stalled.send_signal(signal.SIGSTOP)
        assert wait_stopped(stalled.pid, ros_probe.spin_for)
        lift.send_signal(signal.SIGCONT)
        for _ in range(CALLS_WHILE_STALLED):
            answered += ros_probe.call(client, PlanJourney.Request(
                distance=8.0, sample_period=period)).success
        stalled.send_signal(signal.SIGCONT)
        (summary,) = group.wait_done(ros_probe.spin_for)
    finally:
        lift.send_signal(signal.SIGCONT)
        group.close()
    report(capsys, f'a client stopped before its answer, {answered} other calls answered '
                   f'meanwhile: its answer {"arrived" if summary["answered"] else "was lost"}')
    assert answered == CALLS_WHILE_STALLED
    assert summary['failures'] == [] and summary['answered'] == 1


# ---------------------------------------------------------------- many clients at once
def run_round(ros_probe, lift, references):
    """Run one round of CLIENTS x CALLS calls; return (summaries, messages during the round)."""
    first = []
    summaries, _ = load_clients.run_clients(
        lift.fqn, ros_probe.spin_for, CLIENTS, CALLS, on_go=lambda: first.append(len(references)),
        samples=SAMPLES, timeout=ROUND_TIMEOUT_S, nice=CLIENT_NICE)
    return summaries, first[0], len(references)


def test_concurrent_clients_all_answered_while_streaming(ros_probe, lift, plan, capsys):
    """Two equal rounds of 8 client processes x 100 calls while a journey streams at 100 Hz.

    Every call is answered, exactly as the library computes it; the stream keeps its rate
    and follows the closed form; the node's memory does not keep growing: the second round
    adds much less than the first (or under 16 MiB).
    """
    references = ros_probe.subscribe(LiftReference, lift.topic('reference'), STREAM_QOS)
    journeys = ros_probe.subscribe(JourneyMsg, lift.topic('journey'), JOURNEY_QOS)
    ros_probe.wait_for_publisher(references, 10)
    # A long journey (150 m, about 63 s), so the stream moves while the clients call.
    started = plan(distance=150.0, start=True, **load_clients.LOAD_LIMITS)
    assert started.success, started.message
    ros_probe.wait_for_publisher(journeys, 1)

    memory = [load_clients.memory_kib(lift.process.pid)]
    rounds = []
    for _ in range(2):
        summaries, first, last = run_round(ros_probe, lift, references)
        memory.append(load_clients.memory_kib(lift.process.pid))
        rounds.append((summaries, first, last))
    for inbox in (references, journeys):
        inbox.close()

    for number, (summaries, first, last) in enumerate(rounds, 1):
        _, latency = load_clients.latency_figures(summaries)
        stamps = [load_clients.stamp_ns(m.header.stamp) for m in references.messages[first:last]]
        stream = load_clients.stream_figures(stamps, references.received[first:last])
        report(capsys, f'round {number}: {CLIENTS} processes x {CALLS} calls of {SAMPLES} '
                       f'samples: latency {latency}')
        report(capsys, f'round {number}: stream during the calls: {stream["text"]}')
        failures = [f for summary in summaries for f in summary['failures']]
        assert failures == [], failures[:5]
        assert [s['answered'] for s in summaries] == [CALLS] * CLIENTS
        assert stream['rate'] > 0.5 * CONFIG['publish_rate'], stream['text']
        assert stream['worst_gap'] < 1.0, stream['text']
    grown = [memory[1]['VmRSS'] - memory[0]['VmRSS'], memory[2]['VmRSS'] - memory[1]['VmRSS']]
    report(capsys, 'node VmRSS before / after round 1 / after round 2: ' + ' / '.join(
        f"{m['VmRSS'] / MIB:.1f}" for m in memory) + f' MiB (growth {grown[0] / MIB:+.1f}, '
        f'{grown[1] / MIB:+.1f} MiB; peak {memory[2]["VmHWM"] / MIB:.1f} MiB)')
    assert grown[1] < 0.5 * grown[0] or grown[1] < RSS_GROWTH_ALLOWANCE_KIB

    moving = [m for m in references.messages if m.journey_id == started.journey_id]
    assert len(moving) > 1000
    assert load_clients.reference_problems(moving, journeys.messages) == []
    assert_paper_example_answers(plan)
