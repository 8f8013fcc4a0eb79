"""Record the lift_kinematics node's streams into rosbag2 bags, and check bags against the math.

``lift-kinematics record OUTPUT`` subscribes to a node's ``~/reference``,
``~/reference_velocity`` and ``~/journey`` topics and writes the serialized CDR bytes as
received, stamped with the receive time, into a rosbag2 bag (storage ``mcap`` or ``sqlite3``)
with each type's message definition and RIHS01 type hash embedded, as ``ros2 bag record``
(Jazzy) writes them. The rclpy part lives in :mod:`lift_kinematics.recorder`, imported only
when recording, so the pure CLI commands never import rclpy.

``lift-kinematics check-bag BAG`` reads such a bag, or one that ``ros2 bag record`` wrote,
rebuilds every journey from its ``~/journey`` message with :func:`plan_journey`, and checks

- the journey message itself (condition, journey_time, switch_times t1..tn, peaks);
- every ``~/reference`` set-point against ``journey.sample(t)`` at its time_from_start
  (t = whole ns * 1e-9): jerk J, acceleration A, velocity V, distance D and
  position = start_position + D, and that its journey_id names a recorded journey;
- the rest state before the first journey (journey_id 0);
- ``~/reference_velocity`` against the reference velocity it was published with;
- the stream: time order, rate and gaps, from header stamps and from log (receive) times.

Topics that are not a lift_kinematics node's are listed and ignored; a bag with none of ours,
or (unless ``--allow-no-journey``) with no journey and no set-point checked against one, fails.
Exit codes: 0 every check passed; 1 a check failed or the bag cannot be read (the report says
which message, what was expected and what was found); 2 bad arguments.
"""

import argparse
import os
import pathlib
import sys

import numpy as np
from rosbags.interfaces import MessageDefinitionFormat
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_types_from_idl, get_types_from_msg, get_typestore, Stores

from lift_kinematics.kinematics import LiftLimits, plan_journey

INTERFACE_PACKAGE = 'lift_kinematics_interfaces'
REFERENCE_TYPE = 'lift_kinematics_interfaces/msg/LiftReference'
JOURNEY_TYPE = 'lift_kinematics_interfaces/msg/Journey'
VELOCITY_TYPE = 'std_msgs/msg/Float64'
# The node's private topics (relative to its fully qualified name) and their types.
TOPIC_TYPES = {
    'reference': REFERENCE_TYPE,
    'reference_velocity': VELOCITY_TYPE,
    'journey': JOURNEY_TYPE,
}
CUSTOM_TYPES = (REFERENCE_TYPE, JOURNEY_TYPE)
STORAGES = ('mcap', 'sqlite3')
DEFAULT_STORAGE = 'mcap'
DEFAULT_NODE = '/lift_kinematics'
# The node publishes journey.sample(t) itself, so a faithful bag matches to rounding (0 in
# practice); the same absolute bound applies to every quantity (m, m/s, m/s^2, m/s^3, s).
DEFAULT_TOLERANCE = 1e-9
DEFAULT_MAX_GAP = 0.5  # s between consecutive set-points, in header stamps and in log times
_SEPARATOR = '=' * 80 + '\n'
_STORAGE_SUFFIXES = {'.mcap': 'mcap', '.db3': 'sqlite3'}
_LISTED = 5  # offending messages listed per problem; the rest are counted
# Set-points either side searched for a ~/reference_velocity value's pair (seen: DDS delivers
# the first values after a match up to 10 set-points late).
_PAIR_WINDOW = 25
_PAIR_STEPS = 3  # a step between set-points longer than this many median steps is a gap


class BagError(Exception):
    """A bag or type definition that cannot be read; the message says what and why."""


# --- message definitions -----------------------------------------------------------------

def share_directory(package):
    """Return the installed share directory of ``package``, or None if it is not installed.

    Looks in every prefix of AMENT_PREFIX_PATH, then in this interpreter's prefix (the venv
    is a ROS prefix), as ament_index does for an installed package.
    """
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    for prefix in prefixes + [sys.prefix]:
        candidate = pathlib.Path(prefix, 'share', package)
        if (candidate / 'package.xml').is_file():
            return candidate
    return None


