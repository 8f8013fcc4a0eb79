"""Tests of ``lift_kinematics_node``: real node processes, real DDS on loopback (conftest.py).

Each group of tests has its own node process, so no group depends on another's journeys:
service and parameters (``/test_service``), one recorded stream of two chained journeys
(``/test_stream``), a second lift beside the first (``/bank_2/car_b``), sim time
(``/test_sim``), signals and bad start-up parameters. Streams are checked against the library's
closed form at exactly each message's ``time_from_start``; the paper's printed numbers are the
independent reference for the worked example. The figures these tests once printed (service
latency, stream timing) are bench/bench_node.py's.
"""

from dataclasses import dataclass
import math
import re
import signal
import time

from lift_kinematics import LiftLimits, plan_journey
from lift_kinematics.ros.node import JOURNEY_QOS, PARAMETERS, REFERENCE_QOS
from lift_kinematics_interfaces.msg import Journey as JourneyMsg
from lift_kinematics_interfaces.msg import LiftReference
import numpy as np
import pytest
from std_msgs.msg import Float64
from support.sim_clock import SimClock
from support.constants import CONFIG_VALUES as CONFIG, INITIAL_POSITION
from support.load_clients import stamp_ns
from support.constants import NS
from support.planner import journey_of, Planner, STREAM_QOS

# Peters, section 3.3: d = 8 m, v = 2.5 m/s, a = 1 m/s^2, j = 2 m/s^3 (as printed).
PAPER_LIMITS = {'max_velocity': 2.5, 'max_acceleration': 1.0, 'max_jerk': 2.0}
PAPER_DISTANCE = 8.0
PAPER_SWITCH_TIMES = (0.5, 2.5, 3.0, 3.2, 3.7, 5.7, 6.2)
PAPER_JOURNEY_TIME = 6.2
CLOSED_FORM_ATOL = 1e-12
# Where a car with no floors rests at start-up: start_position's default.
NO_FLOORS_POSITION = PARAMETERS['start_position'].default


def assert_follows_closed_form(references, announced):
    """Assert each LiftReference is the closed form of ``announced`` at its time_from_start.

    Also asserts stamp - time_from_start is exactly the announced journey start.
    """
    assert references, 'no reference messages of this journey'
    journey = journey_of(announced)
    start = stamp_ns(announced.header.stamp)
    t_ns = np.array([stamp_ns(m.time_from_start) for m in references])
    stamps = np.array([stamp_ns(m.header.stamp) for m in references])
    np.testing.assert_array_equal(stamps - t_ns, start)
    expected = journey.sample(t_ns * 1e-9)
    got = np.array([[m.jerk, m.acceleration, m.velocity, m.distance, m.position]
                    for m in references]).T
    want = np.array([expected.jerk, expected.acceleration, expected.velocity,
                     expected.position, announced.start_position + expected.position])
    for row, name in enumerate(('jerk', 'acceleration', 'velocity', 'distance', 'position')):
        np.testing.assert_allclose(got[row], want[row], rtol=0, atol=CLOSED_FORM_ATOL,
                                   err_msg=name)


def assert_at_rest(message, position):
    """Assert a LiftReference shows the car at rest at ``position`` (m)."""
    assert (message.jerk, message.acceleration, message.velocity) == (0.0, 0.0, 0.0)
    assert message.position == pytest.approx(position, abs=CLOSED_FORM_ATOL)


# ---------------------------------------------------------------- service and parameters
@pytest.fixture(scope='module')
def real_time_nodes(ros_probe, start_lift_node):
    """Start the module's long-lived real-time nodes at once (their start-ups overlap).

    ``lift``: the service and parameter tests' (no floors: any distance; it never moves);
    ``car_b``: a second lift under another name and namespace, with its own parameters;
    ``whole``: whole numbers for float parameters at start-up. Each runs to the module's end.
    """
    nodes = {
        'lift': start_lift_node('lift_kinematics', namespace='/test_service', floors=False,
                                wait=False),
        'car_b': start_lift_node('car_b', namespace='/bank_2', params={
            'initial_floor': '', 'start_position': 12.5, 'max_velocity': 1.6,
            'frame_id': 'shaft_b'}, wait=False),
        'whole': start_lift_node('lift_whole', namespace='/test_whole', params={
            'max_velocity': 2, 'max_jerk': 2, 'publish_rate': 50, 'start_position': -4},
            floors=False, wait=False),
    }
    return {name: node.wait_ready(ros_probe) for name, node in nodes.items()}


@pytest.fixture(scope='module')
def lift(real_time_nodes):
    """Return the node of the service and parameter tests (see :func:`real_time_nodes`)."""
    return real_time_nodes['lift']


@pytest.fixture(scope='module')
def plan(ros_probe, lift):
    """Return a :class:`Planner` for ``lift``."""
    return Planner(ros_probe, lift)


