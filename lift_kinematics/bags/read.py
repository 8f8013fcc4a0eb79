"""Read a rosbag2 bag (mcap or sqlite3, directory or storage file) for check-bag.

Finds the topics of lift_kinematics nodes (``<node>/reference``, ``<node>/reference_velocity``,
``<node>/journey``, the standard outputs ``<node>/joint_states``, ``<node>/velocity_command``,
``<node>/joint_trajectory`` and ``<node>/car_state``, of their types) and, if asked, the
measured car's joint states, lists and ignores the others, and decodes our messages in
log-time order with the bag's embedded definitions (else the installed .msg files), checking
the bag's RIHS01 type hashes, and compares the bag's metadata with its storage. What it finds
goes into a :class:`Report`; a bag that cannot be read raises
:class:`~lift_kinematics.bags.typestore.BagError`. The helpers below are shared by check-bag's
modules (:mod:`lift_kinematics.bags.check`, :mod:`lift_kinematics.bags.check_outputs`,
:mod:`lift_kinematics.bags.check_measured`).
"""

import functools
import pathlib

import numpy as np
from lift_kinematics.bags.metadata import disagreements, Tally
from lift_kinematics.bags.typestore import (
    BagError, check_journey_type, CUT_KEY, installed_typestore, types_from_definition)
from lift_kinematics.ros.topics import CUSTOM_TYPES, JOINT_STATE_TYPE, JOURNEY_TYPE, TOPIC_TYPES
from rosbags.interfaces import MessageDefinitionFormat
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores

_STORAGE_SUFFIXES = {'.mcap': 'mcap', '.db3': 'sqlite3'}
_LISTED = 5  # offending messages listed per problem; the rest are counted


def time_ns(duration):
    """Return the whole nanoseconds of a builtin_interfaces Time or Duration."""
    return int(duration.sec) * 1_000_000_000 + int(duration.nanosec)


def num(value):
    """Return ``value`` (a Python or numpy float) as its shortest exact repr."""
    return repr(float(value))


def out_of_tolerance(error, tolerance):
    """Return True where ``error`` exceeds ``tolerance`` or is NaN (NaN never passes)."""
    return ~(np.abs(error) <= tolerance)


class Report:
    """Lines of a check-bag report and the problems found (each one names what failed)."""

    def __init__(self):
        """Start an empty report."""
        self.lines = []
        self.problems = []
        self.cut = None  # what cut the recording short, if its metadata says so
        self.accounts = {}  # topic -> [exact, bounded, unchecked, lost, why (4 phrases)]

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

    def account(self, topic, exact=0, bounded=0, unchecked=0, lost=None, why=('', '', '')):
        """Count what was checked of ``topic``'s messages, and what the bag lacks of it.

        :param exact: messages compared with one value each (the closed form, a set-point)
        :param bounded: messages held within bounds the bag allows (a range, one of some)
        :param unchecked: messages not checked
        :param lost: the node's messages the bag lacks, as far as it shows, or None where it
            cannot tell
        :param why: phrases saying what ``bounded``, ``unchecked`` and ``lost`` were
        """
        counts = self.accounts.setdefault(topic, [0, 0, 0, None, ('', '', '')])
        counts[0] += exact
        counts[1] += bounded
        counts[2] += unchecked
        counts[3] = lost if counts[3] is None else counts[3] + (lost or 0)
        counts[4] = tuple(new or old for new, old in zip(why, counts[4]))

    def account_lines(self):
        """Return the lines of the per-topic account (see :meth:`account`)."""
        lines = ['per topic: its messages checked exactly, within bounds, not checked; the '
                 'node\'s messages the bag lacks'] if self.accounts else []
        for topic, (exact, bounded, unchecked, lost, why) in sorted(self.accounts.items()):
            parts = [f'{exact} checked exactly']
            parts += [f'{bounded} within bounds ({why[0]})'] if bounded else []
            parts += [f'{unchecked} not checked ({why[1]})'] if unchecked else []
            lacks = (f'lost: {lost}' + (f' ({why[2]})' if why[2] and lost else '')
                     if lost is not None else f'lost: cannot be counted ({why[2]})')
            lines.append(f'  {topic}: {", ".join(parts)}; {lacks}')
        return lines

    def text(self):
        """Return the report as printable text, ending with a PASS or FAIL line."""
        lines = list(self.lines)
        if self.problems:
            lines.append(f'FAIL: {len(self.problems)} problem(s):')
            lines.extend(f'  - {problem}' for problem in self.problems)
        return '\n'.join(lines)


