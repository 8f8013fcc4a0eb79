"""Tests of ``lift-kinematics record`` and ``check-bag`` (recorder, bag_read, bag_check).

Real node runs are recorded by the record command (a subprocess, as a user runs it) into
bags under pytest's tmp dirs, in both storages, and checked by check-bag, the standard
outputs (joint_states, velocity_command, joint_trajectory) too. Tampered copies of a recorded
bag (made with rosbags' reader and writer) must fail, saying why. The golden bag in
test/golden/ was recorded once by the node; its values must keep matching the library.

The nodes run through conftest's fixtures (its ROS_DOMAIN_ID and loopback settings). All
but one run under sim time, each on a /clock of its own that the test ticks in lockstep with
the node's stream (sim_clock.py) and with its recorders (RecordedClock): journeys run as fast
as the processes keep up, with no timer starved on a loaded machine and no message lost by a
recorder that falls behind. The late-recorder, --duration and SIGKILL tests record a node in
real time (the stream as users record it), at the end of the module. The record command runs
as a ``python -m lift_kinematics.cli`` subprocess; check-bag in this process, except in
test_check_bag_command_line_errors. The golden bag is re-recorded by
``tools/record_golden.py`` (see test/golden/README.md).
"""

import contextlib
import dataclasses
import functools
import io
import json
import pathlib
import re
import signal
import sqlite3
import subprocess
import sys
import time
import types

from support.car_client import CarClient
from lift_kinematics import cli
from lift_kinematics.bags import typestore as bag_types
from lift_kinematics.ros import topics
from lift_kinematics.ros.share import share_directory
from lift_kinematics.bags.check import check_bag
from lift_kinematics.plan.journey import LiftLimits, plan_journey
from lift_kinematics.plan.move import MotionState, plan_move, plan_stop, stopping_position
from lift_kinematics.ros.outputs import SWITCHES
from support.nodes import report as measure
from support.load_clients import stamp_ns
from support.jtc_quintic import sample_points
from lift_kinematics_interfaces.msg import Journey
import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
from support.sim_clock import SimClock
from support.bags import (
    _options, check_report, copy_bag, fresh_lift, Lift, NODE, OUTPUT_STREAMS, BAG_RATINGS,
    read_bag, RecordedClock, Recording, REST_AFTER, REST_BEFORE, stamp_s, TIMEOUT,
    TOPIC_REFERENCE)
from support.constants import GOLDEN, NS

TOPIC_VELOCITY = NODE + '/reference_velocity'
TOPIC_JOURNEY = NODE + '/journey'
TOPIC_STATES = NODE + '/joint_states'
TOPIC_COMMAND = NODE + '/velocity_command'
TOPIC_TRAJECTORY = NODE + '/joint_trajectory'
OUTPUTS = (TOPIC_STATES, TOPIC_COMMAND, TOPIC_TRAJECTORY)

# Journeys as (d, v, a, j) in m, m/s, m/s^2, m/s^3, short so the suite stays fast.
SCENARIOS = {
    'condition_A': [(2.0, 2.0, 4.0, 16.0)],
    'condition_B': [(1.0, 5.0, 2.0, 8.0)],
    'condition_C': [(0.1, 5.0, 2.0, 8.0)],
    'downward': [(-1.0, 5.0, 2.0, 8.0)],
    'slow_lift_a2_gt_vj': [(1.0, 0.5, 1.0, 1.0)],
    'back_to_back': [(1.0, 5.0, 2.0, 8.0), (-0.1, 5.0, 2.0, 8.0), (2.0, 2.0, 4.0, 16.0)],
}
# The golden bag's journeys [(d, v, a, j)], as tools/record_golden.py records them.
GOLDEN_JOURNEYS = [tuple(j) for j in json.loads((GOLDEN.parent / 'journeys.json').read_text())]
# Its goals, then: each a goal, then a re-target, cancel or stop (test/golden/goals.json).
GOLDEN_GOALS = json.loads((GOLDEN.parent / 'goals.json').read_text())


# --- processes: the node (conftest's start_lift_node), the record command ---------------


def _sim_node(start_lift_node, name, **params):
    """Start node ``name`` under sim time, on a clock of its own; return (process, clock topic).

    Each sim-time node here listens to /clock remapped to ``/<name>/clock``, so a clock
    ticked for one node never drives another. ``params`` override BAG_RATINGS and the config.
    """
    topic = f'/{name}/clock'
    process = start_lift_node(name, params={**BAG_RATINGS, 'use_sim_time': True, **params},
                              extra_args=('-r', f'/clock:={topic}'))
    return process, topic


# Markers are not recorded, and building them costs the node at every tenth tick: off on the
# nodes of one test. The journey bags' node keeps them, for
# test_outputs_are_recorded_with_their_types_and_qos to see that they are not recorded.
NO_MARKERS = {SWITCHES['markers']: False}


def _sim_lift(start_lift_node, ros_probe, name, step_ns=SimClock.STEP_NS, **params):
    """Start a node of its own under sim time (see :func:`_sim_node`); return its Lift.

    :param step_ns: the clock's step (ns): one tick of the node's timer (1 / publish_rate)
    """
    process, topic = _sim_node(start_lift_node, name, **{**NO_MARKERS, **params})
    return Lift(ros_probe, process, RecordedClock(ros_probe, topic, step_ns))


@pytest.fixture(scope='module')
def lift(start_lift_node, ros_probe):
    """Return the module's node in real time (the stream as users record it)."""
    return fresh_lift(start_lift_node, ros_probe, 'live_car')


# How each storage's recorder of a scenario is stopped: both signals are covered.
STOP_SIGNALS = {'mcap': signal.SIGINT, 'sqlite3': signal.SIGTERM}


def record(lift, outputs, journeys):
    """Record ``journeys`` run by the node into a bag per storage; return the responses.

    :param outputs: {storage: bag path}. The recorders run side by side (under sim time the
        node's timer waits for its clock, so they cannot starve it), each stopped by its
        storage's STOP_SIGNALS signal once it has taken all the node published.
    """
    recordings = {storage: Recording(path, '--storage', storage, driver=lift)
                  for storage, path in outputs.items()}
    try:
        for recording in recordings.values():
            recording.wait_ready()
            recording.wait_streams(lift)
        responses = lift.run(journeys)
    finally:
        for storage, recording in recordings.items():  # side by side, as they ran
            recording.send(STOP_SIGNALS[storage])
        codes = {storage: recording.stop(STOP_SIGNALS[storage])
                 for storage, recording in recordings.items()}
    for storage, recording in recordings.items():
        text = recording.output_text()
        assert codes[storage] == 0, text
        assert f'stopped on {STOP_SIGNALS[storage].name}' in text, text
        assert 'Traceback' not in text, text
    return responses


@dataclasses.dataclass
class RecordedBag:
    """A bag recorded here and only read (copies are made to change it)."""

    path: pathlib.Path
    responses: list  # PlanJourney responses of the journeys it holds, in order

    @functools.cached_property
    def check_output(self):
        """(exit code, stdout) of ``check-bag PATH``, run once."""
        return _check_command(self.path)


# The journey bags: the single-journey scenarios in one bag per storage, then back_to_back in
# bags of its own (``recorded``'s, which the tampering tests copy: small, and beginning at rest
# after the node's earlier journeys, journey_id > 0).
JOURNEY_BAGS = [[name for name in SCENARIOS if name != 'back_to_back'], ['back_to_back']]


@pytest.fixture(scope='module')
def journey_bags(start_lift_node, ros_probe, tmp_path_factory):
    """Return {(scenario, storage): (RecordedBag, the scenario's responses)}, JOURNEY_BAGS.

    One node under sim time, of the default name (its topics are /lift_kinematics/..., what
    ``record`` records by default), runs every scenario; it is stopped at the end.
    """
    process, topic = _sim_node(start_lift_node, NODE[1:])
    lift = Lift(ros_probe, process, RecordedClock(ros_probe, topic))
    bags = {}
    for names in JOURNEY_BAGS:
        folder = tmp_path_factory.mktemp(names[0])
        outputs = {storage: folder / storage for storage in topics.STORAGES}
        responses = record(lift, outputs, [j for name in names for j in SCENARIOS[name]])
        for storage, path in outputs.items():
            bag = RecordedBag(path, responses)
            done = 0
            for name in names:
                bags[name, storage] = bag, responses[done:done + len(SCENARIOS[name])]
                done += len(SCENARIOS[name])
    lift.stop()
    return bags


@pytest.fixture(scope='module')
def recorded(journey_bags):
    """Return the back-to-back journeys' mcap bag, for the tampering tests (only copied)."""
    bag, _ = journey_bags['back_to_back', 'mcap']
    return bag


# --- reading and rewriting bags with rosbags, independently of the checker ---------------


def _journey_ids(responses):
    return [r.journey_id for r in responses]


# --- recording real runs --------------------------------------------------------------------

def _set_points_line(text, journey_id):
    """Return check-bag's line on the set-points of journey ``journey_id`` (after its title)."""
    lines = text.splitlines()
    title = lines.index(f'  journey {journey_id} set-points:')
    return lines[title + 1]