def test_paper_example_through_service(plan):
    """Section 3.3's worked example: the printed switch times, and the library's samples."""
    response = plan(distance=PAPER_DISTANCE, sample_period=0.01, **PAPER_LIMITS)
    assert response.success, response.message
    assert response.condition == 'A'
    np.testing.assert_allclose(response.switch_times, PAPER_SWITCH_TIMES, rtol=0, atol=1e-12)
    assert response.journey_time == pytest.approx(PAPER_JOURNEY_TIME, abs=1e-12)
    assert response.peak_velocity == pytest.approx(2.5, abs=1e-12)
    assert response.peak_acceleration == pytest.approx(1.0, abs=1e-12)
    assert response.journey_id == 0
    # Plan-only: no start time; planned from where the car rests (the initial floor).
    assert stamp_ns(response.start_time) == 0
    assert response.start_position == INITIAL_POSITION

    journey = plan_journey(PAPER_DISTANCE, LiftLimits(**PAPER_LIMITS))
    np.testing.assert_array_equal(response.switch_times, journey.switch_times)
    expected = journey.sample_uniform(0.01)
    for field in ('time', 'jerk', 'acceleration', 'velocity', 'position'):
        np.testing.assert_array_equal(getattr(response, field), getattr(expected, field),
                                      err_msg=field)
    assert len(response.time) == 621  # 0, 0.01, ..., 6.2 s
    assert response.time[-1] == response.journey_time
    assert response.position[-1] == PAPER_DISTANCE


def test_zero_request_fields_use_parameters(plan):
    """Limits of 0 take the car's ratings and a period of 0 the parameter (config YAML)."""
    explicit = plan(distance=PAPER_DISTANCE, sample_period=CONFIG['sample_period'],
                    max_velocity=CONFIG['max_velocity'],
                    max_acceleration=CONFIG['max_acceleration'], max_jerk=CONFIG['max_jerk'])
    defaulted = plan(distance=PAPER_DISTANCE)
    assert explicit.success and defaulted.success, (explicit.message, defaulted.message)
    for field in ('switch_times', 'time', 'jerk', 'acceleration', 'velocity', 'position'):
        np.testing.assert_array_equal(getattr(defaulted, field), getattr(explicit, field))


@pytest.mark.parametrize('name', ['max_velocity', 'max_acceleration', 'max_jerk'])
def test_request_below_a_rating_is_planned_with_it(plan, name):
    """A request may ask for less than a rating: the plan uses exactly what it asked for."""
    asked = CONFIG[name] * 0.5
    response = plan(distance=PAPER_DISTANCE, **{name: asked})
    assert response.success, response.message
    limits = LiftLimits(**dict(PAPER_LIMITS, **{name: asked}))
    expected = plan_journey(PAPER_DISTANCE, limits)
    assert (response.journey_time, response.peak_velocity) == \
        (expected.duration, expected.peak_velocity)
    np.testing.assert_array_equal(response.switch_times, expected.switch_times)


@pytest.mark.parametrize('name', ['max_velocity', 'max_acceleration', 'max_jerk'])
@pytest.mark.parametrize('above', ['one-ulp', 'double'])
def test_request_above_a_rating_is_refused_naming_it(plan, name, above):
    """A request above a rating (even one float step) is refused naming the rating."""
    rating = CONFIG[name]
    asked = float(np.nextafter(rating, math.inf)) if above == 'one-ulp' else 2.0 * rating
    response = plan(distance=PAPER_DISTANCE, start=True, **{name: asked})
    assert not response.success and response.journey_id == 0
    for word in (name, repr(asked), 'rating', repr(rating)):
        assert word in response.message, response.message
    assert len(response.time) == 0
    assert plan(distance=PAPER_DISTANCE, **{name: rating}).success  # the rating itself: fine


def test_downward_journey_mirrors_upward(plan):
    """A journey of -d is the upward one with every signed quantity negated."""
    up, down = plan(distance=PAPER_DISTANCE), plan(distance=-PAPER_DISTANCE)
    assert up.success and down.success, (up.message, down.message)
    np.testing.assert_array_equal(down.time, up.time)
    for field in ('jerk', 'acceleration', 'velocity', 'position'):
        np.testing.assert_array_equal(np.asarray(getattr(down, field)),
                                      -np.asarray(getattr(up, field)), err_msg=field)
    assert (down.peak_velocity, down.journey_time) == (up.peak_velocity, up.journey_time)


def test_zero_distance_is_a_journey_of_no_time(plan):
    """A journey of d = 0: condition C, journey time 0 and one sample, at t = 0."""
    response = plan(distance=0.0)
    assert response.success, response.message
    assert (response.condition, response.journey_time) == ('C', 0.0)
    assert list(response.time) == [0.0] and list(response.position) == [0.0]


def test_publishers_use_the_documented_qos(ros_probe, lift):
    """~/reference and ~/reference_velocity: reliable, volatile; ~/journey: transient local."""
    for topic, qos in (('reference', REFERENCE_QOS), ('reference_velocity', REFERENCE_QOS),
                       ('journey', JOURNEY_QOS)):
        assert ros_probe.spin_until(
            lambda: ros_probe.node.get_publishers_info_by_topic(lift.topic(topic)), 10.0)
        (info,) = ros_probe.node.get_publishers_info_by_topic(lift.topic(topic))
        assert (info.qos_profile.reliability, info.qos_profile.durability) == \
            (qos.reliability, qos.durability), topic


BAD_REQUESTS = [
    ({'distance': math.nan}, ['distance', 'nan']),
    ({'distance': math.inf}, ['distance', 'inf']),
    ({'distance': -math.inf}, ['distance', '-inf']),
    ({'max_velocity': -2.5}, ['max_velocity', '-2.5']),
    ({'max_acceleration': math.nan}, ['max_acceleration', 'nan']),
    ({'max_jerk': math.inf}, ['max_jerk', 'inf']),
    ({'max_jerk': -1e-3}, ['max_jerk', '-0.001']),
    ({'sample_period': -0.01}, ['sample_period', '-0.01']),
    ({'sample_period': math.nan}, ['sample_period', 'nan']),
    ({'sample_period': math.inf}, ['sample_period', 'inf']),
]