def installed_typestore():
    """Return a rosbags typestore of ROS 2 Jazzy plus our installed .msg definitions.

    :raises BagError: if lift_kinematics_interfaces is not installed
    """
    share = share_directory(INTERFACE_PACKAGE)
    if share is None:
        raise BagError(f'{INTERFACE_PACKAGE} is not installed (no share/{INTERFACE_PACKAGE} '
                       'under AMENT_PREFIX_PATH or this interpreter\'s prefix)')
    typestore = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for msgtype in CUSTOM_TYPES:
        path = share / 'msg' / (msgtype.rsplit('/', 1)[1] + '.msg')
        try:
            types.update(get_types_from_msg(path.read_text(encoding='utf-8'), msgtype))
        except OSError as error:
            raise BagError(f'cannot read the definition of {msgtype}: {error}') from None
    typestore.register(types)
    return typestore


def message_definition(typestore, msgtype):
    """Return (definition text, RIHS01 hash) of ``msgtype`` in rosbag2's ``ros2msg`` form.

    The text is the type's fields followed by each nested type after a line of 80 '=' and
    ``MSG: pkg/Type``, which is what ``ros2 bag record`` (Jazzy) embeds and other tools parse.
    """
    text, _ = typestore.generate_msgdef(msgtype, ros_version=2)
    return text, typestore.hash_rihs01(msgtype)


def _types_from_definition(msgdef, msgtype):
    """Parse one embedded message definition (ros2msg or ros2idl) into a rosbags types dict."""
    if msgdef.format == MessageDefinitionFormat.MSG:
        return get_types_from_msg(msgdef.data, msgtype)
    types = {}
    if msgdef.data.startswith(_SEPARATOR + 'IDL: '):
        for section in msgdef.data.split(_SEPARATOR)[1:]:
            types.update(get_types_from_idl(section.split('\n', 1)[1]))
    else:
        types.update(get_types_from_idl(msgdef.data))
    return types


# --- reading a bag -----------------------------------------------------------------------

class Report:
    """Lines of a check-bag report and the problems found (each one names what failed)."""

    def __init__(self):
        """Start an empty report."""
        self.lines = []
        self.problems = []

    def info(self, text):
        """Add a line that states what was checked or found."""
        self.lines.append(text)

    def fail(self, text):
        """Record a problem; any problem makes the check fail."""
        self.problems.append(text)

    def fail_each(self, what, items):
        """Record one problem for ``what``, listing the first few of ``items`` (strings)."""
        listed = '; '.join(items[:_LISTED])
        more = f'; and {len(items) - _LISTED} more' if len(items) > _LISTED else ''
        self.fail(f'{what} ({len(items)}): {listed}{more}')

    def text(self):
        """Return the report as printable text, ending with a PASS or FAIL line."""
        lines = list(self.lines)
        if self.problems:
            lines.append(f'FAIL: {len(self.problems)} problem(s):')
            lines.extend(f'  - {problem}' for problem in self.problems)
        return '\n'.join(lines)


class _Topic:
    """One of our topics in the bag: its connection and its decoded messages."""

    def __init__(self, connection):
        self.connection = connection
        self.name = connection.topic
        self.read = 0  # messages read from the bag, decodable or not
        self.log_ns = []
        self.messages = []


def _classify(connections, report, node_filter):
    """Split connections into ours (grouped by node name) and foreign ones, reporting both."""
    ours = {}
    for connection in sorted(connections, key=lambda c: c.topic):
        node, _, kind = connection.topic.rpartition('/')
        expected = TOPIC_TYPES.get(kind)
        count = f'{connection.msgcount} msgs'
        if expected is None or connection.msgtype != expected or not node:
            why = f'has type {connection.msgtype}, expected {expected}' if expected else (
                'not a lift_kinematics topic')
            report.info(f'  {connection.topic} [{connection.msgtype}] {count}: ignored ({why})')
            continue
        if node_filter is not None and node != node_filter:
            report.info(f'  {connection.topic} [{connection.msgtype}] {count}: ignored '
                        f'(not node {node_filter})')
            continue
        report.info(f'  {connection.topic} [{connection.msgtype}] {count}')
        topics = ours.setdefault(node, {})
        if kind in topics:
            raise BagError(f'{connection.topic} appears twice in the bag (two connections of '
                           f'type {connection.msgtype}); cannot tell their streams apart')
        topics[kind] = _Topic(connection)
    return ours


