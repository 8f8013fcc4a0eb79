"""The door in bags: ``record`` records ``~/car_state``, check-bag checks the door.

check-bag (lift_kinematics.bags.check_door) fails a set-point that moves while the door is not
CLOSED. The synthetic bags are the golden bag (a real recording of journeys and goals, with no
~/car_state) copied by test_bag's ``copy_bag``, with car states added at chosen stamps (each
filled as the node fills it, from the golden car's motion then: check-bag holds them against
the reference too): the door's state then holds from each car state's stamp to the next. One
test records a real
node through a door cycle (conftest's start_lift_node, test_bag's recorder) in both storages.
"""

import dataclasses
import json

from support.load_clients import stamp_ns
from lift_kinematics.bags import typestore as bag_types
from lift_kinematics.ros import topics
from lift_kinematics.ros.share import share_directory
from lift_kinematics.bags.check_door import DOOR_STATES
from lift_kinematics.car.announcement import KIND_NAMES, rebuild
from lift_kinematics.car.door import CLOSED, CLOSING, OPEN, OPENING
from lift_kinematics.car.rules import Car, Segment
from lift_kinematics.plan.journey import LiftLimits
from lift_kinematics.plan.move import MotionState
from lift_kinematics_interfaces.msg import CarState
import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
from support.bags import (
    check_report, copy_bag, fresh_lift, NODE, read_bag, record_door_cycle, TOPIC_REFERENCE)
from support.constants import CONFIG_BUILDING, GOLDEN, PAPER_LIMITS
from support.session_bag import timed_door_fields

TOPIC_CAR_STATE = NODE + '/car_state'
STORE = bag_types.installed_typestore()
CODE = {name: code for code, name in enumerate(DOOR_STATES)}
MOTION_CODES = {0: CarState.STOPPED, 1: CarState.UP, -1: CarState.DOWN}


def _golden_set_points():
    """Return the golden bag's set-points: (stamps in ns, whether each moves at its stamp)."""
    messages = [m for _, m in read_bag(GOLDEN)[TOPIC_REFERENCE]]
    stamps = np.array([stamp_ns(m.header.stamp) for m in messages], dtype=np.int64)
    moving = np.array([m.velocity != 0.0 or m.acceleration != 0.0 for m in messages])
    return stamps, moving


STAMPS, MOVING = _golden_set_points()
FIRST_MOVE = int(np.argmax(MOVING))  # the first set-point that moves: journey 1's first


def _golden_segments():
    """Return the golden bag's motions as the car's segments, by start (ns)."""
    segments = []
    for _, m in read_bag(GOLDEN)[NODE + '/journey']:
        kind = KIND_NAMES[m.kind]
        start = MotionState(m.start_position, m.start_velocity, m.start_acceleration)
        limits = LiftLimits(m.max_velocity, m.max_acceleration, m.max_jerk)
        motion = rebuild(kind, start, m.target_position, m.distance, limits)
        segments.append(Segment(m.journey_id, kind, stamp_ns(m.header.stamp), start, motion,
                                limits, motion.end_position, m.goal_floor))
    return sorted(segments, key=lambda segment: segment.start_ns)


SEGMENTS = _golden_segments()


def golden_status(stamp):
    """Return the car's state (rules.CarStatus) at ``stamp`` ns of the golden recording.

    The car of the shipped building (the golden node's) on the motion in force then, as the
    node fills ~/car_state.
    """
    car = Car(CONFIG_BUILDING, PAPER_LIMITS, 0.0)  # ratings: no motion is planned here
    for segment in SEGMENTS:
        if segment.start_ns <= stamp:
            car.segment = segment
    return car.status(int(stamp))


def car_state(stamp, door, store=STORE, shift=0):
    """Return a CarState of ``store`` stamped ``stamp`` ns with door_state ``door`` (a code).

    Its other fields are the golden car's at ``stamp`` - ``shift`` (a copy of the golden bag
    shifted by ``shift`` ns). With ``door`` None, one without door_state (the type before the
    door).
    """
    types = store.types
    sec, nanosec = divmod(int(stamp), 1_000_000_000)
    header = types['std_msgs/msg/Header'](
        stamp=types['builtin_interfaces/msg/Time'](sec=sec, nanosec=nanosec), frame_id='shaft')
    status = golden_status(stamp - shift)
    return types[topics.CAR_STATE_TYPE](
        header=header, current_floor=status.current_floor,
        destination_floor=status.destination_floor,
        next_stoppable_floor=status.next_stoppable_floor,
        motion_state=MOTION_CODES[status.direction], position=status.position,
        velocity=status.velocity, fault='', **({} if door is None else {'door_state': door}),
        **timed_door_fields(types[topics.CAR_STATE_TYPE]))