@pytest.mark.parametrize('fields, words', BAD_REQUESTS,
                         ids=[next(iter(f.items())).__repr__() for f, _ in BAD_REQUESTS])
def test_bad_request_refused(plan, fields, words):
    """A bad field gets success false and a message naming the field and the value."""
    request = {'distance': PAPER_DISTANCE, 'start': True, **fields}
    response = plan(**request)
    assert not response.success
    assert response.journey_id == 0
    for word in words:
        assert word in response.message, response.message
    assert len(response.time) == 0
    assert plan(distance=1.0).success  # still serving


def test_sample_count_over_cap_refused_before_sampling(plan):
    """Too many samples is refused with the count and the cap, and nothing starts."""
    period = 1e-6
    count = plan_journey(PAPER_DISTANCE, LiftLimits(**PAPER_LIMITS)).sample_count(period)
    response = plan(distance=PAPER_DISTANCE, sample_period=period, start=True)
    assert not response.success
    assert response.journey_id == 0
    for word in (str(count), 'max_samples', str(CONFIG['max_samples']), repr(period)):
        assert word in response.message, response.message
    assert plan(distance=1.0).success


def test_a_refused_plan_gives_the_cars_real_start_position(ros_probe, real_time_nodes):
    """car_b rests at 12.5 m: its refusal says where a journey would have started."""
    response = Planner(ros_probe, real_time_nodes['car_b'])(distance=math.nan)
    assert not response.success and 'distance' in response.message, response.message
    assert response.start_position == 12.5


def test_refused_requests_start_nothing(ros_probe, lift, plan):
    """After the refused starts above, the lift still streams journey 0 (at rest)."""
    plan(distance=math.nan, start=True)
    inbox = ros_probe.subscribe(LiftReference, lift.topic('reference'), STREAM_QOS)
    ros_probe.wait_for_publisher(inbox, 5)
    inbox.close()
    assert {m.journey_id for m in inbox.messages} == {0}
    assert_at_rest(inbox.messages[-1], NO_FLOORS_POSITION)


BAD_PARAMETERS = [
    ('max_velocity', 0.0), ('max_velocity', -1.0), ('max_velocity', 0), ('max_velocity', 101),
    ('max_velocity', 'fast'), ('max_velocity', True),
    ('max_acceleration', math.nan), ('max_acceleration', 0.0), ('max_jerk', math.inf),
    ('max_jerk', -2.0), ('publish_rate', 0.0), ('publish_rate', 0.5), ('publish_rate', 5000.0),
    ('publish_rate', math.nan), ('sample_period', 0.0), ('sample_period', -0.01),
    ('max_samples', 0), ('max_samples', 10 ** 9), ('max_samples', 2.5),
    ('start_position', math.nan), ('start_position', -math.inf), ('start_position', 'top'),
    ('frame_id', ''), ('frame_id', 7),
]


@pytest.mark.parametrize('name, value', BAD_PARAMETERS,
                         ids=[f'{n}={v!r}' for n, v in BAD_PARAMETERS])
def test_bad_parameter_refused(ros_probe, lift, plan, name, value):
    """set_parameters with a bad value is refused with a reason; the value stays."""
    before = ros_probe.get_parameters(lift.fqn, name)
    (result,) = ros_probe.set_parameters(lift.fqn, **{name: value})
    assert not result.successful
    assert name in result.reason or 'type' in result.reason, result.reason
    assert ros_probe.get_parameters(lift.fqn, name) == before
    assert plan(distance=1.0).success


def test_good_parameter_applies_to_next_plan(ros_probe, lift, plan):
    """A new rating (commissioning) binds the next plans: 0 means it, above it is refused."""
    try:
        (result,) = ros_probe.set_parameters(lift.fqn, max_velocity=2.0)
        assert result.successful, result.reason
        response = plan(distance=PAPER_DISTANCE)
        expected = plan_journey(PAPER_DISTANCE, LiftLimits(2.0, 1.0, 2.0))
        assert response.peak_velocity == pytest.approx(2.0, abs=1e-12)
        assert response.journey_time == pytest.approx(expected.duration, abs=1e-12)
        refused = plan(distance=PAPER_DISTANCE, max_velocity=CONFIG['max_velocity'])
        assert not refused.success and 'rating' in refused.message, refused.message
        assert 'max_velocity 2.5 m/s' in refused.message and '2.0 m/s' in refused.message
    finally:
        ros_probe.set_parameters(lift.fqn, max_velocity=CONFIG['max_velocity'])


@pytest.mark.parametrize('name, value', [
    ('max_velocity', 2), ('max_acceleration', 1), ('publish_rate', 50), ('start_position', -4),
    ('sample_period', 1)], ids=lambda value: repr(value))
def test_whole_number_for_a_float_parameter_is_set_as_a_double(ros_probe, lift, plan, name,
                                                               value):
    """set_parameters with an INTEGER for a double parameter: stored as that double."""
    before = ros_probe.get_parameters(lift.fqn, name)[name]
    try:
        (result,) = ros_probe.set_parameters(lift.fqn, **{name: value})
        assert result.successful, result.reason
        got = ros_probe.get_parameters(lift.fqn, name)[name]
        assert type(got) is float and got == float(value)
        if name == 'max_velocity':
            assert plan(distance=PAPER_DISTANCE).peak_velocity == 2.0
    finally:
        ros_probe.set_parameters(lift.fqn, **{name: before})


BAD_STARTS = {
    'negative': ({'max_velocity': -1.0}, ['max_velocity', 'range']),
    'integer-out-of-range': ({'max_velocity': 101}, ['max_velocity', 'range']),
    'empty-frame': ({'frame_id': ''}, ['frame_id', 'empty']),
}