def _bag_typestore(topics, report):
    """Return a typestore that decodes our topics: embedded definitions, else installed ones.

    :raises BagError: if a definition cannot be parsed or disagrees with the bag's type hash
    """
    embedded = {}
    for topic in topics:
        msgdef = topic.connection.msgdef
        if msgdef.format != MessageDefinitionFormat.NONE and topic.connection.msgtype:
            embedded.setdefault(topic.connection.msgtype, msgdef)
    missing = {t.connection.msgtype for t in topics} - set(embedded)
    if missing & set(CUSTOM_TYPES):
        typestore = installed_typestore()
        report.info(f'  definitions: installed .msg files for {", ".join(sorted(missing))}')
    else:
        typestore = get_typestore(Stores.ROS2_JAZZY)
    for msgtype, msgdef in sorted(embedded.items()):
        try:
            typestore.register(_types_from_definition(msgdef, msgtype))
        except Exception as error:  # noqa: B902 - rosbags' parser raises many kinds
            raise BagError(f'the bag\'s embedded definition of {msgtype} cannot be used: '
                           f'{error}') from None
    if embedded:
        report.info(f'  definitions: embedded in the bag for {", ".join(sorted(embedded))}')
    for topic in topics:
        digest = topic.connection.digest
        if digest and digest.startswith('RIHS01_'):
            have = typestore.hash_rihs01(topic.connection.msgtype)
            if have != digest:
                raise BagError(f'{topic.name}: the bag says type hash {digest}, but the '
                               f'definition used to decode it hashes to {have} (recorded '
                               'with a different message definition)')
    return typestore


def _read_messages(reader, groups, typestore, report):
    """Decode every message of our topics, in log-time order, into their _Topic lists."""
    by_id = {t.connection.id: t for g in groups.values() for t in g.values()}
    undecodable = []
    for connection, log_ns, raw in reader.messages(
            connections=[t.connection for t in by_id.values()]):
        topic = by_id[connection.id]
        topic.read += 1
        try:
            message = typestore.deserialize_cdr(raw, connection.msgtype)
        except Exception as error:  # noqa: B902 - a corrupt message raises many kinds
            undecodable.append(f'message #{topic.read - 1} on {topic.name} at log time '
                               f'{log_ns} ns: {error}')
            continue
        topic.log_ns.append(log_ns)
        topic.messages.append(message)
    if undecodable:
        report.fail_each('messages that cannot be decoded', undecodable)
    for topic in by_id.values():
        declared = topic.connection.msgcount
        if declared and topic.read < declared:
            report.fail(f'{topic.name}: the bag declares {declared} messages but holds only '
                        f'{topic.read} (truncated or corrupt file)')


def _open_and_read(path, report, node_filter):
    """Read the bag at ``path``; return its groups of our topics by node name.

    :raises BagError: for a file that is missing, truncated, corrupt or not a rosbag2 bag
    """
    path = pathlib.Path(path)
    if not path.exists():
        raise BagError(f'{path} does not exist')
    if path.is_dir() and not (path / 'metadata.yaml').is_file():
        raise BagError(f'{path} has no metadata.yaml, so it is not a complete rosbag2 bag (was '
                       'the recording stopped cleanly?); its storage file can be checked '
                       'on its own')
    try:
        with Reader(path) as reader:
            duration = reader.duration * 1e-9 if reader.message_count else 0.0
            files = sorted(path.iterdir()) if path.is_dir() else [path]
            storage = ', '.join(sorted({_STORAGE_SUFFIXES[f.suffix] for f in files
                                        if f.suffix in _STORAGE_SUFFIXES}))
            report.info(f'bag {path}: {storage}, {reader.message_count} messages, '
                        f'{duration:.3f} s, written by {reader.ros_distro or "unknown"}')
            report.info('topics:')
            groups = _classify(reader.connections, report, node_filter)
            if not groups:
                return groups
            typestore = _bag_typestore([t for g in groups.values() for t in g.values()],
                                       report)
            _read_messages(reader, groups, typestore, report)
            return groups
    except BagError:
        raise
    except Exception as error:  # noqa: B902 - rosbags raises many kinds on corrupt files
        raise BagError(f'cannot read {path}: {type(error).__name__}: {error} (truncated or '
                       'corrupt file?)') from None


# --- the checks --------------------------------------------------------------------------

def _ns(duration):
    """Return the whole nanoseconds of a builtin_interfaces Time or Duration."""
    return int(duration.sec) * 1_000_000_000 + int(duration.nanosec)


def _num(value):
    """Return ``value`` (a Python or numpy float) as its shortest exact repr."""
    return repr(float(value))


