"""The rclpy half of ``lift-kinematics record``: raw subscriptions into a rosbags writer.

Imported only by the record command (it imports rclpy), never by the pure CLI commands.
Each message is written as the serialized CDR bytes rclpy received (``raw=True``), with the
recorder's clock at the callback as log time, like ``ros2 bag record``. A topic's connection
is added to the bag on its first message, when its publishers' offered QoS (which
``ros2 bag play`` replays with) is known.

What was received is in the storage file at most :data:`FLUSH_PERIOD` later, so a recorder
killed outright (SIGKILL, a crash) loses at most that much: ``lift-kinematics reindex``
rebuilds the bag's metadata from the storage file (:mod:`lift_kinematics.bag_reindex`).
"""

import os
import signal
import sys
import time

from lift_kinematics.announcement import KIND_NAMES
from lift_kinematics.bag_types import BagError, installed_typestore, message_definition
from lift_kinematics.qos import RECORD_JOURNEY_QOS, RECORD_STREAM_QOS
from lift_kinematics.topics import JOURNEY_TYPE, REFERENCE_TYPE, TOPIC_TYPES, VELOCITY_TYPE
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import deserialize_message
from rclpy.signals import SignalHandlerOptions
from rosbags.interfaces import (
    Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime)
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
from rosbags.rosbag2.storage_mcap import McapWriter
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Writer

_SPIN_PERIOD = 0.1  # s: longest wait before a signal or the deadline is noticed
FLUSH_PERIOD = 1.0  # s: longest time a received message waits before it is in the file


def message_classes():
    """Return {type name: rclpy message class} of the recorded types.

    :raises BagError: if lift_kinematics_interfaces is not built into this environment
    """
    try:
        from lift_kinematics_interfaces.msg import Journey, LiftReference
    except ImportError as error:
        raise BagError(f'cannot import lift_kinematics_interfaces ({error}); build it first '
                       '(tools/setup.sh)') from None
    from std_msgs.msg import Float64
    return {REFERENCE_TYPE: LiftReference, JOURNEY_TYPE: Journey, VELOCITY_TYPE: Float64}


def _qos_time(duration):
    """Convert an rclpy Duration to a rosbags QosTime (rosbag2 keeps sec and nsec)."""
    sec, nsec = divmod(duration.nanoseconds, 1_000_000_000)
    return QosTime(sec, nsec)


