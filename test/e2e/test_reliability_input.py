"""Reliability under bad input: the running node's service and parameters, the library, the CLI.

Property-based (hypothesis, derandomized so CI sees the same cases every run, no example
database in the tree). Each property runs as an inner ``@given`` function called once by
the test, so one node process, one rclpy client and counters span all its examples.

- ``~/plan_journey`` of one long-lived node (``/rel_input``) gets >= 2,000 generated
  requests (NaN, +-inf, 0, negative, tiny and huge limits, distances and periods, mixed,
  some with ``start: true``). Each answer is checked for internal consistency and against
  the library computed here on the same inputs, including the refusals.
- Parameters of a second node (``/rel_params``): bad values refused with a reason and the old
  value kept; good ones applied to the next plan; a limit changed mid-journey leaves the
  streaming journey alone and applies to the next one.
- The library and the ``lift-kinematics`` CLI: arbitrary values and types give a value or a
  ValueError/TypeError with a message (CLI: exit 0, or SystemExit(2) and one error line).
"""

import contextlib
from decimal import Decimal, localcontext
import io
import math
from pathlib import Path
import re
import subprocess
import sys

from hypothesis import given, HealthCheck, note, settings
from hypothesis import strategies as st
from lift_kinematics import flight_time_table, journey_time, LiftLimits, plan_journey
from lift_kinematics.cli import main as cli_main
from lift_kinematics.car.measured import SETTING_NAMES
from lift_kinematics.car.ratings import FOUR_JERK_NAMES
from lift_kinematics.ros.node import LIMIT_NAMES, PARAMETERS
from lift_kinematics_interfaces.msg import Journey as JourneyMsg
from lift_kinematics_interfaces.msg import LiftReference
from lift_kinematics_interfaces.srv import PlanJourney
import numpy as np
import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from support.constants import CONFIG_VALUES as CONFIG
from support import load_clients
from support.nodes import report


SERVICE_REQUESTS = 2000
# A started journey refuses every other start until it ends, so the fuzz starts only journeys
# this short (valid longer ones are planned only); bad requests with start: true still go.
LONGEST_START_S = 2.0
STREAM_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
JOURNEY_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
SAMPLE_FIELDS = ('time', 'jerk', 'acceleration', 'velocity', 'position')
LIMIT_SLACK = 1.0 + 1e-9  # |A| <= a (1 + 1e-9), |V| <= v (1 + 1e-9)


def fuzz_settings(examples):
    """Return hypothesis settings: ``examples`` cases, reproducible, no deadline, no database."""
    return settings(max_examples=examples, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
                    print_blob=False)


# ---------------------------------------------------------------- value strategies
SPECIAL_FLOATS = (math.nan, math.inf, -math.inf, 0.0, -0.0, 5e-324, -5e-324, 1e-320,
                  sys.float_info.min, 1e-300, 1e-30, 1e-12, 1e-9, 1e-6, 1e6, 1e9, 1e30, 1e300,
                  sys.float_info.max, -sys.float_info.max, -1.0, -1e-300, -1e300)
special_floats = st.sampled_from(SPECIAL_FLOATS)
any_floats = st.floats(allow_nan=True, allow_infinity=True)


def mostly(plausible):
    """Return floats that are plausible 3 times in 5, else edge cases or any float at all."""
    return st.one_of(plausible, plausible, plausible, special_floats, any_floats)


# ---------------------------------------------------------------- ~/plan_journey, fuzzed
@pytest.fixture(scope='module')
def fuzz_lift(start_lift_node):
    """Start the node that receives the generated requests (one process for all of them)."""
    return start_lift_node('lift_kinematics', namespace='/rel_input', floors=False)


def plan_requests():
    """Return a strategy for PlanJourney request fields (about 1 in 25 asks to start).

    A limit is 0 (the rating), below its rating (the config YAML's), or above it (1 in 7).
    """
    def limit(name):
        rating = CONFIG[name]
        below = st.floats(0.04 * rating, rating)
        return st.one_of(st.just(0.0), below, below, below, st.floats(rating, 4.0 * rating),
                         special_floats, any_floats)

    return st.fixed_dictionaries({
        'distance': mostly(st.floats(-40.0, 40.0)),
        **{name: limit(name) for name in LIMIT_NAMES},
        'sample_period': mostly(st.one_of(st.just(0.0), st.floats(0.005, 1.0))),
        'start': st.integers(0, 24).map(lambda k: k == 0),
    })