def _bad(error, tolerance):
    """Return True where ``error`` exceeds ``tolerance`` or is NaN (NaN never passes)."""
    return ~(np.abs(error) <= tolerance)


class _Journey:
    """A recorded ~/journey message and the journey the library plans from it."""

    def __init__(self, message, log_ns):
        self.message = message
        self.log_ns = log_ns
        self.id = int(message.journey_id)
        self.start_position = float(message.start_position)
        self.stamp_ns = _ns(message.header.stamp)
        self.planned = None

    def key(self):
        """Return every field of the message as a comparable tuple."""
        m = self.message
        return (self.id, self.stamp_ns, m.header.frame_id, m.start_position, m.distance,
                m.max_velocity, m.max_acceleration, m.max_jerk, m.condition, m.journey_time,
                m.peak_velocity, m.peak_acceleration, tuple(m.switch_times))

    def describe(self):
        """Return a short line naming the journey's plan (from the message, not the library)."""
        m = self.message
        return (f'journey {self.id}: condition {m.condition}, d = {m.distance:+.6g} m from '
                f'{m.start_position:.6g} m, v = {m.max_velocity:g} m/s, '
                f'a = {m.max_acceleration:g} m/s^2, j = {m.max_jerk:g} m/s^3, '
                f'T = {m.journey_time:.6f} s')


def _check_journey_message(journey, tolerance, report):
    """Plan ``journey`` with the library and compare the message's own fields with the plan."""
    m = journey.message
    name = f'journey {journey.id} (~/journey message at log time {journey.log_ns} ns)'
    try:
        limits = LiftLimits(max_velocity=m.max_velocity, max_acceleration=m.max_acceleration,
                            max_jerk=m.max_jerk)
        journey.planned = plan_journey(m.distance, limits)
    except ValueError as error:
        report.fail(f'{name}: cannot be planned: {error}')
        return
    planned = journey.planned
    if m.condition != planned.condition:
        report.fail(f'{name}: condition: expected {planned.condition!r}, found {m.condition!r}')
    scalars = (('journey_time', m.journey_time, planned.duration, 's'),
               ('peak_velocity', m.peak_velocity, planned.peak_velocity, 'm/s'),
               ('peak_acceleration', m.peak_acceleration, planned.peak_acceleration, 'm/s^2'))
    for field, found, expected, unit in scalars:
        if _bad(found - expected, tolerance):
            report.fail(f'{name}: {field}: expected {_num(expected)} {unit}, found {_num(found)} '
                        f'{unit}')
    found = np.asarray(m.switch_times, dtype=np.float64)
    expected = planned.switch_times
    if found.shape != expected.shape or np.any(_bad(found - expected, tolerance)):
        report.fail(f'{name}: switch_times: expected {expected.tolist()} s, '
                    f'found {found.tolist()} s')


def _journeys(topic, tolerance, report):
    """Return the recorded journeys by id, each checked against the library."""
    journeys = {}
    duplicates = 0
    for message, log_ns in zip(topic.messages, topic.log_ns):
        journey = _Journey(message, log_ns)
        seen = journeys.get(journey.id)
        if seen is None:
            journeys[journey.id] = journey
            report.info('  ' + journey.describe())
            _check_journey_message(journey, tolerance, report)
        elif seen.key() == journey.key():
            duplicates += 1
        else:
            report.fail(f'journey {journey.id}: two different ~/journey messages (log times '
                        f'{seen.log_ns} and {log_ns} ns): {seen.describe()} / '
                        f'{journey.describe()}')
    if 0 in journeys:
        report.fail('a ~/journey message has journey_id 0, which the node reserves for the '
                    'rest state before any journey')
    if duplicates:
        report.info(f'  {duplicates} repeated identical ~/journey message(s) ignored')
    return journeys


class _Stream:
    """The ~/reference set-points of one node as arrays, in log-time order."""

    def __init__(self, topic):
        messages = topic.messages
        self.topic = topic.name
        self.log_ns = np.array(topic.log_ns, dtype=np.int64)
        self.stamp_ns = np.array([_ns(m.header.stamp) for m in messages], dtype=np.int64)
        self.journey_id = np.array([m.journey_id for m in messages], dtype=np.int64)
        self.tfs_ns = np.array([_ns(m.time_from_start) for m in messages], dtype=np.int64)
        self.values = {
            field: np.array([getattr(m, field) for m in messages], dtype=np.float64)
            for field in ('jerk', 'acceleration', 'velocity', 'distance', 'position')
        }

    def where(self, index):
        """Name message ``index`` for a report: its number, topic, log time, time_from_start."""
        return (f'message #{index} on {self.topic} (log time {self.log_ns[index]} ns, '
                f'journey_id {self.journey_id[index]}, time_from_start '
                f'{self.tfs_ns[index] * 1e-9:.9f} s)')