@pytest.fixture(scope='module')
def bad_starts(start_lift_node):
    """Start a node for every BAD_STARTS case at once (their start-ups overlap)."""
    return {case: start_lift_node(f'lift_bad_start_{case.replace("-", "_")}',
                                  namespace='/test_bad', params=params, wait=False)
            for case, (params, _) in BAD_STARTS.items()}


@pytest.mark.parametrize('case', BAD_STARTS)
def test_bad_startup_parameter_exits_with_message(bad_starts, case):
    """A refused override at start-up: exit status 1 and a clear message, no traceback."""
    result = bad_starts[case].wait_exit()
    assert result.returncode == 1, result.stderr
    assert 'Traceback' not in result.stderr, result.stderr
    for word in BAD_STARTS[case][1]:
        assert word in result.stderr, result.stderr


def test_whole_numbers_accepted_at_startup(ros_probe, real_time_nodes):
    """``-p max_velocity:=2`` and other whole numbers for float parameters start the node.

    Each is stored as a double (get_parameters reads back floats) and used: the plan peaks
    at 2.0 m/s, the stream runs at 50 Hz from -4.0 m.
    """
    node = real_time_nodes['whole']
    values = ros_probe.get_parameters(node.fqn, 'max_velocity', 'max_jerk', 'publish_rate',
                                      'start_position')
    assert values == {'max_velocity': 2.0, 'max_jerk': 2.0, 'publish_rate': 50.0,
                      'start_position': -4.0}
    assert all(type(value) is float for value in values.values())
    response = Planner(ros_probe, node)(distance=PAPER_DISTANCE)
    assert response.success and response.peak_velocity == 2.0, response.message
    inbox = ros_probe.subscribe(LiftReference, node.topic('reference'), STREAM_QOS)
    ros_probe.wait_for_publisher(inbox, 10)
    inbox.close()
    assert_at_rest(inbox.messages[-1], -4.0)
    assert 0.015 < np.median(np.diff([stamp_ns(m.header.stamp)
                                      for m in inbox.messages]) * 1e-9) < 0.03


# ---------------------------------------------------------------- one recorded stream
@dataclass
class StreamRun:
    """What the stream fixture saw and got back (see :func:`stream`)."""

    references: object
    velocities: object
    journeys: object
    first: object
    refused_start: object
    refused_parameters: dict
    limit_change: object
    plan_while_streaming: object
    second: object


SECOND_DISTANCE = -0.4  # m: condition C, about 1.9 s at the paper's a and j
CHANGED_VELOCITY = 2.0  # m/s, set while the first journey streams
# publish_rate of the nodes under the test's sim clock: half the config's, so half the ticks
# (the clock's lockstep with the node costs per tick).
SIM_RATE_HZ = 50.0
SIM_PARAMS = {'use_sim_time': True, 'publish_rate': SIM_RATE_HZ}


@pytest.fixture(scope='module')
def stream(ros_probe, start_lift_node):
    """Record a node's stream over rest, journey 1 (the paper's) and journey 2 (chained).

    Under sim time, the test's clock driven in lockstep with the stream (sim_clock.py), so
    it runs as fast as the node and this process keep up; the stamps are the clock's. While
    journey 1 streams: a second start, a start_position and a frame_id change are tried (all
    must be refused), max_velocity is changed (for the next journey) and a plan-only
    request is made. The ~/journey subscription joins after journey 1 started.
    """
    node = start_lift_node('lift_kinematics', namespace='/test_stream',
                           params=SIM_PARAMS)
    plan = Planner(ros_probe, node)
    references = ros_probe.subscribe(LiftReference, node.topic('reference'), STREAM_QOS,
                                     with_info=True)
    velocities = ros_probe.subscribe(Float64, node.topic('reference_velocity'), STREAM_QOS,
                                     with_info=True)
    clock = SimClock(ros_probe, round(NS / SIM_RATE_HZ))

    def past_end(journey_id, duration):
        last = references.messages[-1]
        return (last.journey_id == journey_id
                and stamp_ns(last.time_from_start) * 1e-9 > duration + 0.3)

    try:
        clock.start(1000 * NS, references, velocities)
        clock.advance_until(lambda: len(references) >= 20, references)
        first = plan(distance=PAPER_DISTANCE, start=True)
        assert first.success, first.message
        journeys = ros_probe.subscribe(JourneyMsg, node.topic('journey'), JOURNEY_QOS)
        ros_probe.wait_for_publisher(journeys, 1)
        clock.advance_until(lambda: references.messages[-1].journey_id == 1 and stamp_ns(
            references.messages[-1].time_from_start) >= NS, references)  # 1 s into it
        refused_start = plan(distance=1.0, start=True)
        refused_parameters = {
            name: ros_probe.set_parameters(node.fqn, **{name: value})[0]
            for name, value in (('start_position', 3.0), ('frame_id', 'elsewhere'))}
        (limit_change,) = ros_probe.set_parameters(node.fqn, max_velocity=CHANGED_VELOCITY)
        plan_while_streaming = plan(distance=PAPER_DISTANCE)
        clock.advance_until(lambda: past_end(1, first.journey_time), references)
        second = plan(distance=SECOND_DISTANCE, start=True)
        assert second.success, second.message
        clock.advance_until(lambda: past_end(2, second.journey_time), references)
        ros_probe.wait_for_publisher(journeys, 2)
        ros_probe.spin_until(lambda: len(velocities) >= len(references))
    finally:
        clock.close()
    for inbox in (references, velocities, journeys):
        inbox.close()
    return StreamRun(references, velocities, journeys, first, refused_start,
                     refused_parameters, limit_change, plan_while_streaming, second)