def library_answer(fields, parameters):
    """Return what the library says about a request: (journey, period, samples, []) or why not.

    As the service definition says: the limit parameters (``parameters``) are the car's
    ratings, a request limit of 0 means the rating and one above it is refused; a period of
    0 means the parameter; more samples than ``max_samples`` is a refusal. A refusal comes
    with the words its message must hold.
    """
    limits = {name: parameters[name] if fields[name] == 0.0 else fields[name]
              for name in LIMIT_NAMES}
    period = fields['sample_period']
    period = parameters['sample_period'] if period == 0.0 else period
    above = [name for name in LIMIT_NAMES if limits[name] > parameters[name]]
    if above:  # (inf is above a rating too)
        name = above[0]
        return None, period, None, [name, repr(limits[name]), 'rating', repr(parameters[name])]
    # Four-jerk ratings (0: as max_jerk / max_acceleration; this request's max_jerk caps each
    # jerk), docs/node.md "Four jerks and a deceleration limit".
    four = {name: parameters.get(name, 0.0) for name in FOUR_JERK_NAMES}
    four = {name: min(value, limits['max_jerk']) if name != 'max_deceleration' else value
            for name, value in four.items() if value != 0.0}
    try:
        journey = plan_journey(fields['distance'], LiftLimits(**limits, **four))
        if journey.sample_count(period) > parameters['max_samples']:
            return journey, period, None, ['max_samples']
        return journey, period, journey.sample_uniform(period), []
    except (ValueError, ArithmeticError) as error:
        # ArithmeticError is a library bug (the library fuzz below fails on it); the node
        # must still answer, with "internal error: ..." and this text.
        return None, period, None, [str(error)]


def assert_consistent(response, journey):
    """Assert a successful answer is self-consistent and within the limits in force."""
    arrays = {name: np.asarray(getattr(response, name)) for name in SAMPLE_FIELDS}
    count = len(arrays['time'])
    assert count >= 1 and all(len(values) == count for values in arrays.values())
    time, distance, limits = arrays['time'], journey.distance, journey.limits
    assert time[0] == 0.0 and np.all(np.diff(time) > 0.0)
    assert time[-1] == response.journey_time
    switch = np.asarray(response.switch_times)
    assert np.all(np.diff(switch) >= 0.0) and switch[-1] == response.journey_time
    assert arrays['position'][-1] == distance, 'does not end at the distance'
    assert arrays['velocity'][-1] == 0.0 and arrays['acceleration'][-1] == 0.0
    assert np.all(np.abs(arrays['jerk']) <= limits.max_jerk)
    assert np.all(np.abs(arrays['acceleration']) <= limits.max_acceleration * LIMIT_SLACK)
    assert np.all(np.abs(arrays['velocity']) <= limits.max_velocity * LIMIT_SLACK)
    travelled = arrays['position'] * (1.0 if distance >= 0.0 else -1.0)
    assert np.all(travelled >= 0.0) and np.all(travelled <= abs(distance)), 'overshoot'


def assert_matches_library(response, journey, samples):
    """Assert an answer is exactly the library's plan and samples."""
    assert (response.condition, response.journey_time) == (journey.condition, journey.duration)
    assert (response.peak_velocity, response.peak_acceleration) == \
        (journey.peak_velocity, journey.peak_acceleration)
    np.testing.assert_array_equal(response.switch_times, journey.switch_times)
    for name in SAMPLE_FIELDS:
        np.testing.assert_array_equal(getattr(response, name), getattr(samples, name),
                                      err_msg=name)


def check_plan_answer(fields, response, parameters, tally):
    """Check one ~/plan_journey answer against the library; count what happened in ``tally``.

    :return: the journey_id the answer started (0 if none)
    """
    assert response.message.strip(), 'an answer without a message'
    journey, _, samples, refusal = library_answer(fields, parameters)
    if refusal:
        assert not response.success, f'accepted, but the library says: {refusal}'
        for word in refusal:
            assert word in response.message, response.message
        assert response.journey_id == 0 and len(response.time) == 0
        tally['refused: above a rating' if 'rating' in refusal else 'refused'] += 1
        return 0
    if fields['start'] and not response.success:
        assert 'still streaming' in response.message, response.message
        assert response.journey_id == 0
        tally['start refused: one streams'] += 1
        return 0
    assert response.success, response.message
    assert_consistent(response, journey)
    assert_matches_library(response, journey, samples)
    if fields['start']:
        assert response.journey_id > 0, response.message
        tally['started'] += 1
    else:
        assert response.journey_id == 0
        tally['planned'] += 1
    return response.journey_id