class Topic:
    """One of our topics in the bag: its connection and its decoded messages."""

    def __init__(self, connection):
        """Start with no message read from ``connection`` (a rosbags Connection)."""
        self.connection = connection
        self.name = connection.topic
        self.read = 0  # messages read from the bag, decodable or not
        self.log_ns = []
        self.messages = []


def _classify(connections, report, node_filter, measured_topic):
    """Split connections into ours (grouped by node name) and foreign ones, reporting both.

    :return: (ours, the Topic of ``measured_topic`` if the bag has it as a JointState, else
        None)
    """
    ours = {}
    measured = None
    for connection in sorted(connections, key=lambda c: c.topic):
        node, _, kind = connection.topic.rpartition('/')
        expected = TOPIC_TYPES.get(kind)
        count = f'{connection.msgcount} msgs'
        if connection.topic == measured_topic and connection.msgtype == JOINT_STATE_TYPE:
            report.info(f'  {connection.topic} [{connection.msgtype}] {count}: the measured car')
            measured = Topic(connection)
            continue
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
        topics[kind] = Topic(connection)
    return ours, measured


@functools.lru_cache(maxsize=8)
def _typestore(installed, embedded):
    """Return a typestore of ROS 2 Jazzy (and our installed .msg files) with ``embedded``.

    Kept for bags of the same definitions: a typestore compiles its decoders on first use.

    :param installed: whether to start from :func:`installed_typestore`
    :param embedded: ((msgtype, rosbags MessageDefinition), ...) of the bag
    :raises BagError: if a definition cannot be parsed
    """
    typestore = installed_typestore() if installed else get_typestore(Stores.ROS2_JAZZY)
    for msgtype, msgdef in embedded:
        try:
            typestore.register(types_from_definition(msgdef, msgtype))
        except Exception as error:  # noqa: B902 - rosbags' parser raises many kinds
            raise BagError(f'the bag\'s embedded definition of {msgtype} cannot be used: '
                           f'{error}') from None
    return typestore


def _bag_typestore(topics, report):
    """Return a typestore that decodes our topics: embedded definitions, else installed ones.

    :raises BagError: if a definition cannot be parsed or disagrees with the bag's type hash,
        or the bag's Journey type is the old one, with no start state
    """
    embedded = {}
    for topic in topics:
        msgdef = topic.connection.msgdef
        if msgdef.format != MessageDefinitionFormat.NONE and topic.connection.msgtype:
            embedded.setdefault(topic.connection.msgtype, msgdef)
    missing = {t.connection.msgtype for t in topics} - set(embedded)
    installed = bool(missing & set(CUSTOM_TYPES))
    if installed:
        report.info(f'  definitions: installed .msg files for {", ".join(sorted(missing))}')
    typestore = _typestore(installed, tuple(sorted(embedded.items())))
    if embedded:
        report.info(f'  definitions: embedded in the bag for {", ".join(sorted(embedded))}')
    for topic in topics:
        if topic.connection.msgtype == JOURNEY_TYPE:
            check_journey_type(typestore, topic.name)
        digest = topic.connection.digest
        if digest and digest.startswith('RIHS01_'):
            have = typestore.hash_rihs01(topic.connection.msgtype)
            if have != digest:
                raise BagError(f'{topic.name}: the bag says type hash {digest}, but the '
                               f'definition used to decode it hashes to {have} (recorded '
                               'with a different message definition)')
    return typestore