def of_journey(run, journey_id):
    """Return the reference messages of one journey id."""
    return [m for m in run.references.messages if m.journey_id == journey_id]


def test_stream_before_any_journey_is_rest_at_start_position(stream):
    """Before the first journey: id 0, time_from_start 0, at rest at start_position."""
    before = of_journey(stream, 0)
    assert len(before) >= 20
    for message in before:
        assert stamp_ns(message.time_from_start) == 0
        assert message.distance == 0.0
        assert_at_rest(message, INITIAL_POSITION)
        assert message.header.frame_id == CONFIG['frame_id']


def test_journey_ids_and_announcements(stream):
    """Started journeys get ids 1, 2; ~/journey (transient local) reached a late joiner."""
    assert (stream.first.journey_id, stream.second.journey_id) == (1, 2)
    assert [m.journey_id for m in stream.journeys.messages] == [1, 2]
    first, second = stream.journeys.messages
    assert first.start_position == INITIAL_POSITION
    assert first.distance == PAPER_DISTANCE
    assert first.condition == 'A'
    assert (first.max_velocity, first.max_acceleration, first.max_jerk) == \
        tuple(PAPER_LIMITS.values())
    np.testing.assert_allclose(first.switch_times, PAPER_SWITCH_TIMES, rtol=0, atol=1e-12)
    assert first.journey_time == pytest.approx(PAPER_JOURNEY_TIME, abs=1e-12)
    assert first.header.frame_id == CONFIG['frame_id']
    # Journeys chain: the second starts where the first ended.
    assert second.start_position == INITIAL_POSITION + PAPER_DISTANCE
    assert second.distance == SECOND_DISTANCE
    assert stamp_ns(second.header.stamp) > stamp_ns(first.header.stamp) + \
        first.journey_time * NS
    # A journey is announced as one: from rest, to start + d, with the journey's peaks.
    for announced, distance in ((first, PAPER_DISTANCE), (second, SECOND_DISTANCE)):
        assert (announced.kind, announced.goal_floor) == (JourneyMsg.JOURNEY, '')
        assert (announced.start_velocity, announced.start_acceleration) == (0.0, 0.0)
        assert announced.target_position == announced.start_position + distance
    assert (first.peak_velocity, first.peak_acceleration) == pytest.approx((2.5, 1.0), abs=1e-12)
    # ~/plan_journey says when and where each started journey starts: as its announcement.
    for response, announced, position in (
            (stream.first, first, INITIAL_POSITION),
            (stream.second, second, INITIAL_POSITION + PAPER_DISTANCE)):
        assert stamp_ns(response.start_time) == stamp_ns(announced.header.stamp) > 0
        assert response.start_position == position


def test_stream_matches_closed_form(stream):
    """Every message of both journeys is the closed form at exactly its time_from_start."""
    announced = {m.journey_id: m for m in stream.journeys.messages}
    for journey_id in (1, 2):
        messages = of_journey(stream, journey_id)
        assert len(messages) > 50
        assert stamp_ns(messages[0].time_from_start) < 0.2 * NS  # the start is covered
        assert_follows_closed_form(messages, announced[journey_id])
    stamps = [stamp_ns(m.header.stamp) for m in stream.references.messages]
    backwards = [(i, a, b) for i, (a, b) in enumerate(zip(stamps, stamps[1:])) if b <= a]
    assert not backwards, f'stamps not increasing at (index, stamp, next): {backwards[:5]}'
    top = max(abs(m.velocity) for m in of_journey(stream, 1))
    assert top > 2.4, f'journey 1 peaked at {top} m/s'  # reached cruise


def test_stream_ends_at_rest_at_start_plus_distance(stream):
    """After each journey the stream keeps its id and shows rest at start + d."""
    end_1 = INITIAL_POSITION + PAPER_DISTANCE
    after_1 = [m for m in of_journey(stream, 1)
               if stamp_ns(m.time_from_start) * 1e-9 > stream.first.journey_time]
    assert after_1
    for message in after_1:
        assert message.distance == pytest.approx(PAPER_DISTANCE, abs=CLOSED_FORM_ATOL)
        assert_at_rest(message, end_1)
    after_2 = [m for m in of_journey(stream, 2)
               if stamp_ns(m.time_from_start) * 1e-9 > stream.second.journey_time]
    assert after_2
    for message in after_2:
        assert_at_rest(message, end_1 + SECOND_DISTANCE)


def by_publication(inbox):
    """Return {publication sequence number: message} of an inbox subscribed with_info."""
    return {info['publication_sequence_number']: message
            for message, info in zip(inbox.messages, inbox.infos)}


def test_reference_velocity_topic_matches_reference(stream):
    """Each ~/reference_velocity value is the velocity of its own ~/reference set-point.

    The node publishes one message on each topic per tick, so the n-th of one is paired
    with the n-th of the other by their publication sequence numbers (a lag of one
    set-point, or a constant, fails), over rest and both journeys.
    """
    references = by_publication(stream.references)
    velocities = by_publication(stream.velocities)
    paired = sorted(set(references) & set(velocities))
    assert len(paired) > 0.9 * len(stream.velocities) and len(paired) > 100
    got = np.array([velocities[n].data for n in paired])
    want = np.array([references[n].velocity for n in paired])
    np.testing.assert_array_equal(got, want)
    assert np.count_nonzero(want) > 100 and np.ptp(want) > 2.4  # moving, both ways