@pytest.mark.parametrize('storage', topics.STORAGES)
@pytest.mark.parametrize('scenario', SCENARIOS)
def test_recorded_runs_pass_check_bag(journey_bags, scenario, storage):
    journeys = SCENARIOS[scenario]
    bag, responses = journey_bags[scenario, storage]
    path = bag.path

    # The command line: exit 0 (no problem, not cut) and PASS, nothing on stderr.
    code, text = bag.check_output
    assert code == 0 and 'PASS:' in text, text

    # What was checked: each journey planned as the library plans it, set-points up to arrival.
    assert f'bag {path}: {storage},' in text
    for (d, v, a, j), response in zip(journeys, responses, strict=True):
        planned = plan_journey(d, LiftLimits(v, a, j))
        assert response.condition == planned.condition
        assert (f'journey {response.journey_id}: condition {planned.condition}, '
                f'd = {d:+.6g} m') in text
        assert f'of {planned.duration:.3f} s (complete)' in _set_points_line(
            text, response.journey_id), text
    if scenario.startswith('condition_'):
        assert responses[0].condition == scenario[-1]
    if scenario == 'slow_lift_a2_gt_vj':
        v, a, j = journeys[0][1:]
        assert a * a > v * j and responses[0].condition == 'A'

    # Independently of the checker: the bag holds the journeys, set-points and velocities.
    topics = read_bag(path)
    recorded_ids = {m.journey_id for _, m in topics[TOPIC_JOURNEY]}
    assert set(_journey_ids(responses)) <= recorded_ids
    streamed = {m.journey_id for _, m in topics[TOPIC_REFERENCE]}
    assert set(_journey_ids(responses)) <= streamed
    # One value per set-point while the car moves (check-bag pairs each with its own). At
    # rest before the journeys they may differ: each of the recorder's subscriptions gets a
    # backlog of its own when it matches (seen: 38 set-points 0.38 s late, 3 velocities).
    moving = sum(m.velocity != 0.0 for _, m in topics[TOPIC_REFERENCE])
    moving_values = sum(m.data != 0.0 for _, m in topics[TOPIC_VELOCITY])
    assert moving > 50 and abs(moving_values - moving) <= 3, (moving_values, moving)
    # The standard outputs were recorded, and checked against the set-points: a trajectory
    # for each journey (a slow lift's drops its zero-length phases), stamped with its start,
    # followed by them all.
    assert f' of {len(topics[TOPIC_STATES])} joint states have the stamp of a set-point' in text
    assert f' of {len(topics[TOPIC_COMMAND])} values equal the velocity of their own' in text
    trajectories = len(topics[TOPIC_TRAJECTORY])
    assert trajectories >= len(journeys), text
    assert {stamp_ns(r.start_time) for r in responses} <= {
        stamp_ns(m.header.stamp) for _, m in topics[TOPIC_TRAJECTORY]}
    assert f'{TOPIC_TRAJECTORY}: {trajectories} of {trajectories} trajectories follow' in text


def test_bag_embeds_definitions_and_hashes_as_rosbag2(recorded):
    """Each topic carries its msgdef text and the RIHS01 hash rosidl computed for the type."""
    share = share_directory(topics.INTERFACE_PACKAGE)
    with AnyReader([recorded.path]) as reader:
        by_topic = {c.topic: c for c in reader.connections}
    for topic, msgtype in ((TOPIC_REFERENCE, topics.REFERENCE_TYPE),
                           (TOPIC_JOURNEY, topics.JOURNEY_TYPE)):
        connection = by_topic[topic]
        assert connection.msgtype == msgtype
        rosidl = json.loads((share / 'msg' / (msgtype.rsplit('/', 1)[1] + '.json')).read_text())
        assert connection.digest == rosidl['type_hashes'][0]['hash_string']
        fields = connection.msgdef.data.split('=' * 80, 1)[0]  # constants, then the fields
        assert fields.startswith({topics.REFERENCE_TYPE: 'std_msgs/Header header\n',
                                  topics.JOURNEY_TYPE: 'uint8 JOURNEY=1\n'}[msgtype])
        assert '\nstd_msgs/Header header\n' in '\n' + fields
        assert '\nMSG: builtin_interfaces/Time\n' in connection.msgdef.data
    journey_qos = by_topic[TOPIC_JOURNEY].ext.offered_qos_profiles
    assert journey_qos and journey_qos[0].durability.name == 'TRANSIENT_LOCAL'
    assert by_topic[TOPIC_REFERENCE].ext.offered_qos_profiles[0].reliability.name == 'RELIABLE'


def test_record_refuses_an_existing_output(tmp_path):
    result = subprocess.run(
        [sys.executable, '-m', 'lift_kinematics.cli', 'record', str(tmp_path)],
        capture_output=True, text=True, timeout=TIMEOUT, stdin=subprocess.DEVNULL)
    assert result.returncode == 2  # a bad argument (docs/cli.md)
    assert result.stderr == (f'lift-kinematics record: error: OUTPUT {tmp_path} exists '
                             'already: record writes a new bag directory\n')


# --- correct recordings that today's node makes: re-homes, low rates, restarts ---------------
# Each node of its own under sim time, started while its recorder starts.

@contextlib.contextmanager
def _recording(path, *options):
    """Yield a :class:`Recording` into ``path``, stopped with SIGINT at the end (exit 0)."""
    recording = Recording(path, *options)
    try:
        yield recording
    finally:
        code = recording.stop()
    assert code == 0, recording.output_text()


def _rehome(lift, position):
    """Set start_position at rest and wait until the stream shows the car there."""
    (result,) = lift.probe.set_parameters(lift.process.fqn, start_position=position)
    assert result.successful, result.reason
    lift.wait_until(lambda: lift.stream.messages[-1].journey_id == 0 and (
        lift.stream.messages[-1].position == position), f'not re-homed to {position} m')


def _command(*argv):
    """Run ``lift-kinematics ARGV`` as the command line does; return (exit code, stdout).

    In this process (lift_kinematics.cli.main, what the console script calls): an
    interpreter of its own costs seconds. test_check_bag_command_line_errors runs check-bag
    as a process, test_recorder_killed_loses_at_most_two_seconds reindex.
    """
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err):
        code = cli.main([str(arg) for arg in argv], out=out)
    assert not err.getvalue(), err.getvalue()
    return code, out.getvalue()


def _check_command(path, *options):
    """Run ``check-bag PATH OPTIONS`` in this process (:func:`_command`)."""
    return _command('check-bag', path, *options)


def test_rehomes_before_and_between_journeys_pass(start_lift_node, ros_probe, tmp_path):
    with _recording(tmp_path / 'rehome', '--node', '/rehome_car') as recording:
        lift = recording.driver = _sim_lift(start_lift_node, ros_probe, 'rehome_car')
        recording.wait_ready()
        recording.wait_streams(lift)
        lift.advance(0.2)  # some rest at the configured start_position first
        _rehome(lift, 2.5)
        lift.advance(0.1)
        first, = lift.run([(1.0, 5.0, 2.0, 8.0)])
        _rehome(lift, -1.0)
        lift.advance(0.1)
        second, = lift.run([(0.5, 5.0, 2.0, 8.0)])
    lift.stop()
    code, text = _check_command(tmp_path / 'rehome')
    assert code == 0, text
    assert (first.journey_id, second.journey_id) == (1, 2)
    assert 'journey 1: condition B, d = +1 m from 2.5 m' in text
    assert 'journey 2: condition B, d = +0.5 m from -1 m' in text
    assert 're-homed to 2.5 m' in text and 're-homed to -1.0 m' in text


def test_one_hertz_stream_passes(start_lift_node, ros_probe, tmp_path):
    """publish_rate 1 Hz (its lowest): one step is 1 s, so a fixed 0.5 s gap bound fails it."""
    with _recording(tmp_path / 'slow', '--node', '/slow_car',
                    '--storage', 'sqlite3') as recording:
        lift = recording.driver = _sim_lift(start_lift_node, ros_probe, 'slow_car',
                                            step_ns=NS, publish_rate=1.0)
        recording.wait_ready()
        recording.wait_streams(lift)
        response, = lift.run([(2.0, 1.0, 1.0, 2.0)])
        lift.wait_progress(response.journey_id, response.journey_time + 2.0)
    lift.stop()
    code, text = _check_command(tmp_path / 'slow')
    assert code == 0, text
    rate = float(text.split('stream by header stamps: ', 1)[1].split(' Hz', 1)[0])
    assert rate == 1.0, text  # a tick of the node's timer each step of its clock
    # A lost set-point (one 2 s step) is still a gap at this rate.
    path = copy_bag(tmp_path / 'slow', tmp_path / 'lost', lambda topic, i, m: None if (
        topic.endswith('/reference') and i == 3) else m)
    report, text = check_report(path)
    gaps = [p for p in report.problems if p.startswith('gaps longer than ')]
    assert len(gaps) == 1 and '(1): ' in gaps[0], text
    assert float(gaps[0].split('(1): ', 1)[1].split(' s', 1)[0]) == 2.0, text


def test_bag_across_a_node_restart_passes(start_lift_node, ros_probe, tmp_path):
    """The node is stopped and started again while recording: journey ids start again at 1."""
    with _recording(tmp_path / 'restart', '--node', '/restart_car') as recording:
        lift = recording.driver = _sim_lift(start_lift_node, ros_probe, 'restart_car')
        recording.wait_ready()
        recording.wait_streams(lift)
        before = lift.run([(1.0, 5.0, 2.0, 8.0), (-0.5, 5.0, 2.0, 8.0)])
        clock = lift.stop(keep_clock=True)
        process, _ = _sim_node(start_lift_node, 'restart_car')
        lift = recording.driver = Lift(ros_probe, process, clock)
        after = lift.run([(0.3, 5.0, 2.0, 8.0)])
        # The recorder may match the new node's publishers only now: its journey message
        # (transient local) tells when; the stream then goes on at rest with journey_id 1.
        recording.wait_line('record: journey 1 ', count=2)
        lift.wait_progress(1, lift.progress(1) + 0.3)
    lift.stop()
    assert _journey_ids(before) == [1, 2] and _journey_ids(after) == [1]
    code, text = _check_command(tmp_path / 'restart')
    assert code == 0, text
    assert 'node restarted: journey ids start again at 1' in text
    assert text.count('journey 1: condition') == 2


@pytest.mark.parametrize('argv, unwanted', [
    (['plan', '8'], ('rosbags', 'rclpy')),
    (['sample', '1', '--period', '0.5'], ('rosbags', 'rclpy')),
    (['table', '--interfloor-height', '3', '--floors', '2'], ('rosbags', 'rclpy')),
    (['check-bag', str(GOLDEN)], ('rclpy',)),
])
def test_commands_import_only_what_they_use(argv, unwanted):
    """The pure commands load neither rosbags nor rclpy; check-bag loads no rclpy."""
    code = ('import io, sys\n'
            'from lift_kinematics.cli import main\n'
            f'status = main({argv!r}, out=io.StringIO())\n'
            'print(status, sorted({m.split(".")[0] for m in sys.modules}))\n')
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                            timeout=TIMEOUT, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stderr
    status, modules = result.stdout.split(' ', 1)
    assert status in ('0', 'None'), result.stdout
    for name in unwanted:
        assert f"'{name}'" not in modules, f'{argv[0]} imports {name}'
    if argv[0] == 'check-bag':
        assert "'rosbags'" in modules  # the test sees imports at all