def test_service_survives_generated_bad_requests(ros_probe, fuzz_lift, capsys):
    """>= 2,000 generated requests: each answered, and answered right; the node still serves.

    Afterwards the paper's example is answered exactly, and the stream follows the last
    started journey's closed form.
    """
    client = ros_probe.plan_client(fuzz_lift.topic('plan_journey'))
    tally = {'refused': 0, 'refused: above a rating': 0, 'start refused: one streams': 0,
             'started': 0, 'planned': 0}
    started_ids = [0]

    @fuzz_settings(SERVICE_REQUESTS)
    @given(fields=plan_requests())
    def answered_right(fields):
        journey = library_answer(fields, CONFIG)[0]
        if fields['start'] and journey is not None and journey.duration > LONGEST_START_S:
            fields = dict(fields, start=False)  # plan it only (see LONGEST_START_S)
        note(f'request {fields!r}')
        response = ros_probe.call(client, PlanJourney.Request(**fields))
        journey_id = check_plan_answer(fields, response, CONFIG, tally)
        if journey_id:  # ids count up (1, 2, ...; a failed example may skip this line)
            assert journey_id > started_ids[-1], 'journey ids must count up'
            started_ids.append(journey_id)

    answered_right()
    report(capsys, f'~/plan_journey fuzz: {sum(tally.values())} requests: {tally}')
    assert sum(tally.values()) >= SERVICE_REQUESTS
    assert tally['planned'] + tally['started'] >= 200 and tally['refused'] >= 200
    assert tally['refused: above a rating'] >= 200

    known = ros_probe.call(client, PlanJourney.Request(distance=8.0))  # the paper's example
    journey, _, samples, _ = library_answer({'distance': 8.0, 'sample_period': 0.0,
                                             **dict.fromkeys(LIMIT_NAMES, 0.0)}, CONFIG)
    assert known.success, known.message
    assert_matches_library(known, journey, samples)
    np.testing.assert_allclose(known.switch_times, (0.5, 2.5, 3.0, 3.2, 3.7, 5.7, 6.2),
                               rtol=0, atol=1e-12)

    references = ros_probe.subscribe(LiftReference, fuzz_lift.topic('reference'), STREAM_QOS)
    journeys = ros_probe.subscribe(JourneyMsg, fuzz_lift.topic('journey'), JOURNEY_QOS)
    ros_probe.wait_for_publisher(references, 20)
    if started_ids[-1]:
        ros_probe.wait_for_publisher(journeys, 1)
    for inbox in (references, journeys):
        inbox.close()
    assert {m.journey_id for m in references.messages} == {started_ids[-1]}
    assert load_clients.reference_problems(references.messages, journeys.messages) == []


# ---------------------------------------------------------------- parameters
@pytest.fixture(scope='module')
def params_lift(start_lift_node):
    """Start the node whose parameters are set (a quick lift: a = 2.5 m/s^2, j = 10 m/s^3)."""
    return start_lift_node('lift_kinematics', namespace='/rel_params',
                           params={'max_acceleration': 2.5, 'max_jerk': 10.0}, floors=False)


# The floor table (unset for this node's car with no floors), measured_joint_states and
# rmf_lift_name are read-only.
FLOOR_PARAMETERS = ('floor_names', 'floor_heights', 'initial_floor')
SETTABLE = sorted(name for name, spec in PARAMETERS.items() if not spec.read_only)
assert not set(FLOOR_PARAMETERS) & set(SETTABLE)
# > 0 (docs), within the declared range: the ratings, sample_period, the measured car's.
POSITIVE = set(LIMIT_NAMES) | {'sample_period'} | set(SETTING_NAMES)
NAMES = ('frame_id', 'joint_name')  # strings: any but empty
ints64 = st.integers(-2 ** 63, 2 ** 63 - 1)
frame_text = st.text(st.characters(blacklist_categories=('Cs',), blacklist_characters='\x00'),
                     min_size=1, max_size=12)
# Whole numbers are not wrong for a double (the node takes them as doubles): see below.
wrong_for_double = st.one_of(st.booleans(), frame_text, st.just(''),
                             st.lists(st.floats(allow_nan=False), min_size=1, max_size=3),
                             st.lists(ints64, min_size=1, max_size=3),
                             st.lists(st.booleans(), min_size=1, max_size=3))


def bad_values(name):
    """Return a strategy of values ``name`` must refuse: wrong type, not finite, out of range."""
    spec = PARAMETERS[name]
    if name in NAMES:
        return st.one_of(st.just(''), any_floats, ints64, st.booleans(),
                         st.lists(frame_text, min_size=1, max_size=2))
    if isinstance(spec.default, bool):  # the output switches
        return st.one_of(any_floats, ints64, frame_text,
                         st.lists(st.booleans(), min_size=1, max_size=3))
    if name == 'max_samples':
        return st.one_of(st.integers(-2 ** 63, spec.low - 1),
                         st.integers(spec.high + 1, 2 ** 63 - 1), any_floats, st.booleans(),
                         frame_text)
    not_finite = st.sampled_from([math.nan, math.inf, -math.inf])
    if spec.low is None:  # start_position: any finite value, any whole number
        return st.one_of(not_finite, wrong_for_double)
    # Below the range: 0 and less for a positive one, else under the declared low end (a
    # range from 0, the door times', takes 0 itself).
    low = 0.0 if name in POSITIVE else (spec.low * (1.0 - 1e-5) if spec.low else -1e-6)
    return st.one_of(not_finite, wrong_for_double,
                     st.floats(max_value=low, allow_infinity=False),
                     st.floats(min_value=spec.high * (1.0 + 1e-5), allow_infinity=False),
                     st.integers(-2 ** 63, math.ceil(spec.low) - (name not in POSITIVE)),
                     st.integers(math.floor(spec.high) + 1, 2 ** 63 - 1))