_UNITS = {'jerk': 'm/s^3', 'acceleration': 'm/s^2', 'velocity': 'm/s', 'distance': 'm',
          'position': 'm'}


def _compare(stream, indices, expected, label, tolerance, report):
    """Compare stream values at ``indices`` with ``expected`` arrays; return max errors."""
    errors = {}
    for field, want in expected.items():
        found = stream.values[field][indices]
        error = found - want
        bad = np.flatnonzero(_bad(error, tolerance))
        errors[field] = float(np.max(np.abs(error))) if error.size else 0.0
        if bad.size:
            unit = _UNITS[field]
            worst = bad[np.argmax(np.nan_to_num(np.abs(error[bad]), nan=np.inf))]
            errors[field] = float(np.abs(error[worst]))
            report.fail(f'{label}: {field} out of tolerance in {bad.size} of {indices.size} '
                        f'set-points; worst {stream.where(indices[worst])}: expected '
                        f'{_num(want[worst])} {unit}, found {_num(found[worst])} {unit}')
    return errors


def _check_rest(stream, indices, tolerance, report):
    """Check one run of set-points with journey_id 0 (before any journey or after a re-home).

    The car is at rest: J = A = V = D = 0, time_from_start 0, and one constant position.
    """
    zeros = np.zeros(indices.size)
    position = stream.values['position'][indices]
    expected = {'jerk': zeros, 'acceleration': zeros, 'velocity': zeros, 'distance': zeros,
                'position': np.full(indices.size, position[0])}
    label = f'rest (journey_id 0) from {stream.where(indices[0])}'
    _compare(stream, indices, expected, label, tolerance, report)
    moved = np.flatnonzero(stream.tfs_ns[indices] != 0)
    if moved.size:
        report.fail(f'{label}: time_from_start is not 0 in {moved.size} set-point(s); first '
                    f'{stream.where(indices[moved[0]])}')
    report.info(f'  rest (journey_id 0): {indices.size} set-points at position '
                f'{_num(position[0])} m')


def _check_journey_samples(stream, indices, journey, tolerance, report):
    """Compare the set-points of one journey with journey.sample(t) at their time_from_start."""
    t = stream.tfs_ns[indices] * 1e-9
    sample = journey.planned.sample(t)
    expected = {'jerk': sample.jerk, 'acceleration': sample.acceleration,
                'velocity': sample.velocity, 'distance': sample.position,
                'position': journey.start_position + sample.position}
    errors = _compare(stream, indices, expected, f'journey {journey.id}', tolerance, report)
    backwards = np.flatnonzero(np.diff(stream.tfs_ns[indices]) <= 0)
    if backwards.size:
        report.fail_each(f'journey {journey.id}: time_from_start does not increase',
                         [stream.where(indices[i + 1]) for i in backwards])
    lag = stream.stamp_ns[indices] - journey.stamp_ns - stream.tfs_ns[indices]
    off = np.flatnonzero(_bad(lag * 1e-9, tolerance))
    if off.size:
        worst = off[np.argmax(np.abs(lag[off]))]
        report.fail(f'journey {journey.id}: header.stamp - journey start != time_from_start in '
                    f'{off.size} set-point(s); worst {stream.where(indices[worst])}: differs by '
                    f'{lag[worst] * 1e-9:.9f} s')
    coverage = 'complete' if t[-1] >= journey.planned.duration else 'ends before arrival'
    report.info(f'    {indices.size} set-points, t = {t[0]:.3f} .. {t[-1]:.3f} s of '
                f'{journey.planned.duration:.3f} s ({coverage}); max |error|: '
                + ', '.join(f'{f} {e:.3g} {_UNITS[f]}' for f, e in errors.items()))


def _segments(stream):
    """Split the stream into runs of one journey_id: a list of (journey_id, index array)."""
    if stream.journey_id.size == 0:
        return []
    cuts = np.flatnonzero(np.diff(stream.journey_id)) + 1
    return [(int(stream.journey_id[run[0]]), run)
            for run in np.split(np.arange(stream.journey_id.size), cuts)]