def test_start_while_streaming_refused_with_end_time(stream):
    """A start during journey 1 is refused, saying when journey 1 ends."""
    response = stream.refused_start
    assert not response.success and response.journey_id == 0
    assert 'journey 1' in response.message, response.message
    remaining = float(re.search(r'ends in ([0-9.]+) s', response.message).group(1))
    assert 0.0 < remaining <= PAPER_JOURNEY_TIME
    assert re.search(r'at t = [0-9.]+ s', response.message), response.message


def test_stream_parameters_refused_while_streaming(stream):
    """start_position and frame_id cannot change mid-journey (the stream would jump)."""
    for name, result in stream.refused_parameters.items():
        assert not result.successful, name
        assert name in result.reason and 'journey 1' in result.reason, result.reason
    assert all(m.header.frame_id == CONFIG['frame_id'] for m in stream.references.messages)


def test_limit_change_mid_journey_applies_to_next_journey(stream):
    """max_velocity set mid-journey: accepted, used by later plans, not by journey 1."""
    assert stream.limit_change.successful, stream.limit_change.reason
    response = stream.plan_while_streaming
    assert response.success and response.journey_id == 0, response.message
    assert response.peak_velocity == pytest.approx(CHANGED_VELOCITY, abs=1e-12)
    # Plan-only while journey 1 moves the car: no start time, from where the car is then.
    assert stamp_ns(response.start_time) == 0
    assert INITIAL_POSITION < response.start_position < INITIAL_POSITION + PAPER_DISTANCE
    first, second = stream.journeys.messages
    assert first.max_velocity == PAPER_LIMITS['max_velocity']  # and the stream matched it
    assert second.max_velocity == CHANGED_VELOCITY


# ---------------------------------------------------------------- a second lift
@pytest.fixture(scope='module')
def car_b(real_time_nodes):
    """Return the second lift, beside the first (see :func:`real_time_nodes`)."""
    return real_time_nodes['car_b']


def test_second_lift_runs_beside_the_first(ros_probe, lift, plan, car_b):
    """Each lift keeps its own parameters, ids and stream; a journey of one leaves the other."""
    plan_b = Planner(ros_probe, car_b)
    assert plan(distance=PAPER_DISTANCE).peak_velocity == pytest.approx(2.5)
    assert plan_b(distance=PAPER_DISTANCE).peak_velocity == pytest.approx(1.6)
    refs_a = ros_probe.subscribe(LiftReference, lift.topic('reference'), STREAM_QOS)
    refs_b = ros_probe.subscribe(LiftReference, car_b.topic('reference'), STREAM_QOS)
    journeys_b = ros_probe.subscribe(JourneyMsg, car_b.topic('journey'), JOURNEY_QOS)
    ros_probe.wait_for_publisher(refs_b, 5)
    assert_at_rest(refs_b.messages[-1], 12.5)
    assert refs_b.messages[-1].journey_id == 0

    started = plan_b(distance=1.0, start=True)
    assert started.success and started.journey_id == 1, started.message
    ros_probe.wait_for_publisher(journeys_b, 1)
    assert ros_probe.spin_until(
        lambda: stamp_ns(refs_b.messages[-1].time_from_start) * 1e-9
        > started.journey_time + 0.2, 30.0)
    for inbox in (refs_a, refs_b, journeys_b):
        inbox.close()
    moving = [m for m in refs_b.messages if m.journey_id == 1]
    assert_follows_closed_form(moving, journeys_b.messages[0])
    assert_at_rest(moving[-1], 13.5)
    assert {m.header.frame_id for m in refs_b.messages} == {'shaft_b'}
    assert refs_a.messages, 'the first lift stopped streaming'
    assert {m.journey_id for m in refs_a.messages} == {0}
    assert {m.header.frame_id for m in refs_a.messages} == {CONFIG['frame_id']}
    for message in refs_a.messages:
        assert_at_rest(message, NO_FLOORS_POSITION)


def test_publish_rate_change_retimes_stream(ros_probe, car_b):
    """publish_rate 50 Hz: the stamps come about 20 ms apart (median)."""
    try:
        (result,) = ros_probe.set_parameters(car_b.fqn, publish_rate=50.0)
        assert result.successful, result.reason  # answered once the timer was retimed
        inbox = ros_probe.subscribe(LiftReference, car_b.topic('reference'), STREAM_QOS)
        ros_probe.wait_for_publisher(inbox, 40)
        inbox.close()
        gaps = np.diff([stamp_ns(m.header.stamp) for m in inbox.messages[5:]]) * 1e-9
        assert 0.015 < np.median(gaps) < 0.03
    finally:
        ros_probe.set_parameters(car_b.fqn, publish_rate=CONFIG['publish_rate'])


def test_rehome_at_rest_moves_start_position(ros_probe, car_b):
    """At rest, a new start_position re-homes the car: stream back to id 0 at that position."""
    (result,) = ros_probe.set_parameters(car_b.fqn, start_position=-3.25)
    assert result.successful, result.reason
    inbox = ros_probe.subscribe(LiftReference, car_b.topic('reference'), STREAM_QOS)
    ros_probe.wait_for_publisher(inbox, 5)
    inbox.close()
    message = inbox.messages[-1]
    assert message.journey_id == 0 and stamp_ns(message.time_from_start) == 0
    assert_at_rest(message, -3.25)