def good_values(name):
    """Return a strategy of values ``name`` must accept."""
    spec = PARAMETERS[name]
    if name in NAMES:
        return frame_text
    if isinstance(spec.default, bool):
        return st.booleans()
    if name == 'max_samples':
        return st.integers(spec.low, spec.high)
    if spec.low is None:  # whole numbers up to 2^53 m are exact as doubles
        return st.one_of(st.floats(-1e6, 1e6), st.integers(-2 ** 53, 2 ** 53))
    return st.one_of(st.floats(max(spec.low, 1e-3), spec.high, exclude_max=True),
                     st.integers(max(math.ceil(spec.low), 1), math.floor(spec.high)))


def parameter_updates():
    """Return a strategy of (name, value, should it be accepted), bad 3 times in 4."""
    def update(name, good):
        values = good_values(name) if good else bad_values(name)
        return values.map(lambda value: (name, value, good))

    return st.tuples(st.sampled_from(SETTABLE), st.integers(0, 3)).flatmap(
        lambda choice: update(choice[0], choice[1] == 0))


def test_parameter_updates_refused_or_applied(ros_probe, params_lift, capsys):
    """Generated set_parameters: bad ones refused, old value kept; good ones used next.

    A refusal has a reason and get_parameters still reads the old value; an accepted value
    reads back and the next plan with zero fields uses it (checked against the library).
    """
    node = params_lift.fqn
    initial = ros_probe.get_parameters(node, *SETTABLE)
    current = dict(initial)
    client = ros_probe.plan_client(params_lift.topic('plan_journey'))
    tally = {'refused': 0, 'applied': 0}

    @fuzz_settings(150)
    @given(update=parameter_updates())
    def refused_or_applied(update):
        name, value, good = update
        note(f'set {name} = {value!r}')
        # max_jerk is the largest jerk: a jerk rating above it (or max_jerk below one) is
        # refused, whatever its range allows.
        jerks = [current[jerk] for jerk in FOUR_JERK_NAMES[:4]]
        if good and ((name in FOUR_JERK_NAMES[:4] and value > current['max_jerk'])
                     or (name == 'max_jerk' and value < max(jerks))):
            good = False
        (result,) = ros_probe.set_parameters(node, **{name: value})
        assert result.successful == good, result.reason
        if good:
            current[name] = value
            tally['applied'] += 1
        else:
            assert result.reason.strip(), 'refused without a reason'
            assert name in result.reason or 'type' in result.reason, result.reason
            tally['refused'] += 1
        got = ros_probe.get_parameters(node, name)
        assert got == {name: current[name]}
        assert type(got[name]) is type(PARAMETERS[name].default)  # a whole number: a double
        if good and name in POSITIVE | {'max_samples'}:
            fields = {'distance': 3.0, 'sample_period': 0.0, 'start': False,
                      **dict.fromkeys(LIMIT_NAMES, 0.0)}
            response = ros_probe.call(client, PlanJourney.Request(**fields))
            check_plan_answer(fields, response, current, {'refused': 0, 'planned': 0})

    try:
        refused_or_applied()
    finally:
        ros_probe.set_parameters(node, **initial)
    report(capsys, f'set_parameters fuzz: {tally}')
    assert ros_probe.get_parameters(node, *SETTABLE) == initial
    assert tally['refused'] >= 50 and tally['applied'] >= 10


@pytest.mark.parametrize('parameter', [
    Parameter('max_velocity', Parameter.Type.NOT_SET),  # would undeclare it
    Parameter('max_velocity', value=[b'\x01']),
    Parameter('no_such_parameter', value=1.0),
], ids=['undeclare', 'bytes', 'undeclared'])
def test_parameter_cannot_be_undeclared_or_invented(ros_probe, params_lift, parameter):
    """Removing a declared parameter or adding an undeclared one is refused with a reason."""
    client = ros_probe.client(SetParameters, f'{params_lift.fqn}/set_parameters')
    request = SetParameters.Request(parameters=[parameter.to_parameter_msg()])
    (result,) = ros_probe.call(client, request).results
    assert not result.successful and result.reason.strip()
    assert ros_probe.get_parameters(params_lift.fqn, 'max_velocity') == \
        {'max_velocity': CONFIG['max_velocity']}


FIRST_DISTANCE = 6.0  # m: at v = 2.5, a = 2.5, j = 10: condition A, 3.65 s, cruise 1.25-2.4 s
NEW_VELOCITY = 1.5  # m/s, set while the first journey accelerates
SECOND_DISTANCE = -2.0  # m: at the new v, condition A, about 2.2 s