def _check_order(stream, segments, report):
    """Check that journey ids only grow (0, a re-home, may come between) and stamps do not fall.

    A journey's set-points must be one run: once the next journey (or a re-home) starts, the
    node never streams the old one again.
    """
    previous = 0
    for journey_id, run in segments:
        if journey_id == 0:
            continue
        if journey_id <= previous:
            report.fail(f'journey_id goes from {previous} to {journey_id} at '
                        f'{stream.where(run[0])}; journeys must follow each other in order')
        previous = max(previous, journey_id)
    back = np.flatnonzero(np.diff(stream.stamp_ns) < 0)
    if back.size:
        report.fail_each('header.stamp runs backwards', [stream.where(i + 1) for i in back])


def _check_chaining(stream, segments, journeys, tolerance, report):
    """Check that each journey starts where the car was at rest just before it.

    The node chains journeys (each starts at the previous one's end) and re-homes only at
    rest (journey_id 0 at the new position), so the last set-point before a journey's first
    one, when at rest, gives the journey's start_position.
    """
    for (before_id, before), (journey_id, _) in zip(segments, segments[1:]):
        journey = journeys.get(journey_id)
        last = before[-1]
        ended = before_id == 0 or (
            before_id in journeys and journeys[before_id].planned is not None
            and stream.tfs_ns[last] * 1e-9 >= journeys[before_id].planned.duration)
        if journey is None or not ended:
            continue
        where_car = stream.values['position'][last]
        if _bad(journey.start_position - where_car, tolerance):
            report.fail(f'journey {journey_id}: start_position {journey.start_position!r} m, '
                        f'but the car was at rest at {_num(where_car)} m just before it '
                        f'({stream.where(last)})')


def _check_timing(stream, max_gap, report):
    """Report rate and gaps of the set-point stream; fail on stamp gaps over ``max_gap`` s.

    A gap in the header stamps means set-points were not published or not recorded, so it
    fails. A gap in log times alone means they arrived late (a stalled or loaded recorder):
    it is reported, with the receive latency, but does not fail the check.
    """
    if stream.log_ns.size < 2:
        return
    for label, times in (('header stamps', stream.stamp_ns), ('log times', stream.log_ns)):
        steps = np.diff(times) * 1e-9
        span = (times[-1] - times[0]) * 1e-9
        rate = (times.size - 1) / span if span > 0 else float('inf')
        report.info(f'  stream by {label}: {rate:.2f} Hz mean, median step '
                    f'{np.median(steps) * 1e3:.3f} ms, largest gap {np.max(steps) * 1e3:.3f} ms')
        gaps = [f'{steps[i]:.3f} s before {stream.where(i + 1)}'
                for i in np.flatnonzero(steps > max_gap)]
        if gaps and label == 'header stamps':
            report.fail_each(f'gaps longer than {max_gap} s in the ~/reference stream by '
                             'header stamps (set-points missing)', gaps)
        elif gaps:
            report.info(f'  note: {len(gaps)} delivery stall(s) longer than {max_gap} s by log '
                        f'times (set-points arrived late, none missing), first {gaps[0]}')
    latency = (stream.log_ns - stream.stamp_ns) * 1e-6
    report.info(f'  receive latency (log time - header stamp): median {np.median(latency):.3f}'
                f' ms, max {np.max(latency):.3f} ms')