# ---------------------------------------------------------------- sim time
def test_sim_time_drives_stream(ros_probe, start_lift_node):
    """With use_sim_time the stream follows /clock: stamps and time_from_start from it."""
    node = start_lift_node('lift_sim', namespace='/test_sim', params=SIM_PARAMS)
    references = ros_probe.subscribe(LiftReference, node.topic('reference'), STREAM_QOS)
    journeys = ros_probe.subscribe(JourneyMsg, node.topic('journey'), JOURNEY_QOS)
    clock = SimClock(ros_probe, round(NS / SIM_RATE_HZ))
    try:
        t0 = clock.start(1000 * NS, references)  # sim time far from the wall clock (~1.7e9 s)
        started = Planner(ros_probe, node)(distance=0.4, start=True)
        assert started.success, started.message
        ros_probe.wait_for_publisher(journeys, 1)
        clock.advance(started.journey_time + 0.5, references)
    finally:
        clock.close()
        for inbox in (references, journeys):
            inbox.close()
    announced = journeys.messages[0]
    assert stamp_ns(announced.header.stamp) == t0

    stamps = {stamp_ns(m.header.stamp) for m in references.messages}
    assert stamps <= set(clock.published), 'a stamp that was never on /clock'
    moving = [m for m in references.messages if m.journey_id == 1]
    assert len(moving) > 20
    assert_follows_closed_form(moving, announced)
    assert stamp_ns(moving[-1].time_from_start) * 1e-9 > started.journey_time
    assert_at_rest(moving[-1], 0.4)


def test_sim_time_start_waits_for_the_clock(ros_probe, start_lift_node):
    """use_sim_time, no /clock yet: nothing streams and a start is refused (node waits).

    Once /clock runs the stream begins at rest at the clock's time and a start is accepted
    as journey 1 from there: the stream never jumps from time 0. The silence before the clock
    is shown by what comes after it: the first message the matched subscription gets (a
    reliable topic delivers in order) is stamped with a time /clock gave.
    """
    node = start_lift_node('lift_sim_wait', namespace='/test_sim', params=SIM_PARAMS)
    plan = Planner(ros_probe, node)
    references = ros_probe.subscribe(LiftReference, node.topic('reference'), STREAM_QOS)
    assert ros_probe.spin_until(lambda: references.subscription.get_publisher_count() > 0)
    refused = plan(distance=0.4, start=True)
    assert not refused.success and refused.journey_id == 0
    assert 'waits for its clock' in refused.message, refused.message
    assert len(references) == 0, 'streamed before the clock ran'

    clock = SimClock(ros_probe, round(NS / SIM_RATE_HZ))
    try:
        t0 = clock.start(500 * NS, references)
        started = plan(distance=0.4, start=True)
        clock.advance(started.journey_time + 0.3, references)
    finally:
        clock.close()
        references.close()
    assert started.success and started.journey_id == 1, started.message
    first = references.messages[0]  # at t0, or at a tick before it that arrived late
    assert first.journey_id == 0 and stamp_ns(first.header.stamp) in clock.published
    assert stamp_ns(first.header.stamp) <= t0
    assert_at_rest(first, INITIAL_POSITION)
    moving = [m for m in references.messages if m.journey_id == 1]
    assert stamp_ns(moving[0].header.stamp) - stamp_ns(moving[0].time_from_start) == t0
    assert_at_rest(moving[-1], 0.4)