def test_limit_change_mid_journey_applies_to_the_next_journey(ros_probe, params_lift):
    """A max_velocity set mid-journey applies to the next journey, not the streaming one.

    The journey streams on unchanged (the closed form of its announced limits, still at
    2.5 m/s after the change) to its end at rest; a plan meanwhile and the next journey use
    the new value; a bad value meanwhile is refused.
    """
    node = params_lift.fqn
    plan_client = ros_probe.plan_client(params_lift.topic('plan_journey'))

    def plan(**fields):
        return ros_probe.call(plan_client, PlanJourney.Request(**fields))

    references = ros_probe.subscribe(LiftReference, params_lift.topic('reference'), STREAM_QOS)
    journeys = ros_probe.subscribe(JourneyMsg, params_lift.topic('journey'), JOURNEY_QOS)
    ros_probe.wait_for_publisher(references, 5)
    first = plan(distance=FIRST_DISTANCE, start=True)
    assert first.success, first.message
    assert ros_probe.spin_until(lambda: references.messages[-1].journey_id == first.journey_id)
    try:
        (changed,) = ros_probe.set_parameters(node, max_velocity=NEW_VELOCITY)
        (bad,) = ros_probe.set_parameters(node, max_velocity=math.nan)
        changed_at = len(references)
        meanwhile = plan(distance=FIRST_DISTANCE)
        refused_start = plan(distance=1.0, start=True)
        assert ros_probe.spin_until(
            lambda: load_clients.stamp_ns(references.messages[-1].time_from_start) * 1e-9
            > first.journey_time + 0.2, 60.0)
        second = plan(distance=SECOND_DISTANCE, start=True)
        assert second.success, second.message
        ros_probe.wait_for_publisher(journeys, 2)
        assert ros_probe.spin_until(
            lambda: references.messages[-1].journey_id == second.journey_id
            and load_clients.stamp_ns(references.messages[-1].time_from_start) * 1e-9
            > second.journey_time + 0.2, 60.0)
    finally:
        ros_probe.set_parameters(node, max_velocity=CONFIG['max_velocity'])
        for inbox in (references, journeys):
            inbox.close()

    assert changed.successful, changed.reason
    assert not bad.successful and 'max_velocity' in bad.reason
    assert meanwhile.success and meanwhile.peak_velocity == NEW_VELOCITY, meanwhile.message
    assert not refused_start.success and 'still streaming' in refused_start.message
    announced = {m.journey_id: m for m in journeys.messages}
    old, new = announced[first.journey_id], announced[second.journey_id]
    assert (old.max_velocity, old.max_acceleration, old.max_jerk) == (2.5, 2.5, 10.0)
    assert (new.max_velocity, new.max_acceleration, new.max_jerk) == (NEW_VELOCITY, 2.5, 10.0)
    assert new.start_position == old.start_position + FIRST_DISTANCE

    streamed = [m for m in references.messages if m.journey_id in announced]
    assert load_clients.reference_problems(streamed, journeys.messages) == []
    after_change = [m for m in references.messages[changed_at:]
                    if m.journey_id == first.journey_id]
    assert max(abs(m.velocity) for m in after_change) > NEW_VELOCITY + 0.5  # still 2.5 m/s
    for journey_id, end in ((first.journey_id, FIRST_DISTANCE),
                            (second.journey_id, FIRST_DISTANCE + SECOND_DISTANCE)):
        last = [m for m in references.messages if m.journey_id == journey_id][-1]
        assert (last.jerk, last.acceleration, last.velocity) == (0.0, 0.0, 0.0)
        assert last.position == pytest.approx(old.start_position + end, abs=1e-12)
    assert max(abs(m.velocity) for m in references.messages
               if m.journey_id == second.journey_id) <= NEW_VELOCITY * LIMIT_SLACK


# ---------------------------------------------------------------- the library, fuzzed
ODD_VALUES = st.one_of(
    st.none(), st.booleans(), st.text(max_size=4), st.binary(max_size=4),
    st.complex_numbers(max_magnitude=1e3), st.fractions(), st.decimals(), st.integers(),
    st.sampled_from([10 ** 400, -10 ** 400, 2 ** 1024, 2 ** 64]),
    st.lists(st.floats(), max_size=3), st.tuples(st.floats()),
    st.dictionaries(st.text(max_size=1), st.integers(), max_size=1),
    st.builds(np.float64, st.floats()), st.builds(np.float32, st.floats(width=32)),
    st.builds(np.int64, ints64), st.builds(np.array, st.lists(st.floats(), max_size=3)),
    st.builds(object))