def _check_velocity_topic(stream, topic, tolerance, report):
    """Pair each ~/reference_velocity value with a ~/reference set-point published with it.

    Float64 has no header, so a value's set-point is found by log time: it must equal the
    velocity of one of the _PAIR_WINDOW set-points either side of it in log order (the two
    subscriptions interleave with some jitter, and DDS can deliver the first messages after a
    match in a burst). A value that matches none is a problem, unless its pair is missing
    from the recording: the window reaches an end of it, or the value lies in a gap of the
    set-points (a step over _PAIR_STEPS median steps) that holds two or more values, so that
    set-points were lost there. Such a value is counted as not paired. A gap alone excuses
    nothing: the node publishes both messages in one callback, so a stall delays both and a
    stalled stretch holds at most the one value published with the set-point before it.
    """
    values = np.array([m.data for m in topic.messages], dtype=np.float64)
    log_ns = np.array(topic.log_ns, dtype=np.int64)
    reference = stream.values['velocity']
    count = reference.size
    near = np.searchsorted(stream.log_ns, log_ns)
    low, high = near - _PAIR_WINDOW, near + _PAIR_WINDOW
    window = np.clip(near[:, None] + np.arange(-_PAIR_WINDOW, _PAIR_WINDOW + 1), 0, count - 1)
    paired = np.any(~_bad(reference[window] - values[:, None], tolerance), axis=1)
    steps = np.diff(stream.log_ns)
    gap_after = np.append(steps > _PAIR_STEPS * np.median(steps) if steps.size else [], False)
    slot = np.clip(near - 1, 0, count - 1)  # the set-point before each value (log time)
    in_gap = (near > 0) & gap_after[slot]
    values_in_slot = np.bincount(slot[in_gap], minlength=count)
    lost = in_gap & (values_in_slot[slot] >= 2)
    cut = (low < 0) | (high > count - 1) | lost
    problems = []
    for k in np.flatnonzero(~paired & ~cut):
        closest = min(int(near[k]), count - 1)
        if closest > 0 and log_ns[k] - stream.log_ns[closest - 1] < (
                stream.log_ns[closest] - log_ns[k]):
            closest -= 1
        problems.append(f'message #{k} on {topic.name} (log time {log_ns[k]} ns): found '
                        f'{_num(values[k])} m/s, but no set-point near it has that velocity '
                        f'(nearest: {stream.where(closest)} with {_num(reference[closest])} '
                        'm/s)')
    excused = int(np.sum(~paired & cut))
    report.info(f'  {topic.name}: {int(paired.sum())} of {values.size} values paired with a '
                'set-point of equal velocity' + (
                    f', {excused} not paired (next to an end of the recording or where '
                    'set-points are missing)'
                    if excused else ''))
    if problems:
        report.fail_each(f'{topic.name} values that match no ~/reference velocity', problems)


def _check_stream(stream, journeys, options, report):
    """Check the set-points of one node; return how many were checked against a journey."""
    segments = _segments(stream)
    _check_order(stream, segments, report)
    checked = 0
    for journey_id, run in segments:
        journey = journeys.get(journey_id)
        if journey_id == 0:
            _check_rest(stream, run, options.tolerance, report)
        elif journey is None:
            report.fail(f'journey {journey_id}: no ~/journey message in the bag, so its '
                        f'{run.size} set-point(s) cannot be checked; first '
                        f'{stream.where(run[0])}')
        elif journey.planned is not None:
            report.info(f'  journey {journey.id} set-points:')
            _check_journey_samples(stream, run, journey, options.tolerance, report)
            checked += run.size
    _check_chaining(stream, segments, journeys, options.tolerance, report)
    without = sorted(set(journeys) - {journey_id for journey_id, _ in segments})
    if without:
        report.info(f'  journeys with no set-point in the bag (message checked only): {without}')
    _check_timing(stream, options.max_gap, report)
    return checked


def _check_node(node, topics, options, report):
    """Run every check on the topics of one node; return (set-points checked, journeys)."""
    report.info(f'node {node}:')
    journeys = {}
    if 'journey' in topics:
        journeys = _journeys(topics['journey'], options.tolerance, report)
    if not journeys:
        report.info('  no ~/journey message')
    checked = 0
    if 'reference' in topics and topics['reference'].messages:
        stream = _Stream(topics['reference'])
        checked = _check_stream(stream, journeys, options, report)
        if 'reference_velocity' in topics:
            _check_velocity_topic(stream, topics['reference_velocity'], options.tolerance,
                                  report)
    else:
        report.info('  no ~/reference set-point')
    return checked, len(journeys)


def check_bag(path, options):
    """Check the bag at ``path``; return a :class:`Report` (it passes when it has no problem).

    :param options: an object with ``tolerance`` (absolute, SI units), ``max_gap`` (s),
        ``allow_no_journey`` (bool) and ``node`` (a node name or None for every node)
    """
    report = Report()
    try:
        groups = _open_and_read(path, report, options.node)
    except BagError as error:
        report.fail(str(error))
        return report
    if not groups:
        wanted = f'node {options.node}' if options.node else 'a lift_kinematics node'
        report.fail(f'no topic of {wanted} in the bag (looked for <node>/reference, '
                    '<node>/reference_velocity and <node>/journey of their types)')
        return report
    checked = journeys = 0
    for node, topics in sorted(groups.items()):
        node_checked, node_journeys = _check_node(node, topics, options, report)
        checked += node_checked
        journeys += node_journeys
    summary = (f'{checked} set-point(s) checked against {journeys} journey(s) at tolerance '
               f'{options.tolerance:g}')
    if not checked and not options.allow_no_journey:
        report.fail(f'nothing was checked against a journey ({summary}); pass '
                    '--allow-no-journey to accept a bag without one')
    if not report.problems:
        report.info(f'PASS: {summary}')
    return report