def _read_messages(reader, topics, typestore, report):
    """Decode every message of ``topics`` (Topics), in log-time order, into their lists.

    Every message of the bag is read, of other topics too, and counted: return the
    :class:`~lift_kinematics.bags.metadata.Tally`.
    """
    by_id = {t.connection.id: t for t in topics}
    undecodable = []
    tally = Tally()
    for connection, log_ns, raw in reader.messages(connections=reader.connections):
        tally.add(connection, log_ns)
        topic = by_id.get(connection.id)
        if topic is None:
            continue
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
    return tally


def _compare_metadata(reader, tally, report, allow_cut):
    """Fail (or, with ``allow_cut``, take as cut) a bag whose metadata and storage disagree."""
    problems = disagreements(reader, tally)
    if not problems:
        return
    if allow_cut:
        report.cut = report.cut or ('its metadata and storage disagree (--allow-cut: checked '
                                    'as a cut recording)')
        report.info('metadata and storage disagree: ' + '; '.join(problems))
        return
    report.fail("the bag's metadata and its storage disagree (a truncated or corrupt file, "
                'or metadata not of this storage; --allow-cut checks what the storage holds '
                'as a cut recording): ' + '; '.join(problems))


def read_bag(path, report, node_filter, measured_topic=None, allow_cut=False):
    """Read the bag at ``path``; return (our topics as {node name: {kind: Topic}}, measured).

    The metadata is compared with the storage (:mod:`lift_kinematics.bags.metadata`): a
    disagreement fails, or with ``allow_cut`` marks the recording as cut.

    :param node_filter: a fully qualified node name, or None for every node found
    :param measured_topic: the topic of the measured car's sensor_msgs/JointState (e.g. a
        simulator's /joint_states), or None; ``measured`` is its Topic, None if the bag has
        no such topic

    :raises BagError: for a file that is missing, truncated, corrupt or not a rosbag2 bag
    """
    path = pathlib.Path(path)
    if not path.exists():
        raise BagError(f'{path} does not exist')
    if path.is_dir() and not (path / 'metadata.yaml').is_file() and not any(
            f.suffix in _STORAGE_SUFFIXES for f in path.iterdir()):
        raise BagError(f'{path} holds no bag: no metadata.yaml and no storage file ('
                       + ' or '.join(sorted(_STORAGE_SUFFIXES)) + ')')
    if path.is_dir() and not (path / 'metadata.yaml').is_file():
        raise BagError(f'{path} has no metadata.yaml: the recording was cut (its recorder did '
                       'not close the bag); `lift-kinematics reindex BAG` rebuilds the '
                       'metadata from the storage file, then check-bag checks what it holds')
    try:
        with Reader(path) as reader:
            duration = reader.duration * 1e-9 if reader.message_count else 0.0
            files = sorted(path.iterdir()) if path.is_dir() else [path]
            storage = ', '.join(sorted({_STORAGE_SUFFIXES[f.suffix] for f in files
                                        if f.suffix in _STORAGE_SUFFIXES}))
            report.info(f'bag {path}: {storage}, {reader.message_count} messages, '
                        f'{duration:.3f} s, written by {reader.ros_distro or "unknown"}')
            report.cut = (getattr(reader.storage.metadata, 'custom', None) or {}).get(CUT_KEY)
            if report.cut:
                report.info(f'recording cut: {report.cut}')
            report.info('topics:')
            groups, measured = _classify(reader.connections, report, node_filter,
                                         measured_topic)
            if not groups:
                return groups, measured
            topics = [t for g in groups.values() for t in g.values()]
            topics += [measured] if measured is not None else []
            typestore = _bag_typestore(topics, report)
            tally = _read_messages(reader, topics, typestore, report)
            _compare_metadata(reader, tally, report, allow_cut)
            return groups, measured
    except BagError:
        raise
    except Exception as error:  # noqa: B902 - rosbags raises many kinds on corrupt files
        raise BagError(f'cannot read {path}: {type(error).__name__}: {error} (truncated or '
                       'corrupt file?)') from None