def with_doors(tmp_path, doors, transform=None, log_ns=None):
    """Copy the golden bag with a car state for each (stamp ns, door state name) of ``doors``.

    Each is received 1 ms after its stamp, or at ``log_ns`` (one per car state) if given.
    """
    log_ns = [s + 1_000_000 for s, _ in doors] if log_ns is None else log_ns
    extra = [(TOPIC_CAR_STATE, topics.CAR_STATE_TYPE, int(log), car_state(stamp, CODE[door]))
             for (stamp, door), log in zip(doors, log_ns)]
    return copy_bag(GOLDEN, tmp_path / 'doors', transform, extra=extra)


def _every_second():
    """Return closed-door car states once a second after the first set-point's stamp."""
    return [(stamp, CLOSED) for stamp in range(int(STAMPS[0]) + 1_000_000_000,
                                               int(STAMPS[-1]), 1_000_000_000)]


def _opened_before_the_first_move(closed_at):
    """Car states: closed at the first set-point, open during the rest, CLOSED at ``closed_at``."""
    return [(STAMPS[0], CLOSED), (STAMPS[3], OPENING), (STAMPS[6] + 1234, OPEN),
            (STAMPS[9], CLOSING), (closed_at, CLOSED)] + [
        s for s in _every_second() if s[0] > closed_at]


def test_door_codes_are_car_states():
    """The checker's door_state codes are CarState's constants."""
    assert [CODE[CLOSED], CODE[OPENING], CODE[OPEN], CODE[CLOSING]] == [
        CarState.DOOR_CLOSED, CarState.DOOR_OPENING, CarState.DOOR_OPEN, CarState.DOOR_CLOSING]


def test_car_state_definition_and_hash_are_the_built_interfaces():
    """bag_types embeds CarState's fields (with door_state) and rosidl's RIHS01 hash."""
    share = share_directory(topics.INTERFACE_PACKAGE)
    rosidl = json.loads((share / 'msg' / 'CarState.json').read_text())
    msgdef, rihs01 = bag_types.message_definition(STORE, topics.CAR_STATE_TYPE)
    assert rihs01 == rosidl['type_hashes'][0]['hash_string']
    fields = msgdef.split('=' * 80, 1)[0]
    assert fields.startswith('uint8 STOPPED=0\n'), msgdef
    assert 'uint8 DOOR_CLOSING=3\n' in fields and fields.endswith(
        'float64 velocity\nuint8 door_state\nstring fault\nfloat64 door_position\n'
        'float64 door_velocity\nfloat64 door_acceleration\nfloat64 door_travel\n'
        'float64 door_max_velocity\nfloat64 door_max_acceleration\n'
        'float64 door_max_jerk\n'), msgdef  # the power door's fields (issue 26) last
    assert '\nMSG: std_msgs/Header\n' in msgdef


def test_golden_bag_says_the_door_was_not_checked():
    report, text = check_report(GOLDEN)
    assert not report.problems, text
    assert '~/car_state not in the bag: the door was not checked' in text, text


def test_door_closed_throughout_passes(tmp_path):
    report, text = check_report(with_doors(tmp_path, [(STAMPS[0], CLOSED)] + _every_second()))
    assert not report.problems, text
    states = 1 + len(_every_second())
    assert (f'{TOPIC_CAR_STATE}: {states} car states ({states} CLOSED, 0 OPENING, 0 OPEN, '
            f'0 CLOSING); {STAMPS.size} set-points checked against the door\n') in text + '\n'


def test_door_cycle_at_rest_closed_at_the_first_move_passes(tmp_path):
    """Closed exactly at the first moving set-point's stamp: closed at that stamp."""
    doors = _opened_before_the_first_move(STAMPS[FIRST_MOVE])
    report, text = check_report(with_doors(tmp_path, doors))
    assert not report.problems, text
    assert f'({len(doors) - 3} CLOSED, 1 OPENING, 1 OPEN, 1 CLOSING)' in text, text