numbers = mostly(st.floats(0.1, 10.0))
arguments = st.one_of(numbers, numbers, numbers, ODD_VALUES)
# Floor counts stay small: flight_time_table is quadratic in them (see the report).
floor_counts = st.one_of(st.none(), st.integers(-3, 40),
                         st.sampled_from([10 ** 400, 2 ** 64, True, 2.5, '3', np.int64(3)]),
                         st.none() | st.text(max_size=2) | any_floats)
SAMPLE_CAP = 100_000  # the most samples this test lets sample_uniform make


def clear_error_or_value(function, *args, **kwargs):
    """Call ``function``; return (True, result), or (False, error) for a ValueError/TypeError.

    Any other exception propagates: the property test fails on it with its traceback.
    """
    try:
        return True, function(*args, **kwargs)
    except (ValueError, TypeError) as error:
        assert str(error).strip(), f'{type(error).__name__} without a message'
        return False, error


def assert_journey_sane(journey):
    """Assert a planned journey's invariants: finite time, limits kept, exact end state."""
    limits = journey.limits
    assert math.isfinite(journey.duration) and journey.duration >= 0.0
    switch = journey.switch_times
    assert np.all(np.diff(switch) >= 0.0) and switch[-1] == journey.duration
    assert journey.peak_velocity <= limits.max_velocity * LIMIT_SLACK
    assert journey.peak_acceleration <= limits.max_acceleration * LIMIT_SLACK
    end = journey.sample(np.array([journey.duration, journey.duration + 1.0]))
    np.testing.assert_array_equal(end.position, journey.distance, 'end position')
    np.testing.assert_array_equal(np.hstack(end[1:4]), 0.0, 'at rest at the end')


def check_samples(journey, sample, times):
    """Assert sampled states keep the limits; before 0 at rest at 0, after the end at d."""
    limits = journey.limits
    assert np.all(np.abs(sample.jerk) <= limits.max_jerk)
    assert np.all(np.abs(sample.acceleration) <= limits.max_acceleration * LIMIT_SLACK)
    assert np.all(np.abs(sample.velocity) <= limits.max_velocity * LIMIT_SLACK)
    times = np.asarray(times, dtype=np.float64)
    assert np.all(sample.position[times < 0.0] == 0.0)
    assert np.all(sample.position[times > journey.duration] == journey.distance)


def test_library_gives_values_or_clear_errors():
    """The library on arbitrary floats and odd types: a sane value or a clear error.

    LiftLimits, plan_journey, Journey.sample, sample_count, sample_uniform, journey_time and
    flight_time_table; a clear error is a ValueError or TypeError with a message.
    """
    default = LiftLimits(2.5, 1.0, 2.0)

    @fuzz_settings(800)
    @given(limits_args=st.tuples(arguments, arguments, arguments), distance=arguments,
           use_odd_limits=st.integers(0, 9).map(lambda k: k == 0), odd=ODD_VALUES,
           times=st.one_of(arguments, st.lists(numbers, max_size=6), st.lists(arguments,
                                                                              max_size=3)),
           period=arguments, max_samples=st.one_of(st.none(), st.integers(-2, 2000),
                                                   ODD_VALUES),
           distances=st.one_of(arguments, st.lists(numbers, max_size=5),
                               st.lists(st.lists(numbers, max_size=2), max_size=2)),
           start_delay=arguments,
           levels=st.one_of(st.none(), st.lists(arguments, max_size=8), ODD_VALUES),
           height=st.one_of(st.none(), arguments), floors=floor_counts)
    def values_or_clear_errors(limits_args, distance, use_odd_limits, odd, times, period,
                               max_samples, distances, start_delay, levels, height, floors):
        ok, limits = clear_error_or_value(LiftLimits, *limits_args)
        if ok:
            assert (limits.max_velocity, limits.max_acceleration, limits.max_jerk) == \
                tuple(float(value) for value in limits_args)
            assert all(math.isfinite(value) and value > 0.0 for value in limits_args)
        limits = odd if use_odd_limits else (limits if ok else default)
        ok, journey = clear_error_or_value(plan_journey, distance, limits)
        if ok:
            assert_journey_sane(journey)
            ok, sample = clear_error_or_value(journey.sample, times)
            if ok:
                check_samples(journey, sample, times)
            ok, count = clear_error_or_value(journey.sample_count, period)
            capped = (isinstance(max_samples, int) and not isinstance(max_samples, bool)
                      and max_samples < SAMPLE_CAP)
            if ok and (count <= SAMPLE_CAP or capped):
                ok, grid = clear_error_or_value(journey.sample_uniform, period, max_samples)
                if ok:
                    assert len(grid.time) == count and grid.time[-1] == journey.duration
                    assert np.all(np.diff(grid.time) > 0.0)
                    check_samples(journey, grid, grid.time)
        ok, times_out = clear_error_or_value(journey_time, distances, limits, start_delay)
        if ok:
            assert np.all(np.isfinite(times_out)) and np.all(np.asarray(times_out) >= 0.0)
        ok, rows = clear_error_or_value(flight_time_table, limits, levels, height, floors,
                                        start_delay)
        if ok:
            assert all(math.isfinite(value) for row in rows for value in row
                       if isinstance(value, float))

    values_or_clear_errors()