# --- tampered bags fail, saying why ---------------------------------------------------------

def _tamper(topic_suffix, index, **changes):
    """Return a copy_bag transform that changes message ``index`` of the topic."""
    def transform(topic, i, message):
        if topic.endswith(topic_suffix) and i == index:
            return dataclasses.replace(message, **changes)
        return message
    return transform


def _middle_of_journey(recorded, which=0):
    """Index on ~/reference of a set-point in the middle of recorded journey ``which``.

    The last journey (``which=-1``) lies over 150 set-points from the recording's start,
    beyond the reach of what a delivery burst at the start does to the pairing of velocity
    values (the pairing's local medians span 50 values).
    """
    journey = recorded.responses[which]
    for index, (_, m) in enumerate(read_bag(recorded.path)[TOPIC_REFERENCE]):
        if m.journey_id == journey.journey_id and m.time_from_start.nanosec > 400_000_000:
            return index, m
    raise AssertionError('the recorded journey has no set-point at t > 0.4 s')


@pytest.mark.parametrize('storage', topics.STORAGES)
def test_faithful_copy_passes(recorded, tmp_path, storage):
    report, text = check_report(copy_bag(recorded.path, tmp_path / 'copy', storage=storage))
    assert not report.problems, text


def test_changed_velocity_fails(recorded, tmp_path):
    index, message = _middle_of_journey(recorded)
    wrong = message.velocity + 1e-6
    path = copy_bag(recorded.path, tmp_path / 'bad',
                    _tamper('/reference', index, velocity=wrong))
    report, text = check_report(path)
    assert report.problems
    journey_id = recorded.responses[0].journey_id
    problem = next(p for p in report.problems if p.startswith(f'journey {journey_id}: velocity'))
    assert 'out of tolerance in 1 of' in problem
    assert f'message #{index} on {TOPIC_REFERENCE}' in problem
    assert f'expected {message.velocity!r} m/s, found {wrong!r} m/s' in problem
    # The unchanged ~/reference_velocity value no longer matches its set-point either.
    assert any('differ from the velocity of their own set-point' in p for p in report.problems)


def test_changed_position_and_jerk_fail(recorded, tmp_path):
    index, message = _middle_of_journey(recorded)
    path = copy_bag(recorded.path, tmp_path / 'bad',
                    _tamper('/reference', index, position=message.position + 0.01,
                            jerk=-message.jerk or 1.0))
    report, text = check_report(path)
    assert any(' position out of tolerance in 1 of' in p for p in report.problems), text
    assert any(' jerk out of tolerance in 1 of' in p for p in report.problems), text


def test_changed_reference_velocity_topic_fails(recorded, tmp_path):
    _, message = _middle_of_journey(recorded)
    values = [m.data for _, m in read_bag(recorded.path)[TOPIC_VELOCITY]]
    index = values.index(message.velocity)  # the value published with that set-point
    path = copy_bag(recorded.path, tmp_path / 'bad',
                    _tamper('/reference_velocity', index, data=message.velocity + 0.5))
    report, text = check_report(path)
    assert len(report.problems) == 1, text
    assert 'values that differ from the velocity of their own set-point (1)' in (
        report.problems[0])
    assert (f'message #{index} on {TOPIC_VELOCITY} (log time ' in report.problems[0]
            and f'found {message.velocity + 0.5!r} m/s' in report.problems[0])


def test_missing_journey_message_fails(recorded, tmp_path):
    dropped = recorded.responses[1].journey_id
    path = copy_bag(recorded.path, tmp_path / 'bad', lambda topic, i, m: None if (
        topic == TOPIC_JOURNEY and m.journey_id == dropped) else m)
    report, text = check_report(path)
    assert any(p.startswith(f'journey {dropped}: no ~/journey message in the bag, so its ')
               and 'cannot be checked' in p for p in report.problems), text


@pytest.mark.parametrize('field, value', [
    ('condition', 'C'), ('journey_time', 1.0), ('switch_times', np.array([0.25, 0.5])),
    ('peak_velocity', 5.0)])
def test_changed_journey_message_fails(recorded, tmp_path, field, value):
    target = recorded.responses[0].journey_id
    planned = plan_journey(*SCENARIOS['back_to_back'][0][:1],
                           LiftLimits(*SCENARIOS['back_to_back'][0][1:]))
    expected = {
        'condition': f"condition: expected {planned.condition!r}, found 'C'",
        'journey_time': f'journey_time: expected {planned.duration!r} s, found 1.0 s',
        'switch_times': (f'switch_times: expected {planned.switch_times.tolist()} s, found '
                         '[0.25, 0.5] s'),
        'peak_velocity': f'peak_velocity: expected {planned.peak_velocity!r} m/s, found 5.0',
    }[field]

    def transform(topic, i, message):
        if topic == TOPIC_JOURNEY and message.journey_id == target:
            return dataclasses.replace(message, **{field: value})
        return message
    report, text = check_report(copy_bag(recorded.path, tmp_path / 'bad', transform))
    assert any(p.startswith(f'journey {target} (~/journey message at log time')
               and expected in p for p in report.problems), text


def test_wrong_start_position_fails(recorded, tmp_path):
    """A journey that does not start where the car stood breaks the chain and positions.

    The journey after it then does not continue it either: both are named.
    """
    target = recorded.responses[1].journey_id
    where = recorded.responses[0].start_position + SCENARIOS['back_to_back'][0][0]

    def transform(topic, i, message):
        if topic == TOPIC_JOURNEY and message.journey_id == target:
            return dataclasses.replace(message, start_position=message.start_position + 1.0)
        return message
    report, text = check_report(copy_bag(recorded.path, tmp_path / 'bad', transform))
    assert any(p.startswith(f'journey {target}: start_position {where + 1.0!r} m, but the '
                            f'reference at its start was {where!r} m (journey {target - 1} at t')
               and p.endswith('since its start, at rest after its arrival)')
               for p in report.problems), text
    assert any(p.startswith(f'journey {target + 1}: start_position ') for p in report.problems)
    assert any(p.startswith(f'journey {target}: position out of tolerance')
               for p in report.problems), text


def test_changed_velocity_next_to_a_stall_fails(recorded, tmp_path):
    """A stall (both topics silent for a while) excuses no wrong ~/reference_velocity value."""
    index, message = _middle_of_journey(recorded)
    values = [m.data for _, m in read_bag(recorded.path)[TOPIC_VELOCITY]]
    v_index = values.index(message.velocity)  # the value published with that set-point

    def stall(topic, i, m):
        if topic.endswith('/reference_velocity'):
            if i == v_index:
                return dataclasses.replace(m, data=m.data + 0.5)
            return None if v_index < i <= v_index + 30 else m
        return None if topic.endswith('/reference') and index < i <= index + 30 else m

    report, text = check_report(copy_bag(recorded.path, tmp_path / 'stall', stall), max_gap=1.0)
    assert len(report.problems) == 1, text
    assert report.problems[0].startswith(f'{TOPIC_VELOCITY} values that differ from the '
                                         'velocity of their own set-point (1): '), text


def test_stretches_lost_in_one_stall_but_a_message_apart_pass(recorded, tmp_path):
    """Both topics lose a stretch in one stall, a message apart: the value left alone passes.

    As a recorder at a load did (a clean-clone run, 26 messages): ~/reference_velocity loses
    the values of set-points k..k+11 and ~/reference the set-points k+1..k+12, so the value
    of set-point k+12 arrives while that set-point was lost. It is counted as not paired; a
    wrong value a few messages later still fails.
    """
    index, message = _middle_of_journey(recorded, -1)
    values = [m.data for _, m in read_bag(recorded.path)[TOPIC_VELOCITY]]
    v_index = values.index(message.velocity)  # the value published with set-point ``index``
    lost = 12

    def stall(changed):
        def transform(topic, i, m):
            if topic.endswith('/reference_velocity'):
                if i == v_index + lost + 4 and changed:
                    return dataclasses.replace(m, data=m.data + 0.5)
                return None if v_index <= i < v_index + lost else m
            return None if topic.endswith('/reference') and index < i <= index + lost else m
        return transform

    report, text = check_report(copy_bag(recorded.path, tmp_path / 'stall', stall(False)))
    assert not report.problems, text
    line = next(line for line in text.splitlines() if line.startswith(f'  {TOPIC_VELOCITY}:'))
    assert ' not paired (' in line, text  # that value (and any its log time leaves unsure)
    report, text = check_report(copy_bag(recorded.path, tmp_path / 'changed', stall(True)))
    assert len(report.problems) == 1, text
    assert report.problems[0].startswith(f'{TOPIC_VELOCITY} values that differ from the '
                                         'velocity of their own set-point (1): '), text


@pytest.mark.parametrize('topic, lag', [(TOPIC_VELOCITY, 1), (TOPIC_VELOCITY, 5),
                                        (TOPIC_COMMAND, 1)])
def test_velocity_values_lagging_their_set_points_fail(recorded, tmp_path, topic, lag):
    """Each value is the velocity of the set-point ``lag`` before its own: all moving ones fail.

    ~/reference_velocity and ~/velocity_command are paired with their set-points alike. The
    old pairing (any of the 25 set-points either side) passed a lag of up to 250 ms.
    """
    messages = [m for _, m in read_bag(recorded.path)[topic]]
    values = [float(np.squeeze(m.data)) for m in messages]

    def lagging(name, i, message):
        if name == topic and i >= lag:
            return dataclasses.replace(message, data=messages[i - lag].data)
        return message
    report, text = check_report(copy_bag(recorded.path, tmp_path / 'lag', lagging))
    moved = sum(values[i] != values[i - lag] for i in range(lag, len(values)))
    assert moved > 50
    assert len(report.problems) == 1, text
    title = f'{topic} values that differ from the velocity of their own set-point ('
    assert report.problems[0].startswith(title), text
    failed = int(report.problems[0][len(title):].split(')', 1)[0])
    # Most: where the two topics' delivery wobbles (a loaded machine), the pairing follows
    # log time and some values go unpaired instead. With the standard outputs recorded too,
    # one recorder thread takes four 100 Hz streams in turn, and a value is logged nearer the
    # next set-point more often: 76-78 % of the moving values failed in runs at load 3 and
    # 11 (over 80 % with two streams).
    assert 0.7 * moved <= failed <= moved, text
    assert 'but its set-point has' in report.problems[0]