# --- command line ------------------------------------------------------------------------

def _positive(text):
    """Parse a finite float > 0 for argparse."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'expected a number, got {text!r}') from None
    if not np.isfinite(value) or value <= 0.0:
        raise argparse.ArgumentTypeError(f'must be finite and > 0, got {text!r}')
    return value


def _node_name(text):
    """Parse a fully qualified node name (``/ns/name``) for argparse."""
    name = '/' + text.strip('/')
    parts = name[1:].split('/')
    if not all(p and (p[0].isalpha() or p[0] == '_') and p.replace('_', '').isalnum()
               for p in parts):
        raise argparse.ArgumentTypeError(f'not a node name: {text!r} (e.g. /lift_kinematics)')
    return name


def _run_record(args, out):
    """Handle ``lift-kinematics record``: record until --duration or SIGINT/SIGTERM.

    The recorder reports on stdout itself (``out`` is the CLI's, unused here).
    """
    from lift_kinematics import recorder  # imports rclpy: only when recording
    return recorder.record(args.output, storage=args.storage, duration=args.duration,
                           node=args.node)


def _run_check(args, out):
    """Handle ``lift-kinematics check-bag``: write the report, return 0 only if it passes."""
    report = check_bag(args.bag, args)
    out.write(report.text() + '\n')
    return 1 if report.problems else 0


def add_subcommands(subparsers):
    """Add the ``record`` and ``check-bag`` subcommands to an argparse subparsers object.

    Each subcommand sets ``handler``: :func:`lift_kinematics.cli.main` calls
    ``args.handler(args, out)`` and exits with what it returns.
    """
    record = subparsers.add_parser(
        'record', help='record a lift_kinematics node\'s topics into a rosbag2 bag',
        description='Record NODE/reference, NODE/reference_velocity and NODE/journey into a '
                    'new rosbag2 bag directory OUTPUT until --duration elapses or SIGINT/'
                    'SIGTERM; the bag is closed cleanly either way (exit 0).')
    record.add_argument('output', metavar='OUTPUT', help='bag directory to create (must not '
                        'exist)')
    record.add_argument('--storage', choices=STORAGES, default=DEFAULT_STORAGE,
                        help=f'storage plugin (default {DEFAULT_STORAGE})')
    record.add_argument('--duration', type=_positive, metavar='S',
                        help='stop after S seconds (default: until SIGINT/SIGTERM)')
    record.add_argument('--node', type=_node_name, default=DEFAULT_NODE,
                        help=f'fully qualified name of the node (default {DEFAULT_NODE}; '
                             'e.g. /car_2/lift_kinematics for a node in namespace /car_2)')
    record.set_defaults(handler=_run_record)

    check = subparsers.add_parser(
        'check-bag', help='check a recorded bag against the closed-form kinematics',
        description='Check every journey and set-point in a rosbag2 bag (mcap or sqlite3, '
                    'directory or storage file) against the library. Exit 0 only if all is '
                    'within tolerance; 1 otherwise, with a report of what failed.')
    check.add_argument('bag', metavar='BAG', help='bag directory (or its .mcap/.db3 file)')
    check.add_argument('--tolerance', type=_positive, default=DEFAULT_TOLERANCE,
                       help='largest accepted absolute error of any quantity, SI units '
                            f'(default {DEFAULT_TOLERANCE:g})')
    check.add_argument('--max-gap', type=_positive, default=DEFAULT_MAX_GAP, metavar='S',
                       help='largest accepted time between consecutive set-points by header '
                            'stamp; longer steps in log time are reported, not failed '
                            f'(default {DEFAULT_MAX_GAP:g} s)')
    check.add_argument('--node', type=_node_name, default=None,
                       help='check only this node\'s topics (default: every node found)')
    check.add_argument('--allow-no-journey', action='store_true',
                       help='pass a bag in which no set-point belongs to a journey (e.g. an '
                            'idle node); the rest state is still checked')
    check.set_defaults(handler=_run_check)