# The cases the fuzz found, one by one (each failed before its fix; see the report).
PAPER = LiftLimits(2.5, 1.0, 2.0)
HUGE_INT = 10 ** 400  # beyond float64: float() raises OverflowError, not ValueError


@pytest.mark.parametrize('call', [
    lambda: LiftLimits(HUGE_INT, 1.0, 2.0), lambda: plan_journey(HUGE_INT, PAPER),
    lambda: plan_journey(8.0, PAPER).sample(HUGE_INT),
    lambda: plan_journey(8.0, PAPER).sample_count(HUGE_INT),
    lambda: journey_time([1.0, HUGE_INT], PAPER), lambda: journey_time(1.0, PAPER, HUGE_INT),
    lambda: flight_time_table(PAPER, interfloor_height=3.0, floors=HUGE_INT),
    lambda: plan_journey(8.0, PAPER).sample_uniform(0.01, max_samples=Decimal('NaN')),
], ids=['LiftLimits', 'plan_journey', 'sample', 'sample_count', 'journey_time',
        'start_delay', 'floors', 'max_samples-NaN'])
def test_odd_numbers_are_clear_errors(call):
    """A huge int (or a Decimal NaN cap) is a ValueError/TypeError, not an OverflowError."""
    with pytest.raises((ValueError, TypeError), match=r'\S'):
        call()


def exact_duration(condition, distance, limits):
    """Return the paper's duration of a journey (s), worked out in 50 digits, as a float.

    A: d/v + v/a + a/j; C (too short for a or v): 4 (d / 2j)^(1/3).
    """
    with localcontext() as context:
        context.prec = 50
        d, (v, a, j) = Decimal(distance), (Decimal(limit) for limit in limits)
        if condition == 'A':
            return float(d / v + v / a + a / j)
        return float(4 * (d / (2 * j)) ** (Decimal(1) / 3))


@pytest.mark.parametrize('distance, limits, condition', [
    (5e-324, (2.5, 1.0, 2.0), 'C'),  # 0.5*d/j underflowed: duration 0, ended at 0, not at d
    (1.0, (1.0, 1.0, 7.07e-233), 'C'),  # t_jerk ** 3 raised OverflowError in LiftLimits
    (4.503599627370497e16, (2.5, 1.0, 3.0), 'A'),  # switch times rounded past the duration
])
def test_extreme_limits_plan_sane_journeys(distance, limits, condition):
    """Extreme but finite inputs the library plans: a sane journey of the paper's duration.

    Sane: it ends exactly at rest at d and its switch times never decrease.
    """
    journey = plan_journey(distance, LiftLimits(*limits))
    assert_journey_sane(journey)
    assert journey.condition == condition
    assert journey.duration == pytest.approx(exact_duration(condition, distance, limits),
                                             rel=1e-15)


@pytest.mark.parametrize('limits', [
    (5e-324, 1.0, 2.0),  # T1 underflowed: at d = 0 condition A, velocity 5e-324 at rest
    (2.5, 1e-300, 1e300),  # T1 underflowed: at d = 0 condition B, ZeroDivisionError
])
def test_limits_too_far_apart_for_float64_are_refused(limits):
    """Limits whose jerk time a / j underflows to 0 are a ValueError naming them."""
    v, a, j = limits
    with pytest.raises(ValueError, match=re.escape(
            f'limits v={v!r}, a={a!r}, j={j!r} are too far apart for float64 '
            '(speed_up_jerk_time underflows to 0)')):
        LiftLimits(*limits)


@pytest.mark.parametrize('distances, limits, start_delay', [
    (1e308, (1e-300, 1.0, 1.0), 0.0),  # plan_journey refuses this journey; journey_time: inf
    (1e308, (1.0, 1.0, 1.0), 1e308),  # the start delay overflowed the sum
])
def test_journey_time_refuses_what_float64_cannot_hold(distances, limits, start_delay):
    """journey_time never returns infinity: a time float64 cannot hold is a ValueError."""
    with pytest.raises(ValueError, match='m at these limits takes longer than float64 can hold'):
        journey_time(distances, LiftLimits(*limits), start_delay)


# ---------------------------------------------------------------- the CLI, fuzzed
CLI_WORDS = ('nan', 'inf', '-inf', '1e400', '-1e400', '0', '-0', '5e-324', '1e-320', '1e-300',
             '1e300', '-8', '8', '3.5', '0.01', '1e-9', '100', '-1', '', ' ', 'x', '1e', '0x10',
             '1_0', '--', '-', 'Infinity', '\u0661', '2.5', '1', '2')