@pytest.mark.parametrize('topic_suffix', ['/reference_velocity', '/reference',
                                          '/joint_states', '/velocity_command'])
def test_a_message_lost_on_one_topic_passes(recorded, tmp_path, topic_suffix):
    """One message lost on one topic (DDS may drop one under load): the rest still pair up."""
    outputs = ('/joint_states', '/velocity_command')
    index, _ = _middle_of_journey(recorded, -1 if topic_suffix in outputs else 0)
    path = copy_bag(recorded.path, tmp_path / 'lost', lambda topic, i, m: None if (
        topic.endswith(topic_suffix) and i == index) else m)
    report, text = check_report(path)
    assert not report.problems, text
    kept = read_bag(path)
    for topic in (TOPIC_VELOCITY, TOPIC_COMMAND):
        assert f' of {len(kept[topic])} values equal the velocity of their own set-point' in text
    # A joint state whose set-point was lost is excused, by stamps alone.
    lost = ' 1 where ~/reference lost its set-point' in text
    assert lost == (topic_suffix == '/reference'), text


def test_dropped_set_points_are_reported_as_a_gap(recorded, tmp_path):
    index, _ = _middle_of_journey(recorded)
    path = copy_bag(recorded.path, tmp_path / 'gap', lambda topic, i, m: None if (
        topic.endswith('/reference') and index <= i < index + 60) else m)
    report, text = check_report(path)
    assert any(p.startswith("gaps longer than the stream's period + 0.5 s in the ~/reference "
                            'stream by header stamps (set-points missing) (1): ')
               for p in report.problems), text
    assert not check_bag(path, _options(max_gap=1.0)).problems


@pytest.mark.parametrize('storage', topics.STORAGES)
@pytest.mark.parametrize('keep', [0.3, 0.9])
def test_truncated_file_fails(recorded, tmp_path, storage, keep):
    path = copy_bag(recorded.path, tmp_path / 'cut', storage=storage)
    storage_file = next(p for p in path.iterdir() if p.suffix in ('.mcap', '.db3'))
    size = storage_file.stat().st_size
    with storage_file.open('r+b') as f:
        f.truncate(int(size * keep))
    for target in (path, storage_file):
        report, text = check_report(target)
        assert len(report.problems) == 1, text
        assert 'truncated or corrupt' in report.problems[0], text


def test_garbage_and_missing_files_fail(tmp_path):
    (tmp_path / 'garbage').mkdir()
    (tmp_path / 'garbage' / 'metadata.yaml').write_text('rosbag2_bagfile_information: [\n')
    report, _ = check_report(tmp_path / 'garbage')
    assert 'cannot read' in report.problems[0]
    report, _ = check_report(tmp_path / 'nothing')
    assert report.problems == [f'{tmp_path / "nothing"} does not exist']
    (tmp_path / 'no_metadata').mkdir()
    report, _ = check_report(tmp_path / 'no_metadata')
    assert report.problems == [f'{tmp_path / "no_metadata"} holds no bag: no metadata.yaml and no '
                               'storage file (.db3 or .mcap)']


def test_corrupt_message_fails(recorded, tmp_path):
    """A message whose bytes were cut is reported by number, not as a traceback."""
    path = copy_bag(recorded.path, tmp_path / 'copy', storage='sqlite3')
    database = next(path.glob('*.db3'))
    with sqlite3.connect(database) as db:
        (row,) = db.execute('SELECT messages.id FROM messages JOIN topics ON topic_id = '
                            'topics.id WHERE name = ? LIMIT 1 OFFSET 5', (TOPIC_REFERENCE,))
        db.execute('UPDATE messages SET data = substr(data, 1, 20) WHERE id = ?', row)
    report, text = check_report(path)
    assert any(p.startswith('messages that cannot be decoded (1): message #5 on '
                            f'{TOPIC_REFERENCE}') for p in report.problems), text


def test_foreign_topics_are_reported_and_ignored(recorded, tmp_path):
    store = bag_types.installed_typestore()
    string = store.types['std_msgs/msg/String']
    extra = [('/chatter', 'std_msgs/msg/String', 1, string(data='hello')),
             (NODE + '/velocity_typo', 'std_msgs/msg/String', 2, string(data='x'))]
    report, text = check_report(copy_bag(recorded.path, tmp_path / 'foreign', extra=extra))
    assert not report.problems, text
    assert '/chatter [std_msgs/msg/String] 1 msgs: ignored (not a lift_kinematics topic)' in text