def test_sim_clock_jump_back_rehomes_at_the_last_reference(ros_probe, start_lift_node):
    """/clock jumps back mid-journey (a simulator reset): logged, re-homed, restartable.

    No set-point has a negative time_from_start; after the jump the stream shows rest at the
    last reference position before it (journey_id 0), and a start right away is journey 2
    from that position, streamed as its closed form.
    """
    node = start_lift_node('lift_sim_reset', namespace='/test_sim', params=SIM_PARAMS)
    plan = Planner(ros_probe, node)
    references = ros_probe.subscribe(LiftReference, node.topic('reference'), STREAM_QOS)
    journeys = ros_probe.subscribe(JourneyMsg, node.topic('journey'), JOURNEY_QOS)
    clock = SimClock(ros_probe, round(NS / SIM_RATE_HZ))
    t0, reset = 1000 * NS, 400 * NS
    try:
        t0 = clock.start(t0, references)
        first = plan(distance=PAPER_DISTANCE, start=True)
        assert first.success, first.message
        clock.advance(2.0, references)  # mid-journey: cruising at 2 s of 6.2 s
        before = len(references)
        # Not in lockstep: the node's timer skips the first /clock after it went back.
        clock.run(reset, reset + NS // 2)
        clock.wait_stamped(references)
        second = plan(distance=-1.0, start=True)
        clock.advance(second.journey_time + 0.3, references)
        ros_probe.wait_for_publisher(journeys, 2)
    finally:
        clock.close()
        for inbox in (references, journeys):
            inbox.close()

    assert all(stamp_ns(m.time_from_start) >= 0 for m in references.messages)
    last = references.messages[before - 1]
    assert last.journey_id == 1 and abs(last.velocity) > 1.0  # moving when the clock went back
    after = references.messages[before:]
    rest = [m for m in after if m.journey_id == 0]
    assert rest and all(stamp_ns(m.header.stamp) < t0 for m in after)
    for message in rest:
        assert stamp_ns(message.time_from_start) == 0
        assert (message.jerk, message.acceleration, message.velocity, message.position) == \
            (0.0, 0.0, 0.0, last.position)
    assert second.success and second.journey_id == 2, second.message
    announced = journeys.messages[1]
    assert announced.start_position == last.position
    moving = [m for m in after if m.journey_id == 2]
    assert_follows_closed_form(moving, announced)
    assert_at_rest(moving[-1], last.position - 1.0)
    warning = [line for line in node.stderr().splitlines() if 'clock went back' in line]
    assert len(warning) == 1 and 'journey 1 dropped' in warning[0], node.stderr()


# ---------------------------------------------------------------- signals
SIGNAL_CASES = {'SIGINT': (signal.SIGINT,), 'SIGTERM': (signal.SIGTERM,),
                'repeated': (signal.SIGINT, signal.SIGINT, signal.SIGTERM)}


@pytest.fixture(scope='module')
def signal_nodes(start_lift_node):
    """Start the nodes of every SIGNAL_CASES case at once (their start-ups overlap)."""
    return {case: start_lift_node(f'lift_{len(signals)}_{signals[0].name.lower()}',
                                  namespace='/test_signal', wait=False)
            for case, signals in SIGNAL_CASES.items()}


@pytest.mark.parametrize('case', SIGNAL_CASES)
def test_signal_stops_streaming_node_cleanly(ros_probe, signal_nodes, case):
    """SIGINT or SIGTERM (or several at once) while a journey streams: exit 0, no traceback."""
    node = signal_nodes[case].wait_ready(ros_probe)
    assert Planner(ros_probe, node)(distance=PAPER_DISTANCE, start=True).success
    inbox = ros_probe.subscribe(LiftReference, node.topic('reference'), STREAM_QOS)
    ros_probe.wait_for_publisher(inbox, 10)
    inbox.close()
    for sig in SIGNAL_CASES[case]:
        node.send_signal(sig)
    result = node.wait_exit()
    result.assert_clean(node.fqn)
    assert 'context is invalid' not in result.stderr, result.stderr


# How long a node stopped during start-up may take to exit: it finishes its imports (~1 s
# here, but over 10 s seen at a load of 15 on 2 cores), then stops before serving. A bound
# on a wait, never a measured figure.
EARLY_EXIT_S = 30.0


def entry_point_has_run(pid):
    """Return True once ``lift_kinematics_node``'s own code runs in process ``pid``.

    True when SIGINT is blocked (:mod:`lift_kinematics.ros.entry` holds it during the
    imports) or numpy's extension is mapped (imported only after that block). Before, the
    process is still in the interpreters' start-up, which our code cannot cover.
    """
    status = open(f'/proc/{pid}/status').read()
    blocked = int(re.search(r'^SigBlk:\s*([0-9a-f]+)$', status, re.M).group(1), 16)
    return bool(blocked >> (signal.SIGINT - 1) & 1) or \
        '_multiarray_umath' in open(f'/proc/{pid}/maps').read()


def wait_entry_point(node):
    """Wait (polling /proc every 2 ms) until the node's entry point runs; fail if never."""
    deadline = time.monotonic() + EARLY_EXIT_S
    while not entry_point_has_run(node.process.pid):
        assert time.monotonic() < deadline, 'the entry point never ran'
        assert node.process.poll() is None, f'{node.fqn} exited:\n{node.stderr()}'
        time.sleep(0.002)


@pytest.mark.parametrize('sig, delay_s', [
    *((signal.SIGINT, delay_s) for delay_s in (0.02, 0.05, 0.1, 0.2, 0.4, 0.7, 1.0)),
    (signal.SIGTERM, 0.2), (signal.SIGTERM, 0.7),
], ids=lambda value: getattr(value, 'name', f'{value}s'))
def test_early_signal_stops_node_cleanly(start_lift_node, sig, delay_s):
    """A signal ``delay_s`` after our entry point began to run: exit 0, no traceback, promptly.

    The delay is counted from the moment /proc shows the entry point running (imports,
    parameters, the node's start-up: each delay lands at another stage), so every case is
    one our code must handle. A signal before that, in the interpreter's own start-up, is
    Python's to handle (KeyboardInterrupt inside ``site``, or the default action), which our
    code cannot cover.
    """
    node = start_lift_node(f'early_{sig.name.lower()}_{round(delay_s * 1e3)}ms',
                           namespace='/test_signal', wait=False)
    wait_entry_point(node)
    time.sleep(delay_s)
    node.send_signal(sig)
    node.wait_exit(timeout=EARLY_EXIT_S).assert_clean(node.fqn)


def test_signal_held_during_imports_stops_node_cleanly(start_lift_node):
    """A SIGINT while the entry point holds the signals (seen in /proc) ends in exit 0."""
    node = start_lift_node('held_sigint', namespace='/test_signal', wait=False)
    wait_entry_point(node)
    node.send_signal(signal.SIGINT)
    node.wait_exit(timeout=EARLY_EXIT_S).assert_clean(node.fqn)


@pytest.mark.parametrize('gap_s', (0.0, 0.1, 0.2, 0.3, 0.5), ids=lambda gap: f'{gap}s')
def test_a_second_signal_as_the_node_ends_changes_nothing(start_lift_node, gap_s):
    """SIGINT, then SIGTERM ``gap_s`` later (a terminal's Ctrl-C, and a script forwarding it).

    Exit 0 and no traceback whatever the gap: the interpreter's finalization put the default
    handlers back, and a SIGTERM then killed the node (exit -15).
    """
    node = start_lift_node(f'twice_{round(gap_s * 1e3)}ms', namespace='/test_signal')
    node.send_signal(signal.SIGINT)
    time.sleep(gap_s)
    node.send_signal(signal.SIGTERM)
    node.wait_exit().assert_clean(node.fqn)