CLI_FLAGS = ('-v', '-a', '-j', '--max-velocity', '--max-acceleration', '--max-jerk', '--json',
             '--period', '--max-samples', '-o', '--output', '--interfloor-height', '--floors',
             '--levels', '--start-delay', '--tolerance', '--max-gap', '--node',
             '--allow-no-journey', '--dpi', '-h', '--bogus')
# record is left out: with good arguments it records until a signal (its bad ones: below).
CLI_COMMANDS = ('plan', 'sample', 'table', 'check-bag', 'plot', 'bogus', '', '-h', '--json')
# sample and plot get this cap last, so a generated argv cannot ask for millions of rows.
CLI_SAMPLE_CAP = ['--max-samples', '2000']
# No control characters: argparse echoes a word with a newline in it over two lines.
argv_text = st.text(st.characters(blacklist_categories=('Cc', 'Cs')), max_size=6)
ERROR_LINE = re.compile(r'^lift-kinematics( [a-z-]+)?: error: \S.*$')


def assert_one_error_line(stderr):
    """Assert stderr is one error line, after argparse's usage lines if any; no traceback."""
    assert 'Traceback' not in stderr, stderr
    lines = stderr.rstrip('\n').split('\n')
    assert ERROR_LINE.match(lines[-1]), stderr
    assert sum(': error: ' in line for line in lines) == 1, stderr
    usage = lines[:-1]
    assert not usage or (usage[0].startswith('usage: ')
                         and all(line.startswith(' ') for line in usage[1:])), stderr


def run_cli(argv):
    """Run the CLI in-process; return (status, stdout, stderr); SystemExit(n) gives status n."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            status = cli_main(argv, out=out)
        except SystemExit as exit_:
            status = exit_.code
    return status, out.getvalue(), err.getvalue()


def test_cli_gives_output_or_one_line_errors(tmp_path, capsys):
    """Generated argv: exit 0, or SystemExit(2) with one error line; never an exception.

    Commands plan, sample, table, plot and check-bag (whose failed check exits 1 with a
    report), and no command or a wrong one.
    """
    paths = (str(tmp_path / 'out.csv'), str(tmp_path / 'out.png'), str(tmp_path),
             '/nonexistent/dir/file', '')
    tally = {}

    @fuzz_settings(500)
    @given(command=st.sampled_from(CLI_COMMANDS), words=st.lists(st.one_of(
        st.sampled_from(CLI_WORDS), st.sampled_from(CLI_FLAGS), st.sampled_from(paths),
        st.floats().map(repr), st.integers(-300, 300).map(str), argv_text), max_size=8))
    def output_or_error(command, words):
        argv = [command, *words] + (CLI_SAMPLE_CAP if command in ('sample', 'plot') else [])
        note(f'argv {argv!r}')
        status, out, err = run_cli(argv)
        tally[status] = tally.get(status, 0) + 1
        if status == 2:
            assert_one_error_line(err)
        elif status == 1:
            assert command == 'check-bag' and out.startswith('FAIL'), (status, out, err)
        else:
            assert status == 0 and 'Traceback' not in err, (status, err)

    output_or_error()
    report(capsys, f'CLI fuzz: exit statuses {tally}')


@pytest.mark.parametrize('argv', [
    ['record'], ['record', 'bag', '--duration', '-1'], ['record', 'bag', '--duration', 'nan'],
    ['record', 'bag', '--storage', 'zip'], ['record', 'bag', '--node', '1bad'],
    ['plot', '3'], ['plot', '3', '-o', 'x.png', '--dpi', '0'],
    ['plot', '3', '-o', 'x.png', '--dpi', '-5'], ['plot', '3', '-o', 'x.png', '--dpi', '100000'],
    ['plot', '3', '-o', 'x.png', '--period', '0'],
    ['plot', '3', '-o', '/nonexistent/dir/x.png', '--period', '0.5'],
])
def test_cli_bad_record_and_plot_arguments(argv, tmp_path, monkeypatch):
    """Bad arguments of record and plot are one-line errors with status 2.

    Not fuzzed: record with good arguments records until a signal; plot draws (slow).
    """
    monkeypatch.chdir(tmp_path)
    status, _, err = run_cli(argv)
    assert status == 2, err
    assert_one_error_line(err)


def test_console_script_bad_arguments_print_no_traceback():
    """The installed console script with bad arguments: status 2, one error line, no traceback."""
    script = Path(sys.executable).with_name('lift-kinematics')
    for argv in (['plan', 'nan', '-v', '-1'], ['table', '--floors', 'x'],
                 ['sample', '8', '--period', '1e-300']):
        done = subprocess.run([str(script), *argv], capture_output=True, text=True, timeout=120,
                              stdin=subprocess.DEVNULL)
        assert done.returncode == 2, (argv, done.stderr)
        assert_one_error_line(done.stderr)