def test_only_foreign_topics_fail(tmp_path):
    store = bag_types.installed_typestore()
    string = store.types['std_msgs/msg/String']
    float64 = store.types['std_msgs/msg/Float64']
    with Writer(tmp_path / 'foreign', version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        chatter = writer.add_connection('/chatter', 'std_msgs/msg/String', typestore=store)
        writer.write(chatter, 1, store.serialize_cdr(string(data='hi'), 'std_msgs/msg/String'))
        # Our name, the wrong type: not ours either.
        wrong = writer.add_connection(NODE + '/journey', 'std_msgs/msg/Float64', typestore=store)
        writer.write(wrong, 2, store.serialize_cdr(float64(data=1.0), 'std_msgs/msg/Float64'))
    report, text = check_report(tmp_path / 'foreign')
    assert report.problems == ['no topic of a lift_kinematics node in the bag (looked for '
                               '<node>/reference, <node>/reference_velocity and '
                               '<node>/journey of their types)'], text
    assert (f'{NODE}/journey [std_msgs/msg/Float64] 1 msgs: ignored (has type '
            f'std_msgs/msg/Float64, expected {topics.JOURNEY_TYPE})') in text


def test_empty_bag_fails_unless_allowed(recorded, tmp_path):
    path = copy_bag(recorded.path, tmp_path / 'empty', lambda topic, i, m: None)
    report, text = check_report(path)
    assert report.problems == [
        'nothing was checked against a journey (0 set-point(s) checked against 0 journey(s) '
        'at tolerance 1e-09); pass --allow-no-journey to accept a bag without one'], text
    assert 'no ~/journey message' in text and 'no ~/reference set-point' in text
    assert not check_bag(path, _options(allow_no_journey=True)).problems


def test_rest_only_bag_fails_unless_allowed(recorded, tmp_path):
    """Set-points of journey_id 0 only (an idle node) check the rest state, not a journey.

    The recorded car states (of the car moving) go too: check-bag holds them to the reference.
    """
    def transform(topic, i, message):
        if topic in (TOPIC_JOURNEY, NODE + '/car_state') or topic in OUTPUTS:
            return None
        if topic == TOPIC_REFERENCE:
            return dataclasses.replace(
                message, journey_id=0, jerk=0.0, acceleration=0.0, velocity=0.0,
                distance=0.0, position=3.0, time_from_start=dataclasses.replace(
                    message.time_from_start, sec=0, nanosec=0))
        return dataclasses.replace(message, data=0.0) if topic == TOPIC_VELOCITY else message
    path = copy_bag(recorded.path, tmp_path / 'rest', transform)
    report, text = check_report(path)
    assert len(report.problems) == 1 and 'nothing was checked' in report.problems[0], text
    assert 'rest (journey_id 0):' in text and 'at position 3.0 m' in text
    report, text = check_report(path, allow_no_journey=True)
    assert not report.problems, text


def test_moving_rest_state_fails(recorded, tmp_path):
    def transform(topic, i, message):
        if topic == TOPIC_REFERENCE and i == 3:
            return dataclasses.replace(message, journey_id=0, velocity=0.25)
        if topic == TOPIC_REFERENCE and i < 6:
            return dataclasses.replace(message, journey_id=0, velocity=0.0,
                                       time_from_start=dataclasses.replace(
                                           message.time_from_start, sec=0, nanosec=0))
        return message
    report, text = check_report(copy_bag(recorded.path, tmp_path / 'bad', transform))
    assert any(p.startswith('rest (journey_id 0) from message #0') and 'velocity out of '
               'tolerance in 1 of 6 set-points' in p for p in report.problems), text


def test_installed_definitions_are_used_without_embedded_ones(recorded, tmp_path):
    """Bags of recorders that embed no message definitions decode from our .msg files."""
    path = copy_bag(recorded.path, tmp_path / 'bare', storage='sqlite3')
    with sqlite3.connect(next(path.glob('*.db3'))) as db:
        db.execute('DELETE FROM message_definitions')
    report, text = check_report(path)
    assert not report.problems, text
    assert 'definitions: installed .msg files for' in text


def _ros2_bag_record_definition(msgtype, nested):
    """Return ``msgtype``'s definition as ros2 bag record (Jazzy) embeds it: the raw .msg files.

    :param nested: the nested types, in the order rosbag2 appends them
    """
    def text(name):
        package, _, leaf = name.partition('/msg/')
        return (share_directory(package) / 'msg' / f'{leaf}.msg').read_text()
    return text(msgtype) + ''.join(
        f'\n{"=" * 80}\nMSG: {name.replace("/msg/", "/")}\n{text(name)}' for name in nested)


@pytest.mark.parametrize('storage', topics.STORAGES)
def test_bag_as_ros2_bag_record_writes_it_passes(recorded, tmp_path, storage):
    """Raw .msg text with comments as the embedded definition, ros_distro jazzy: still ours."""
    header = ['std_msgs/msg/Header', 'builtin_interfaces/msg/Time']
    definitions = {
        topics.REFERENCE_TYPE: _ros2_bag_record_definition(
            topics.REFERENCE_TYPE, header + ['builtin_interfaces/msg/Duration']),
        topics.JOURNEY_TYPE: _ros2_bag_record_definition(topics.JOURNEY_TYPE, header),
        topics.VELOCITY_TYPE: _ros2_bag_record_definition(topics.VELOCITY_TYPE, []),
        topics.JOINT_STATE_TYPE: _ros2_bag_record_definition(topics.JOINT_STATE_TYPE, header),
        topics.COMMAND_TYPE: _ros2_bag_record_definition(topics.COMMAND_TYPE, [
            'std_msgs/msg/MultiArrayLayout', 'std_msgs/msg/MultiArrayDimension']),
        topics.TRAJECTORY_TYPE: _ros2_bag_record_definition(topics.TRAJECTORY_TYPE, header + [
            'trajectory_msgs/msg/JointTrajectoryPoint', 'builtin_interfaces/msg/Duration']),
        topics.CAR_STATE_TYPE: _ros2_bag_record_definition(topics.CAR_STATE_TYPE, header),
    }
    assert '# ' in definitions[topics.REFERENCE_TYPE]  # the comments are there
    path = tmp_path / 'jazzy'
    with AnyReader([recorded.path]) as reader, Writer(
            path, version=9, storage_plugin=StoragePlugin[storage.upper()]) as writer:
        for c in reader.connections:
            out = writer.add_connection(c.topic, c.msgtype, msgdef=definitions[c.msgtype],
                                        rihs01=c.digest,
                                        offered_qos_profiles=c.ext.offered_qos_profiles)
            for _, log_ns, raw in reader.messages([c]):
                writer.write(out, log_ns, raw)
    metadata = path / 'metadata.yaml'
    metadata.write_text(metadata.read_text().replace('ros_distro: rosbags', 'ros_distro: jazzy'))
    report, text = check_report(path)
    assert not report.problems, text
    assert 'written by jazzy' in text


def test_type_hash_mismatch_fails(recorded, tmp_path):
    path = copy_bag(recorded.path, tmp_path / 'hash', storage='sqlite3')
    real = bag_types.message_definition(bag_types.installed_typestore(), topics.REFERENCE_TYPE)[1]
    fake = 'RIHS01_' + '0' * 64
    with sqlite3.connect(next(path.glob('*.db3'))) as db:
        db.execute('UPDATE topics SET type_description_hash = ? WHERE name = ?',
                   (fake, TOPIC_REFERENCE))
    metadata = path / 'metadata.yaml'
    metadata.write_text(metadata.read_text().replace(real, fake))
    report, text = check_report(path)
    assert report.problems == [f'{TOPIC_REFERENCE}: the bag says type hash {fake}, but the '
                               f'definition used to decode it hashes to {real} (recorded '
                               'with a different message definition)'], text


def test_nodes_in_namespaces_are_checked_each(recorded, tmp_path):
    """Two nodes (e.g. two cars) in one bag: each is found by its names and checked."""
    car = copy_bag(recorded.path, tmp_path / 'car',
                   rename=lambda topic: '/bank_a/car_2' + topic)
    path = tmp_path / 'both'
    with AnyReader([recorded.path]) as a, AnyReader([car]) as b, Writer(
            path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        for reader in (a, b):
            for c in reader.connections:
                out = writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data,
                                            rihs01=c.digest)
                for _, log_ns, raw in reader.messages([c]):
                    writer.write(out, log_ns, raw)
    report, text = check_report(path)
    assert not report.problems, text
    assert 'node /bank_a/car_2/lift_kinematics:' in text and f'node {NODE}:' in text
    report, text = check_report(path, node='/bank_a/car_2/lift_kinematics')
    assert not report.problems and f'node {NODE}:' not in text


def test_check_bag_command_line_errors(tmp_path):
    result = subprocess.run(
        [sys.executable, '-m', 'lift_kinematics.cli', 'check-bag', str(tmp_path / 'none')],
        capture_output=True, text=True, timeout=TIMEOUT, stdin=subprocess.DEVNULL)
    assert result.returncode == 1 and 'does not exist' in result.stdout
    result = subprocess.run(
        [sys.executable, '-m', 'lift_kinematics.cli', 'check-bag', 'x', '--tolerance', '-1'],
        capture_output=True, text=True, timeout=TIMEOUT, stdin=subprocess.DEVNULL)
    assert result.returncode == 2 and 'must be finite and > 0' in result.stderr
    assert 'Traceback' not in result.stderr


# --- the standard outputs: joint_states, velocity_command, joint_trajectory ------------------

def _motions(messages):
    """Return {motion start ns: [set-points]} of a bag's ~/reference (journey_id != 0)."""
    motions = {}
    for _, m in messages[TOPIC_REFERENCE]:
        if m.journey_id:
            start = stamp_ns(m.header.stamp) - stamp_ns(m.time_from_start)
            motions.setdefault(start, []).append(m)
    return motions


def _spline_errors(points, start_ns, set_points):
    """Return |controller spline (jtc_quintic) - set-point position| (m) at each set-point."""
    p, _, _ = sample_points([stamp_ns(q.time_from_start) for q in points],
                            *([float(getattr(q, f)[0]) for q in points]
                              for f in ('positions', 'velocities', 'accelerations')),
                            [stamp_ns(m.header.stamp) - start_ns for m in set_points])
    return np.abs(p - np.array([m.position for m in set_points]))


def test_outputs_are_recorded_with_their_types_and_qos(recorded):
    """Each output carries rosidl's type hash; ~/joint_trajectory its publisher's QoS."""
    with AnyReader([recorded.path]) as reader:
        by_topic = {c.topic: c for c in reader.connections}
    for topic, msgtype in ((TOPIC_STATES, topics.JOINT_STATE_TYPE),
                           (TOPIC_COMMAND, topics.COMMAND_TYPE),
                           (TOPIC_TRAJECTORY, topics.TRAJECTORY_TYPE)):
        connection = by_topic[topic]
        assert connection.msgtype == msgtype and connection.msgcount > 0, topic
        package, _, name = msgtype.split('/')
        rosidl = json.loads((share_directory(package) / 'msg' / f'{name}.json')
                            .read_text())
        assert connection.digest == rosidl['type_hashes'][0]['hash_string'], topic
    qos = by_topic[TOPIC_TRAJECTORY].ext.offered_qos_profiles[0]
    assert (qos.durability.name, qos.reliability.name) == ('TRANSIENT_LOCAL', 'RELIABLE')
    assert NODE + '/markers' not in by_topic  # not recorded (topics.py says why)


def test_outputs_equal_their_set_points(recorded, capsys):
    """Read with rosbags alone: each output is what its set-points say; check-bag agrees.

    Each joint state has a set-point's stamp, position and velocity; each trajectory starts
    where a recorded journey does, and the test's own controller spline through it meets the
    set-points of its motion to 1e-8 m.
    """
    messages = read_bag(recorded.path)
    by_stamp = {stamp_ns(m.header.stamp): m for _, m in messages[TOPIC_REFERENCE]}
    states = [m for _, m in messages[TOPIC_STATES]]
    paired = [(m, by_stamp[stamp_ns(m.header.stamp)]) for m in states
              if stamp_ns(m.header.stamp) in by_stamp]
    assert len(paired) >= len(states) - 6  # unpaired only beyond the ends of ~/reference
    for state, set_point in paired:
        assert list(state.name) == [topics.DEFAULT_JOINT_NAME]
        assert (state.position.tolist(), state.velocity.tolist()) == (
            [set_point.position], [set_point.velocity])
    motions = _motions(messages)
    starts = {stamp_ns(m.header.stamp): m.journey_id for _, m in messages[TOPIC_JOURNEY]}
    followed, worst, count = set(), 0.0, 0
    for _, trajectory in messages[TOPIC_TRAJECTORY]:
        start = stamp_ns(trajectory.header.stamp)
        followed.add(starts[start])
        errors = _spline_errors(trajectory.points, start, motions[start])
        worst, count = max(worst, float(errors.max())), count + errors.size
    assert set(_journey_ids(recorded.responses)) <= followed
    assert worst <= topics.TRAJECTORY_TOLERANCE
    measure(capsys, f'{len(messages[TOPIC_TRAJECTORY])} recorded trajectories, the controller '
            f'spline at {count} set-points: max position error {worst:.2e} m')
    report, text = check_report(recorded.path)
    assert not report.problems, text
    trajectories = len(messages[TOPIC_TRAJECTORY])
    assert (f'{TOPIC_STATES}: {len(paired)} of {len(states)} joint states have the stamp of '
            'a set-point; max |error| position 0 m, velocity 0 m/s') in text, text
    assert (f'{TOPIC_TRAJECTORY}: {trajectories} of {trajectories} trajectories follow the '
            'set-points of their motion') in text, text


def _middle_joint_state(recorded):
    """Index on ~/joint_states and message of the joint state of the middle set-point."""
    _, set_point = _middle_of_journey(recorded)
    for index, (_, m) in enumerate(read_bag(recorded.path)[TOPIC_STATES]):
        if m.header.stamp == set_point.header.stamp:
            return index, m
    raise AssertionError('no joint state has the stamp of the middle set-point')


def test_changed_joint_state_position_fails(recorded, tmp_path):
    index, message = _middle_joint_state(recorded)
    wrong = message.position + 1e-6
    report, text = check_report(copy_bag(recorded.path, tmp_path / 'bad',
                                         _tamper('/joint_states', index, position=wrong)))
    assert len(report.problems) == 1, text
    assert report.problems[0].startswith(
        f'{TOPIC_STATES} position differs from that of the set-point of its stamp (1): '
        f'message #{index} on {TOPIC_STATES} (log time '), text
    assert (f'expected {float(message.position[0])!r} m, found {float(wrong[0])!r} m'
            in report.problems[0]), text


def test_joint_states_of_no_set_point_fail_each(recorded, tmp_path):
    """Stamps 1 ns off, every 10th joint state: each fails, wherever it lies in the stream.

    Whether a joint state without a set-point is excused (its set-point lost) is decided on
    stamps alone: a shifted stamp leaves its own set-point without a joint state, so it is
    never excused, however the stream's steps jitter around it.
    """
    count = len(read_bag(recorded.path)[TOPIC_STATES])
    shifted = set(range(10, count - 10, 10))

    def transform(topic, i, m):
        if topic != TOPIC_STATES or i not in shifted:
            return m
        stamp = dataclasses.replace(m.header.stamp, nanosec=m.header.stamp.nanosec ^ 1)
        return dataclasses.replace(m, header=dataclasses.replace(m.header, stamp=stamp))
    report, text = check_report(copy_bag(recorded.path, tmp_path / 'bad', transform))
    assert len(report.problems) == 1, text
    assert report.problems[0].startswith(
        f'{TOPIC_STATES} messages whose header.stamp is that of no ~/reference set-point '
        f'({len(shifted)}): message #10 on {TOPIC_STATES} (log time '), text


def test_changed_velocity_command_fails(recorded, tmp_path):
    _, message = _middle_of_journey(recorded, -1)
    commands = [float(m.data[0]) for _, m in read_bag(recorded.path)[TOPIC_COMMAND]]
    index = commands.index(message.velocity)  # the command published with that set-point
    wrong = message.velocity + 0.5
    report, text = check_report(copy_bag(recorded.path, tmp_path / 'bad', _tamper(
        '/velocity_command', index, data=np.array([wrong]))))
    assert len(report.problems) == 1, text
    assert report.problems[0].startswith(
        f'{TOPIC_COMMAND} values that differ from the velocity of their own set-point (1): '
        f'message #{index} on {TOPIC_COMMAND} (log time '), text
    assert f'found {wrong!r} m/s, but its set-point has {message.velocity!r} m/s' in text


def _first_journeys_trajectory(recorded):
    """Index on ~/joint_trajectory and message of the first recorded journey's trajectory."""
    messages = read_bag(recorded.path)
    start = next(stamp_ns(m.header.stamp) for _, m in messages[TOPIC_JOURNEY]
                 if m.journey_id == recorded.responses[0].journey_id)
    return next((i, m) for i, (_, m) in enumerate(messages[TOPIC_TRAJECTORY])
                if stamp_ns(m.header.stamp) == start), _motions(messages)[start]


def test_changed_trajectory_knot_fails(recorded, tmp_path):
    """Knot 2 moved by 1 um: the spline misses the set-points near it, named with the values."""
    (index, trajectory), set_points = _first_journeys_trajectory(recorded)
    points = list(trajectory.points)
    points[2] = dataclasses.replace(points[2], positions=points[2].positions + 1e-6)
    tampered = dataclasses.replace(trajectory, points=points)
    report, text = check_report(copy_bag(recorded.path, tmp_path / 'bad', lambda topic, i, m: (
        tampered if topic == TOPIC_TRAJECTORY and i == index else m)))
    assert len(report.problems) == 1, text
    problem = report.problems[0]
    assert problem.startswith(f'message #{index} on {TOPIC_TRAJECTORY} (log time '), text
    # Where and by how much, from the test's own spline through the tampered points.
    errors = _spline_errors(points, stamp_ns(trajectory.header.stamp), set_points)
    worst = int(np.argmax(errors))
    assert 1e-7 < errors[worst] <= 1e-6
    assert (f'by more than 1e-08 m in {int(np.sum(errors > 1e-8))} of {len(set_points)}; '
            in problem), text
    assert f'the set-point has {set_points[worst].position!r} m' in problem, text
    interpolated = float(problem.split('interpolated ', 1)[1].split(' m', 1)[0])
    assert abs(interpolated - set_points[worst].position) == pytest.approx(
        errors[worst], abs=1e-12)
    assert ('between points 1 and 2' in problem) or ('between points 2 and 3' in problem)


@pytest.mark.parametrize('change, expected', [
    ('stamp', 'ns is the start of no motion in the ~/reference stream'),
    ('moving_end', 'the last point is not at rest: velocity 0.25 m/s, acceleration 0.0 m/s^2'),
    ('time_order', 'time_from_start does not increase strictly at point 2'),
])
def test_trajectory_unlike_the_nodes_fails(recorded, tmp_path, change, expected):
    (index, trajectory), _ = _first_journeys_trajectory(recorded)
    points = list(trajectory.points)
    header = trajectory.header
    if change == 'stamp':
        header = dataclasses.replace(header, stamp=dataclasses.replace(
            header.stamp, nanosec=header.stamp.nanosec ^ 1))
    elif change == 'moving_end':
        points[-1] = dataclasses.replace(points[-1], velocities=np.array([0.25]))
    else:
        points[2] = dataclasses.replace(points[2], time_from_start=points[1].time_from_start)
    tampered = dataclasses.replace(trajectory, header=header, points=points)
    report, text = check_report(copy_bag(recorded.path, tmp_path / 'bad', lambda topic, i, m: (
        tampered if topic == TOPIC_TRAJECTORY and i == index else m)))
    assert len(report.problems) == 1, text
    assert report.problems[0].startswith(f'message #{index} on {TOPIC_TRAJECTORY} (log time ')
    assert expected in report.problems[0], text


def test_other_joint_name_fails_unless_given(recorded):
    report, text = check_report(recorded.path, joint_name='car_7_joint')
    assert len(report.problems) == 2, text
    for topic in (TOPIC_STATES, TOPIC_TRAJECTORY):
        assert any(p.startswith(f"{topic} messages not naming ['car_7_joint'] (")
                   and "'lift_car_joint'" in p for p in report.problems), text


def test_bag_without_the_outputs_passes(recorded, tmp_path):
    """An older node's bag, or one whose node had the outputs off, lacks these topics."""
    path = copy_bag(recorded.path, tmp_path / 'old', lambda topic, i, m: (
        None if topic in OUTPUTS else m))
    report, text = check_report(path)
    assert not report.problems, text
    assert ('not in the bag, not checked: ~/joint_states, ~/velocity_command, '
            '~/joint_trajectory') in text, text


def test_journey_goal_and_zero_at_shutdown_pass(start_lift_node, ros_probe, tmp_path):
    """A node with a joint of its own: a journey, a goal, a journey cut by the node's stop."""
    fqn = '/joint_car'
    with _recording(tmp_path / 'goal', '--node', fqn) as recording:
        lift = recording.driver = _sim_lift(start_lift_node, ros_probe, fqn[1:],
                                            joint_name='car_7_joint')
        recording.wait_ready()
        recording.wait_streams(lift)
        first, = lift.run([(1.0, 5.0, 2.0, 8.0)])
        result = lift.go_to_floor('1')
        assert result.success and result.floor == '1', result.message
        last = lift.start(-1.0, 5.0, 2.0, 8.0)
        lift.wait_progress(last.journey_id, 0.5)
        lift.stop()  # mid-journey: the node sends a zero command
    goal_id = first.journey_id + 1
    assert last.journey_id == goal_id + 1
    messages = read_bag(tmp_path / 'goal')
    commands = [float(m.data[0]) for _, m in messages[fqn + '/velocity_command']]
    assert commands[-1] == 0.0 and commands[-2] < 0.0, commands[-3:]  # zero after moving
    assert len(messages[fqn + '/joint_trajectory']) == 3
    report, text = check_report(tmp_path / 'goal', joint_name='car_7_joint')
    # Until ~/journey announces goals too, the goal's set-points fail that check alone;
    # every check of the outputs passes, the goal's trajectory against its set-points too.
    assert all(p.startswith(f'journey {goal_id}: no ~/journey message in the bag')
               for p in report.problems), text
    assert (f'{fqn}/joint_trajectory: 3 of 3 trajectories follow the set-points of their '
            'motion') in text, text
    assert ', 1 the zero at shutdown' in text, text
    report, text = check_report(tmp_path / 'goal')  # the default joint: both topics name another
    assert sum(f"messages not naming ['{topics.DEFAULT_JOINT_NAME}']" in p
               for p in report.problems) == 2, text


def test_node_with_outputs_off_is_recorded_and_passes(start_lift_node, ros_probe, tmp_path,
                                                      capsys):
    """Its output publishers exist but send nothing: the recorder is ready all the same."""
    fqn = '/quiet_car'
    with _recording(tmp_path / 'quiet', '--node', fqn) as recording:
        lift = recording.driver = _sim_lift(start_lift_node, ros_probe, fqn[1:], **{
            switch: False for switch in SWITCHES.values()})
        ready = recording.wait_ready()
        recording.wait_streams(lift, outputs=False)
        lift.run([(1.0, 5.0, 2.0, 8.0)])
    lift.stop()
    measure(capsys, f'recorder of a node with its outputs off: ready {ready:.2f} s after start '
            '(the node started meanwhile)')
    for kind in ('joint_states', 'velocity_command', 'joint_trajectory'):
        assert f'record: note: no message on {fqn}/{kind}' in recording.output_text()
    code, text = _check_command(tmp_path / 'quiet')
    assert code == 0, text
    assert ('not in the bag, not checked: ~/joint_states, ~/velocity_command, '
            '~/joint_trajectory') in text, text


@pytest.mark.parametrize('storage', topics.STORAGES)
def test_reindex_of_a_closed_bag_keeps_it_whole(recorded, tmp_path, storage):
    path = copy_bag(recorded.path, tmp_path / 'closed', storage=storage)
    (path / 'metadata.yaml').unlink()
    code, out = _command('reindex', path)
    assert code == 0 and 'the recording was complete' in out, out
    report, text = check_report(path)
    assert not report.problems and 'CUT:' not in text, text
    assert f'{len(read_bag(recorded.path)[TOPIC_REFERENCE])} msgs' in text


# --- bags of goals: a goal, re-targets ahead and behind, a cancel, a stop ----------------------

# The steps of drive_goals: name, the floor the car starts from at rest, the goal, what
# triggers the next action (on the latest set-point), the action, the kinds announced, and
# for a re-target the side of the car's stopping point its target must be on (+1 ahead, -1
# behind: a reversal).
GOAL_STEPS = [
    ('goal', 'G', '2', None, None, [Journey.GOAL], None),
    ('ahead', '2', '10', lambda m: m.position > 12.0, '6', [Journey.GOAL, Journey.RETARGET],
     1.0),
    ('behind', '6', '10', lambda m: m.position > 27.0, '4', [Journey.GOAL, Journey.RETARGET],
     -1.0),
    ('cancel', '4', '9', lambda m: m.velocity > 2.0, 'cancel', [Journey.GOAL, Journey.CANCEL],
     None),
    ('stop', '5', 'B1', lambda m: m.velocity < -2.0, 'stop', [Journey.GOAL, Journey.STOP],
     None),
]


# Hz: the goals' car streams at half the default rate: its motions (21 s of them) cost half
# the ticks, each the same closed form (check-bag takes any rate).
GOALS_RATE = 50.0


def _settle(car):
    """Tick on until the car's latest motion has ended (plus REST_AFTER s of rest).

    The latest motion is that of the latest set-point, once its announcement has arrived
    (another topic: it may come a tick later).
    """
    def ended(m):
        if not car.journeys.messages:
            return m.journey_id == 0  # no motion yet
        last = car.journeys.messages[-1]
        return m.journey_id == last.journey_id and stamp_s(
            m.time_from_start) > last.journey_time + REST_AFTER
    car.wait_until(ended, 'the latest motion did not end')


def target_side(announced):
    """Return +1 if a re-target's target is ahead of the car's stopping point, else -1.

    :param announced: its Journey message (start state, target, limits)
    """
    state = MotionState(announced.start_position, announced.start_velocity,
                        announced.start_acceleration)
    stop = stopping_position(state, LiftLimits(announced.max_velocity,
                                               announced.max_acceleration, announced.max_jerk))
    return 1.0 if np.sign(announced.target_position - stop) == np.sign(state.velocity) else -1.0


def drive_goals(car):
    """Drive ``car`` (a CarClient with a clock, at rest at G) through GOAL_STEPS.

    G -> 2; 10, re-targeted to 6 past 12 m (ahead: it can still stop there); 10, re-targeted
    to 4 past 27 m (behind: a reversal); 9, canceled at 2 m/s; B1, ~/stop at -2 m/s. Each
    step starts at rest at its floor (a goal there first if the car is elsewhere) and runs
    until its last motion ended. In lockstep with the car's clock, each action is taken at the
    first tick past its trigger, the clock standing still until the node has answered: the
    announcements are the step's kinds, and a re-target's target on its side of the stopping
    point.

    :return: {step name: the Journey messages of the step's motions}
    """
    steps = {}
    for name, base, floor, trigger, then, kinds, side in GOAL_STEPS:
        car.wait_result(car.send(base))
        _settle(car)
        count = len(car.journeys.messages)
        goal = car.send(floor)
        if trigger is not None:
            car.wait_until(trigger, f'{name}: the car did not get there')
            if then == 'cancel':
                car.cancel(goal)
            elif then == 'stop':
                assert car.stop().success
            else:
                goal = car.send(then)
        car.wait_result(goal)
        _settle(car)
        steps[name] = car.journeys.messages[count:]
        assert [m.kind for m in steps[name]] == kinds, (name, steps[name])
        assert side is None or target_side(steps[name][-1]) == side, (name, steps[name])
    for goal in car.goals:
        if goal.result is None:
            car.wait_result(goal)
    return steps


@pytest.fixture(scope='module')
def goals_recorded(start_lift_node, ros_probe, tmp_path_factory):
    """Record a fresh car (ids from 1, at G) driven through GOAL_STEPS; return the bag.

    The car runs under sim time, started while its recorder starts, and is stopped at the end;
    at GOALS_RATE, the rate not being what these tests are about.
    """
    path = tmp_path_factory.mktemp('goals') / 'goals'
    with _recording(path, '--node', '/goal_car') as recording:
        node, topic = _sim_node(start_lift_node, 'goal_car', publish_rate=GOALS_RATE,
                                **NO_MARKERS)
        car = recording.driver = CarClient(ros_probe, node, RecordedClock(
            ros_probe, topic, round(NS / GOALS_RATE)))
        recording.wait_ready()
        for kind in OUTPUT_STREAMS:
            recording.wait_line(f'record: first message on {node.topic(kind)}')
        car.advance(REST_BEFORE * car.clock.step_ns / NS)
        steps = drive_goals(car)
    node.stop().assert_clean(node.fqn)
    for inbox in (car.references, car.states, car.journeys, car.trajectories):
        inbox.close()
    car.action.destroy()
    ros_probe.node.destroy_client(car.stop_client)
    car.clock.close()
    return types.SimpleNamespace(path=path, node=node.fqn, steps=steps)


def _messages_of(bag, suffix):
    return [m for topic, received in read_bag(bag.path).items() if topic.endswith(suffix)
            for _, m in received]


def test_bag_of_goals_retargets_cancel_and_stop_passes(goals_recorded):
    """check-bag rebuilds each motion from its announcement and passes the bag.

    Independently, from the bag alone: the kinds are the scenario's, each motion is the
    library's from its announced start, which is the previous motion's state at that stamp.
    """
    code, text = _check_command(goals_recorded.path)
    assert code == 0, text
    announced = _messages_of(goals_recorded, '/journey')
    assert [m.journey_id for m in announced] == list(range(1, len(announced) + 1))
    steps = goals_recorded.steps
    for step in steps.values():  # what the bag holds is what the car said at the time
        assert [(m.journey_id, m.kind) for m in step] == [
            (m.journey_id, m.kind) for m in announced[step[0].journey_id - 1:][:len(step)]]
    for m in announced:
        assert f'journey {m.journey_id} set-points:' in text
    ahead, behind = steps['ahead'][1], steps['behind'][1]
    assert f"journey {ahead.journey_id}: retarget to floor '6', d = " in text
    assert f"journey {behind.journey_id}: retarget to floor '4', d = " in text
    assert f"journey {steps['cancel'][1].journey_id}: cancel to floor " in text
    assert f"journey {steps['stop'][1].journey_id}: stop, d = " in text
    moving = [m for m in _messages_of(goals_recorded, '/reference') if m.journey_id]
    assert f'PASS: {len(moving)} set-point(s) checked against 9 journey(s)' in text
    motions = []
    for m in announced:
        limits = LiftLimits(m.max_velocity, m.max_acceleration, m.max_jerk)
        start = MotionState(m.start_position, m.start_velocity, m.start_acceleration)
        motion = plan_stop(start, limits) if m.kind == Journey.STOP else plan_move(
            start, m.target_position, limits)
        assert (motion.end_position, motion.duration) == (m.target_position, m.journey_time)
        if motions:
            before, before_stamp = motions[-1]
            t = (stamp_ns(m.header.stamp) - before_stamp) * 1e-9
            assert before.state_at(t) == start, f'journey {m.journey_id} does not continue'
        motions.append((motion, stamp_ns(m.header.stamp)))
    for m, sign in ((ahead, 1.0), (behind, -1.0)):  # behind: reversing through V = 0
        state = MotionState(m.start_position, m.start_velocity, m.start_acceleration)
        stop = stopping_position(state, LiftLimits(m.max_velocity, m.max_acceleration,
                                                   m.max_jerk))
        assert m.start_velocity > 0.0 and sign * (m.target_position - stop) > 0.0
    assert announced[-1].goal_floor == '' and announced[-1].start_velocity < -2.0


def test_bag_of_goals_with_a_changed_set_point_fails(goals_recorded, tmp_path):
    """One set-point of the reversal moved by 1 um: that message fails, by number.

    The outputs checked against that set-point (its joint state, its motion's trajectory)
    then fail too, each naming it.
    """
    references = _messages_of(goals_recorded, '/reference')
    behind = goals_recorded.steps['behind'][1].journey_id
    index = next(i for i, m in enumerate(references) if m.journey_id == behind and stamp_s(
        m.time_from_start) > 0.5)
    wrong = references[index].position + 1e-6
    path = copy_bag(goals_recorded.path, tmp_path / 'bad',
                    _tamper('/reference', index, position=wrong))
    report, text = check_report(path)
    assert len(report.problems) == 3, text
    node = goals_recorded.node
    for problem, topic in zip(report.problems[1:], ('joint_states', 'joint_trajectory')):
        assert f'{node}/{topic}' in problem and f'message #{index} on {node}/reference' in problem
    assert report.problems[0].startswith(f'journey {behind}: position out of tolerance in 1 '
                                         'of '), text
    assert f'message #{index} on {goals_recorded.node}/reference' in report.problems[0]
    assert (f'expected {references[index].position!r} m, found {wrong!r} m'
            in report.problems[0]), text


def test_bag_of_goals_with_a_changed_start_velocity_fails(goals_recorded, tmp_path):
    """A re-target announced with its start velocity off by 1 um/s: named, with both values.

    At cruise the motion rebuilt from it regains 5 m/s within 0.5 ms, so its set-points may
    still match to 1e-9: the continuity check says what is wrong, and every problem found
    is of that motion.
    """
    announced = goals_recorded.steps['ahead'][1]
    wrong = announced.start_velocity - 1e-6  # (at cruise: + would exceed max_velocity)
    target = announced.journey_id

    def transform(topic, i, message):
        if topic.endswith('/journey') and message.journey_id == target:
            return dataclasses.replace(message, start_velocity=wrong)
        return message
    report, text = check_report(copy_bag(goals_recorded.path, tmp_path / 'bad', transform))
    assert any(p.startswith(f'journey {target}: start_velocity {wrong!r} m/s, but the '
                            f'reference at its start was {announced.start_velocity!r} m/s '
                            f'(journey {target - 1} at t = ') for p in report.problems), text
    assert all(p.startswith(f'journey {target}') for p in report.problems), text


# The Journey message before every motion was announced: the old type check-bag refuses.
OLD_JOURNEY_MSG = """std_msgs/Header header
uint32 journey_id
float64 start_position
float64 distance
float64 max_velocity
float64 max_acceleration
float64 max_jerk
string condition
float64 journey_time
float64 peak_velocity
float64 peak_acceleration
float64[] switch_times
"""


@pytest.mark.parametrize('storage', topics.STORAGES)
def test_bag_of_the_old_journey_type_is_refused(recorded, tmp_path, storage):
    """A bag whose ~/journey is the old type (no start state) is refused in one line."""
    store = bag_types.installed_typestore()
    old = get_typestore(Stores.ROS2_JAZZY)
    old.register(get_types_from_msg(OLD_JOURNEY_MSG, topics.JOURNEY_TYPE))
    journey = old.types[topics.JOURNEY_TYPE]
    header = old.types['std_msgs/msg/Header'](
        stamp=old.types['builtin_interfaces/msg/Time'](sec=1, nanosec=0), frame_id='lift_shaft')
    path = tmp_path / 'old'
    with AnyReader([recorded.path]) as reader, Writer(
            path, version=9, storage_plugin=StoragePlugin[storage.upper()]) as writer:
        for c in reader.connections:
            if c.topic == TOPIC_JOURNEY:
                continue
            out = writer.add_connection(c.topic, c.msgtype, typestore=store)
            for _, log_ns, raw in reader.messages([c]):
                writer.write(out, log_ns, raw)
        out = writer.add_connection(TOPIC_JOURNEY, topics.JOURNEY_TYPE, typestore=old)
        writer.write(out, 1, old.serialize_cdr(journey(
            header=header, journey_id=1, start_position=0.0, distance=1.0, max_velocity=5.0,
            max_acceleration=2.0, max_jerk=8.0, condition='B', journey_time=1.0,
            peak_velocity=1.0, peak_acceleration=1.0, switch_times=np.array([1.0])),
            topics.JOURNEY_TYPE))
    line = (f"this bag's {TOPIC_JOURNEY} is the old {topics.JOURNEY_TYPE} (no start state): "
            're-record it with this version')
    report, text = check_report(path)
    assert report.problems == [line], text
    code, out = _check_command(path)
    assert code == 1 and f'  - {line}' in out, out


# --- the golden bag -------------------------------------------------------------------------

def test_golden_bag_is_small_and_passes():
    size = sum(p.stat().st_size for p in GOLDEN.iterdir())
    assert size <= 300_000
    report, text = check_report(GOLDEN)
    assert not report.problems, text
    assert f'against {len(GOLDEN_JOURNEYS) + 2 * len(GOLDEN_GOALS)} journey(s)' in text
    # Recorded before the outputs were: a bag without them passes, saying so.
    assert ('not in the bag, not checked: ~/joint_states, ~/velocity_command, '
            '~/joint_trajectory') in text, text


def test_golden_values_equal_the_library():
    """Recorded set-points equal today's library at the recorded times, for every motion.

    Decoded with rosbags alone and recomputed here: a journey with plan_journey (position =
    start + D), a goal, re-target or cancel with plan_move and a stop with plan_stop, each from
    its announced start, which must be the motion before at that stamp (or rest at 0 m). A
    change to the math that alters the stream (beyond 1e-12 of rounding) fails this test even
    if check-bag were wrong too.
    """
    topics = read_bag(GOLDEN)
    announced = [m for _, m in topics[TOPIC_JOURNEY]]
    journeys = [m for m in announced if m.kind == Journey.JOURNEY]
    assert [(m.distance, m.max_velocity, m.max_acceleration, m.max_jerk)
            for m in journeys] == GOLDEN_JOURNEYS
    goals = announced[len(journeys):]
    followed = {'retarget': Journey.RETARGET, 'cancel': Journey.CANCEL, 'stop': Journey.STOP}
    assert [m.kind for m in goals] == [
        kind for step in GOLDEN_GOALS for kind in (Journey.GOAL, followed[step['then']])]
    assert [m.goal_floor for m in goals[::2]] == [step['floor'] for step in GOLDEN_GOALS]
    assert [m.journey_id for m in announced] == list(range(1, len(announced) + 1))
    previous = None
    checked = 0
    for m in announced:
        limits = LiftLimits(m.max_velocity, m.max_acceleration, m.max_jerk)
        start = MotionState(m.start_position, m.start_velocity, m.start_acceleration)
        stamp = stamp_ns(m.header.stamp)
        if previous is None:
            assert start == (0.0, 0.0, 0.0)
        else:
            motion, offset, since = previous
            s = motion.sample((stamp - since) * 1e-9)
            assert (offset + float(s.position), float(s.velocity), float(s.acceleration)) == \
                pytest.approx(tuple(start), rel=0, abs=1e-12), m.journey_id
        if m.kind == Journey.JOURNEY:
            motion, offset = plan_journey(m.distance, limits), m.start_position
            assert m.condition == motion.condition
        else:
            motion, offset = (plan_stop(start, limits) if m.kind == Journey.STOP
                              else plan_move(start, m.target_position, limits)), 0.0
            assert motion.end_position == pytest.approx(m.target_position, rel=0, abs=1e-12)
        np.testing.assert_allclose(m.switch_times, motion.switch_times, rtol=0, atol=1e-12)
        assert m.journey_time == pytest.approx(motion.duration, rel=0, abs=1e-12)
        samples = [s for _, s in topics[TOPIC_REFERENCE] if s.journey_id == m.journey_id]
        t = np.array([stamp_ns(s.time_from_start) for s in samples]) * 1e-9
        assert t[0] < 0.1  # the start of every motion is in the bag, a journey's end too
        assert m.kind != Journey.JOURNEY or t[-1] > motion.duration
        expected = motion.sample(t)
        for field, want in (('jerk', expected.jerk), ('acceleration', expected.acceleration),
                            ('velocity', expected.velocity),
                            ('position', offset + expected.position),
                            ('distance', offset + expected.position - m.start_position)):
            found = np.array([getattr(s, field) for s in samples])
            np.testing.assert_allclose(found, want, rtol=0, atol=1e-12, err_msg=field)
        checked += len(samples)
        previous = motion, offset, stamp
    last = [s for _, s in topics[TOPIC_REFERENCE]][-1]
    assert (last.journey_id, last.velocity) == (announced[-1].journey_id, 0.0)  # stopped
    assert checked > 100


# --- the stream as users record it: a node in real time -------------------------------------
# Last in the module: the node of ``lift`` runs (and publishes at 100 Hz) from its first use on.

def test_recorder_started_late_gets_the_journey(lift, tmp_path):
    """transient_local: a recorder started after a journey began still records its ~/journey."""
    response = lift.start(2.0, 2.0, 4.0, 16.0)
    lift.wait_progress(response.journey_id, 0.3)
    with _recording(tmp_path / 'late', '--node', lift.process.fqn) as recording:
        recording.wait_ready()
        # The history (up to 10 journeys) arrives as DDS repairs it, oldest first: wait for
        # this journey's own message, then for some more stream.
        recording.wait_line(f'record: journey {response.journey_id} ')
        lift.probe.spin_for(0.1)  # refresh the probe's view of the stream
        lift.wait_progress(response.journey_id, lift.progress(response.journey_id) + 0.3)
    report, text = check_report(tmp_path / 'late')
    assert not report.problems, text
    assert f'journey {response.journey_id}: condition A' in text
    assert f'journey {response.journey_id} set-points:' in text
    assert 'set-points, t = 0.0' not in text  # it joined late
    lift.wait_progress(response.journey_id, response.journey_time)  # free for the next test


def test_record_stops_after_duration(lift, tmp_path):
    # A new DDS participant may take up to Fast DDS's 3 s re-announce period to discover the
    # node (0-3.0 s over 30 starts, docs/node.md's duplicate look): a 3 s recording could hold
    # nothing. 6 s, with a journey started, always holds the stream.
    lift.start(0.5, 5.0, 2.0, 8.0)
    result = subprocess.run(
        [sys.executable, '-m', 'lift_kinematics.cli', 'record', str(tmp_path / 'short'),
         '--storage', 'sqlite3', '--duration', '6', '--node', lift.process.fqn],
        capture_output=True, text=True, timeout=TIMEOUT, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stdout + result.stderr
    stopped = re.search(r'record: stopped after (\d+\.\d+) s', result.stdout)
    # Never before the duration; after it at the recorder's next spin (0.1 s at most), which
    # a loaded machine may hold back (a bound of 3.05 s failed once, at a load of 17).
    assert stopped and 6.0 <= float(stopped[1]) < 7.0, result.stdout
    report, text = check_report(tmp_path / 'short', allow_no_journey=True)
    assert not report.problems, text + result.stdout
    assert len(read_bag(tmp_path / 'short')[lift.process.topic('reference')]) > 10


# A recorder killed outright: what it wrote survives, reindex and check-bag say it was cut.

KILLED_JOURNEY = (3.0, 2.0, 2.0, 4.0)  # 3.0 s: the kill comes 1.5 s into it


@pytest.mark.parametrize('storage', topics.STORAGES)
def test_recorder_killed_loses_at_most_two_seconds(lift, tmp_path, storage, capsys):
    path = tmp_path / 'killed'
    recording = Recording(path, '--storage', storage, '--node', lift.process.fqn)
    try:
        ready = recording.wait_ready()
        lift.probe.spin_for(1.0)
        response = lift.start(*KILLED_JOURNEY)
        lift.wait_progress(response.journey_id, 1.5)
        killed_ns = time.time_ns()
    finally:
        assert recording.stop(signal.SIGKILL) == -signal.SIGKILL, recording.output_text()
    lift.wait_progress(response.journey_id, response.journey_time)  # free for the next test

    code, text = _check_command(path)
    assert code == 1 and 'has no metadata.yaml' in text and 'lift-kinematics reindex' in text
    result = subprocess.run(
        [sys.executable, '-m', 'lift_kinematics.cli', 'reindex', str(path)],
        capture_output=True, text=True, timeout=TIMEOUT, stdin=subprocess.DEVNULL)
    assert result.returncode == 0, result.stdout + result.stderr
    assert 'the recording was cut' in result.stdout, result.stdout

    code, text = _check_command(path)
    assert code == 3, text  # every check passed on what is there; the recording was cut
    assert 'CUT: the recorder did not close this bag' in text and 'PASS: ' in text, text
    planned = plan_journey(KILLED_JOURNEY[0], LiftLimits(*KILLED_JOURNEY[1:]))
    assert f'of {planned.duration:.3f} s (ends before arrival)' in text, text

    messages = read_bag(path)
    last_ns = max(log_ns for received in messages.values() for log_ns, _ in received)
    lost = (killed_ns - last_ns) * 1e-9
    measure(capsys, f'recorder SIGKILLed ({storage}): ready {ready:.2f} s after its start; the '
            f'bag ends {lost:.3f} s before the kill, '
            f'{len(messages[lift.process.topic("reference")])} set-points kept')
    assert lost <= 2.0
    assert messages[lift.process.topic('journey')][-1][1].journey_id == response.journey_id