def test_door_closed_one_ns_after_the_first_move_fails(tmp_path):
    report, text = check_report(with_doors(tmp_path, _opened_before_the_first_move(
        STAMPS[FIRST_MOVE] + 1)))
    assert len(report.problems) == 1, text
    problem, = report.problems
    assert problem.startswith('~/reference set-points that move while the door is not CLOSED '
                              f'(1): message #{FIRST_MOVE} on {TOPIC_REFERENCE} '), problem
    assert f'stamp {STAMPS[FIRST_MOVE]} ns: velocity ' in problem, problem
    assert (f'with the door CLOSING (from message #3 on {TOPIC_CAR_STATE} (log time '
            f'{STAMPS[9] + 1_000_000} ns, stamp {STAMPS[9]} ns))') in problem, problem


@pytest.mark.parametrize('door', [OPENING, OPEN, CLOSING])
def test_set_point_moving_with_the_door_not_closed_fails(tmp_path, door):
    """The door is ``door`` from one moving set-point's stamp until 1 ns after it."""
    middle = FIRST_MOVE + 20
    assert MOVING[middle]
    doors = [(STAMPS[0], CLOSED), (STAMPS[middle], door), (STAMPS[middle] + 1, CLOSED)]
    report, text = check_report(with_doors(tmp_path, doors))
    assert len(report.problems) == 1, text
    assert report.problems[0].startswith(
        '~/reference set-points that move while the door is not CLOSED (1): '
        f'message #{middle} on {TOPIC_REFERENCE} '), text
    assert f'stamp {STAMPS[middle]} ns: velocity ' in text, text
    assert f'with the door {door} (from message #1 on {TOPIC_CAR_STATE} ' in text, text


def _nudge(index):
    """Return a copy_bag transform that moves rest set-points ``index``, + 1 up by 1 mm.

    A re-home there and back: held by two set-points, as a re-home is (check-bag fails a
    single set-point elsewhere as a re-home the bag does not say).
    """
    def transform(topic, i, message):
        if topic == TOPIC_REFERENCE and i in (index, index + 1):
            return dataclasses.replace(message, position=message.position + 1e-3)
        return message
    return transform


def test_position_change_with_the_door_open_fails(tmp_path):
    """Two set-points at rest 1 mm off (a re-home there and back) with the door open: both fail."""
    nudged = 20
    assert nudged < FIRST_MOVE
    doors = [(STAMPS[0], OPEN), (STAMPS[FIRST_MOVE], CLOSED)]
    report, text = check_report(with_doors(tmp_path, doors, _nudge(nudged)))
    assert len(report.problems) == 1, text
    assert report.problems[0].startswith(
        '~/reference set-points that move while the door is not CLOSED (2): '
        f'message #{nudged} on {TOPIC_REFERENCE} '), text
    assert (f'stamp {STAMPS[nudged]} ns: position ' in text
            and f'at the set-point before (stamp {STAMPS[nudged - 1]} ns), with the door OPEN '
            'and never CLOSED in between' in text), text
    assert f'; message #{nudged + 2} on {TOPIC_REFERENCE} ' in text, text


def test_position_change_with_the_door_closed_in_between_passes_only_there(tmp_path):
    """Closed for a moment between two set-points: the move into the second one passes."""
    nudged = 20
    doors = [(STAMPS[0], OPEN), (STAMPS[nudged - 1] + 1, CLOSED),
             (STAMPS[nudged] - 1, OPENING), (STAMPS[FIRST_MOVE], CLOSED)]
    report, text = check_report(with_doors(tmp_path, doors, _nudge(nudged)))
    assert len(report.problems) == 1, text
    assert report.problems[0].startswith(
        '~/reference set-points that move while the door is not CLOSED (1): '
        f'message #{nudged + 2} on {TOPIC_REFERENCE} '), text
    assert 'with the door OPENING and never CLOSED in between' in text, text


RESTART_NS = int(STAMPS[-1] - STAMPS[0]) + 5_000_000_000  # the second run starts this later