def _bag_qos(profile):
    """Convert an rclpy QoSProfile (a publisher's offered QoS) to a rosbags Qos."""
    return Qos(
        history=QosHistory[profile.history.name],
        depth=profile.depth,
        reliability=QosReliability[profile.reliability.name],
        durability=QosDurability[profile.durability.name],
        deadline=_qos_time(profile.deadline),
        lifespan=_qos_time(profile.lifespan),
        liveliness=QosLiveliness[profile.liveliness.name],
        liveliness_lease_duration=_qos_time(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions)


class BagRecorder:
    """Subscribe to a node's topics on ``node`` and write what arrives into ``writer``."""

    def __init__(self, node, writer, target, typestore, classes):
        """Create one raw subscription per topic of the node named ``target`` (``/ns/name``).

        :param typestore: rosbags typestore with our types (:func:`installed_typestore`)
        :param classes: {type name: rclpy message class} (:func:`message_classes`)
        """
        self._node = node
        self.writer = writer
        self._clock = node.get_clock()
        self._typestore = typestore
        self.topics = {f'{target}/{kind}': msgtype for kind, msgtype in TOPIC_TYPES.items()}
        self._stream_topics = [t for t, msgtype in self.topics.items() if msgtype != JOURNEY_TYPE]
        self._journey_topic = f'{target}/journey'
        self._journey_class = classes[JOURNEY_TYPE]
        self.counts = dict.fromkeys(self.topics, 0)
        self._connections = {}
        self._subscriptions = [
            node.create_subscription(
                classes[msgtype], topic, lambda data, topic=topic: self._on_message(topic, data),
                RECORD_JOURNEY_QOS if msgtype == JOURNEY_TYPE else RECORD_STREAM_QOS, raw=True)
            for topic, msgtype in self.topics.items()]

    def ready(self):
        """Return True once every topic has a matched publisher and both streams deliver."""
        return (all(s.get_publisher_count() > 0 for s in self._subscriptions)
                and all(self.counts[topic] > 0 for topic in self._stream_topics))

    def _on_message(self, topic, data):
        """Write one received message (CDR bytes) at the receive time (ns)."""
        received_ns = self._clock.now().nanoseconds
        connection = self._connections.get(topic)
        if connection is None:
            connection = self._add_connection(topic)
            print(f'record: first message on {topic}', flush=True)
        self.writer.write(connection, received_ns, data)
        self.counts[topic] += 1
        if topic == self._journey_topic:  # rare: one per motion, worth a line
            journey = deserialize_message(data, self._journey_class)
            kind = KIND_NAMES.get(journey.kind, journey.kind)
            print(f'record: journey {journey.journey_id} ({kind}, to {journey.target_position!r} '
                  'm)', flush=True)

    def _add_connection(self, topic):
        """Add ``topic`` to the bag with its definition, type hash and offered QoS."""
        msgtype = self.topics[topic]
        msgdef, rihs01 = message_definition(self._typestore, msgtype)
        publishers = self._node.get_publishers_info_by_topic(topic)
        for info in publishers:
            advertised = str(info.topic_type_hash)
            if advertised.startswith('RIHS01_') and advertised != rihs01:
                print(f'record: warning: {topic} is published with type hash {advertised}, '
                      f'but the installed {msgtype} hashes to {rihs01}: the publisher uses a '
                      'different message definition', file=sys.stderr)
        connection = self.writer.add_connection(
            topic, msgtype, msgdef=msgdef, rihs01=rihs01,
            offered_qos_profiles=[_bag_qos(info.qos_profile) for info in publishers])
        self._connections[topic] = connection
        return connection

    def destroy(self):
        """Destroy the subscriptions (before the node)."""
        for subscription in self._subscriptions:
            self._node.destroy_subscription(subscription)
        self._subscriptions = []


class _StopFlag:
    """Set by SIGINT or SIGTERM; the spin loop checks it at least every _SPIN_PERIOD."""

    def __init__(self):
        self.signal = None
        for number in (signal.SIGINT, signal.SIGTERM):
            signal.signal(number, self._on_signal)

    def _on_signal(self, number, _frame):
        self.signal = signal.Signals(number).name


def record(output, storage='mcap', duration=None, node='/lift_kinematics'):
    """Record the topics of ``node`` into a new bag ``output`` until ``duration`` or a signal.

    Prints ``record: ready`` once every topic has a matched publisher and a message of each
    stream (reference, reference_velocity) is in, and a summary at the end. Returns 0 with a
    closed, valid bag; 1 if the bag cannot be created or written, or the interfaces are
    missing (the message says which).
    """
    stop = _StopFlag()
    try:
        typestore = installed_typestore()
        classes = message_classes()
        writer = Writer(output, version=Writer.VERSION_LATEST,
                        storage_plugin=StoragePlugin[storage.upper()])
        writer.open()
    except (BagError, WriterError, OSError) as error:
        print(f'record: cannot record into {output}: {error}', file=sys.stderr)
        return 1
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    ros_node = executor = recorder = None
    try:
        ros_node = rclpy.create_node(f'lift_kinematics_recorder_{os.getpid()}',
                                     context=context, start_parameter_services=False)
        recorder = BagRecorder(ros_node, writer, node, typestore, classes)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(ros_node)
        print(f'record: recording {", ".join(recorder.topics)} into {output} ({storage}); '
              + (f'stopping after {duration:g} s' if duration else 'Ctrl-C to stop'),
              flush=True)
        elapsed = _spin(executor, recorder, duration, stop)
    except OSError as error:
        print(f'record: writing {output} failed: {error}', file=sys.stderr)
        writer.abort()
        return 1
    finally:
        if executor is not None:
            executor.shutdown()
        if recorder is not None:
            recorder.destroy()
        if ros_node is not None:
            ros_node.destroy_node()
        rclpy.try_shutdown(context=context)
    writer.close()
    total = sum(recorder.counts.values())
    counts = ', '.join(f'{topic} {count}' for topic, count in recorder.counts.items())
    why = f' on {stop.signal}' if stop.signal else ''
    print(f'record: stopped{why} after {elapsed:.2f} s: {total} messages ({counts}) in '
          f'{output}', flush=True)
    for topic, count in recorder.counts.items():
        if not count:
            print(f'record: warning: no message on {topic} (is the node running, named '
                  f'{node}, in this ROS_DOMAIN_ID?)', file=sys.stderr)
    return 0


def flush(writer):
    """Put everything ``writer`` (an open rosbags Writer) has been given into its file.

    rosbags' writers hold it back until they close: sqlite3 in one open transaction, mcap in
    a chunk of up to 1 MiB in memory. This commits the transaction, or writes the pending
    chunk (with its message indexes) and flushes the file. What is in the file then survives
    a kill of this process. It uses the storage objects of rosbags 0.11 (the version in
    constraints.txt); test_bag's SIGKILL test fails if they change.
    """
    storage = writer.storage
    if isinstance(storage, Sqlite3Writer):
        storage.conn.commit()
    elif isinstance(storage, McapWriter):
        if storage.chunk.msgs:
            storage.close_chunk()
        storage.bio.flush()
    else:
        raise TypeError(f'cannot flush a {type(storage).__name__}')


def _spin(executor, recorder, duration, stop):
    """Spin until ``duration`` s have passed or ``stop`` is set; return the seconds spun.

    Flushes the bag every :data:`FLUSH_PERIOD` s.
    """
    started = time.monotonic()
    deadline = started + duration if duration else None
    flushed = started
    ready = False
    while stop.signal is None:
        now = time.monotonic()
        if deadline is not None and now >= deadline:
            break
        if now - flushed >= FLUSH_PERIOD:
            flush(recorder.writer)
            flushed = now
        if not ready and recorder.ready():
            ready = True
            print('record: ready (every topic has a publisher; both streams arriving)',
                  flush=True)
        wait = _SPIN_PERIOD if deadline is None else min(_SPIN_PERIOD, deadline - now)
        executor.spin_once(timeout_sec=wait)
    return time.monotonic() - started