def golden_runs(path, doors, shifts=(0, RESTART_NS), store=STORE):
    """Write the golden bag's messages once per shift (ns) of ``shifts``: a node's runs.

    Stamps and log times of each copy are shifted alike; car states ``doors``
    [(stamp ns, door state name or None)] of ``store``'s CarState are added, each received
    1 ms after its stamp.
    """
    with AnyReader([GOLDEN]) as reader, Writer(
            path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        out = {c.id: writer.add_connection(
            c.topic, c.msgtype, msgdef=c.msgdef.data, rihs01=c.digest,
            offered_qos_profiles=c.ext.offered_qos_profiles) for c in reader.connections}
        for shift in shifts:
            for c, log_ns, raw in reader.messages():
                message = reader.deserialize(raw, c.msgtype)
                if hasattr(message, 'header'):
                    sec, nanosec = divmod(stamp_ns(message.header.stamp) + shift, 10**9)
                    message.header.stamp.sec, message.header.stamp.nanosec = sec, nanosec
                writer.write(out[c.id], log_ns + shift,
                             reader.typestore.serialize_cdr(message, c.msgtype))
        states = writer.add_connection(TOPIC_CAR_STATE, topics.CAR_STATE_TYPE, typestore=store)
        for stamp, door in doors:
            shift = max(s for s in shifts if stamp >= STAMPS[0] + s)
            writer.write(states, int(stamp) + 1_000_000, store.serialize_cdr(
                car_state(stamp, CODE.get(door), store, shift), topics.CAR_STATE_TYPE))
    return path


def test_door_state_ends_with_its_run_of_the_node(tmp_path):
    """A restarted node's set-points are not judged by the door of the run before."""
    late = FIRST_MOVE + 3  # the second run's first car state: after its first moves
    doors = [(STAMPS[0], CLOSED), (STAMPS[-1] + 1, OPEN), (STAMPS[late] + RESTART_NS, CLOSED)]
    report, text = check_report(golden_runs(tmp_path / 'restarted', doors))
    assert not report.problems, text
    assert 'node restarted' in text, text
    assert (f'{2 * STAMPS.size - late} set-points checked against the door, {late} before the '
            'first car state of their run (door unknown, not checked)') in text, text
    # Within one run, the same door fails the set-points it is in force at.
    doors[1] = (STAMPS[FIRST_MOVE + 1], OPEN)
    report, text = check_report(golden_runs(tmp_path / 'within', doors))
    assert len(report.problems) == 1, text
    assert report.problems[0].startswith(
        '~/reference set-points that move while the door is not CLOSED (') and (
        f'): message #{FIRST_MOVE + 1} on {TOPIC_REFERENCE} ') in report.problems[0], text


def test_car_state_of_before_the_door_is_not_checked(tmp_path):
    """A bag of a node older than the door: its CarState has no door_state."""
    share = share_directory(topics.INTERFACE_PACKAGE)
    old = (share / 'msg' / 'CarState.msg').read_text().replace('uint8 door_state', '#')
    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_msg(old, topics.CAR_STATE_TYPE))
    doors = [(STAMPS[0], None), (STAMPS[FIRST_MOVE], None)]
    report, text = check_report(golden_runs(tmp_path / 'old', doors, (0,), store))
    assert not report.problems, text
    assert (f'{TOPIC_CAR_STATE} has no door_state (recorded by a node older than the door): '
            'the door was not checked') in text, text


def test_set_points_before_the_first_car_state_are_not_checked(tmp_path):
    report, text = check_report(with_doors(tmp_path, [(STAMPS[5], OPEN), (STAMPS[7], CLOSED)]))
    assert not report.problems, text
    assert (f'{STAMPS.size - 5} set-points checked against the door, 5 before the first car '
            'state of their run (door unknown, not checked)') in text, text


def test_car_state_stamps_going_backwards_fail(tmp_path):
    doors = [(STAMPS[0], CLOSED), (STAMPS[10], CLOSED), (STAMPS[10] - 1, CLOSED)]
    log_ns = [STAMPS[0], STAMPS[10], STAMPS[10] + 1]
    report, text = check_report(with_doors(tmp_path, doors, log_ns=log_ns))
    assert report.problems == [
        f'{TOPIC_CAR_STATE} header.stamp runs backwards within a run of the node (1): message '
        f'#2 on {TOPIC_CAR_STATE} (log time {STAMPS[10] + 1} ns, stamp {STAMPS[10] - 1} ns) '
        f'after stamp {STAMPS[10]} ns'], text


def test_unknown_door_state_fails(tmp_path):
    path = with_doors(tmp_path, [(STAMPS[0], CLOSED), (STAMPS[1], CLOSED)])
    changed = copy_bag(path, tmp_path / 'unknown', lambda topic, i, m: dataclasses.replace(
        m, door_state=7) if topic == TOPIC_CAR_STATE and i == 0 else m)
    report, text = check_report(changed)
    assert report.problems == [
        f'{TOPIC_CAR_STATE} messages with a door_state that is none of 0 CLOSED, 1 OPENING, '
        f'2 OPEN, 3 CLOSING (1): message #0 on {TOPIC_CAR_STATE} (log time '
        f'{STAMPS[0] + 1_000_000} ns, stamp {STAMPS[0]} ns): 7'], text


@pytest.fixture(scope='module')
def lift(start_lift_node, ros_probe):
    """Return the module's node (the recorder's default name), with quick doors (0.3 s, 0.4 s)."""
    return fresh_lift(start_lift_node, ros_probe, NODE[1:], door_open_time=0.3,
                      door_close_time=0.4)


@pytest.mark.parametrize('storage', topics.STORAGES)
def test_recorded_door_cycle_passes_and_fails_with_the_door_closed_late(lift, tmp_path,
                                                                        storage):
    """A real node's bag: ~/car_state as published, every transition; check-bag passes it.

    Then the same bag with the door said CLOSED only after the first set-point of the motion
    back to G fails at that set-point.
    """
    path = tmp_path / 'door'
    output = record_door_cycle(lift, path, storage)
    topic = lift.process.fqn + '/car_state'
    assert f'record: first message on {topic}' in output, output
    states = [m for _, m in read_bag(path)[topic]]
    doors = [DOOR_STATES[m.door_state] for m in states]
    changes = [door for k, door in enumerate(doors) if k == 0 or door != doors[k - 1]]
    assert changes == [CLOSED, OPENING, OPEN, CLOSING, CLOSED], doors
    with AnyReader([path]) as reader:
        connection, = [c for c in reader.connections if c.topic == topic]
    msgdef, rihs01 = bag_types.message_definition(STORE, topics.CAR_STATE_TYPE)
    assert (connection.msgtype, connection.digest) == (topics.CAR_STATE_TYPE, rihs01)
    assert connection.msgdef.data == msgdef
    qos = connection.ext.offered_qos_profiles[0]
    assert (qos.reliability.name, qos.durability.name) == ('RELIABLE', 'VOLATILE')
    report, text = check_report(path)
    assert not report.problems, text
    counts = ', '.join(f'{doors.count(door)} {door}' for door in DOOR_STATES)
    assert f'{topic}: {len(states)} car states ({counts}); ' in text, text

    # The door closed at the instant the motion back to G starts; say it closed only after
    # that motion's first moving set-point: the car states up to there say CLOSING.
    closed_ns = stamp_ns(states[len(doors) - 1 - doors[::-1].index(CLOSING) + 1].header.stamp)
    set_points = [m for _, m in read_bag(path)[TOPIC_REFERENCE]]
    first = next(k for k, m in enumerate(set_points) if stamp_ns(m.header.stamp) >= closed_ns
                 and (m.velocity != 0.0 or m.acceleration != 0.0))
    first_ns = stamp_ns(set_points[first].header.stamp)
    late = copy_bag(path, tmp_path / 'late', lambda name, i, m: dataclasses.replace(
        m, door_state=CODE[CLOSING]) if name == topic and closed_ns <= stamp_ns(
        m.header.stamp) <= first_ns else m)
    report, text = check_report(late)
    assert len(report.problems) == 1, text
    assert report.problems[0].startswith(
        '~/reference set-points that move while the door is not CLOSED (') and (
        f'): message #{first} on {TOPIC_REFERENCE} ') in report.problems[0], text
    assert f'stamp {first_ns} ns: velocity ' in text and 'with the door CLOSING' in text, text
