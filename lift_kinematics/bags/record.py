"""The rclpy half of ``lift-kinematics record``: raw subscriptions into a rosbags writer.

Imported only by the record command (it imports rclpy), never by the pure CLI commands.
Each message is written as the serialized CDR bytes rclpy received (``raw=True``), with the
recorder's clock at the callback as log time, like ``ros2 bag record``. A topic's connection
is added to the bag on its first message, when its publishers' offered QoS (which
``ros2 bag play`` replays with) is known.

What was received is in the storage file at most :data:`FLUSH_PERIOD` later, so a recorder
killed outright (SIGKILL, a crash) loses at most that much: ``lift-kinematics reindex``
rebuilds the bag's metadata from the storage file (:mod:`lift_kinematics.bags.reindex`).
"""

import os
import shutil
import signal
import sys
import time

from lift_kinematics.car.announcement import KIND_NAMES
from lift_kinematics.bags.typestore import BagError, installed_typestore, message_definition
from lift_kinematics.ros.qos import (
    RECORD_CAR_STATE_QOS, RECORD_JOURNEY_QOS, RECORD_SENSOR_QOS, RECORD_STREAM_QOS,
    RECORD_TRAJECTORY_QOS)
from lift_kinematics.ros.topics import (
    CAR_STATE_TYPE, COMMAND_TYPE, IMU_TYPE, JOINT_STATE_TYPE, JOURNEY_TYPE, OUTPUT_TOPICS,
    REFERENCE_TYPE, TOPIC_TYPES, TRAJECTORY_TYPE, VELOCITY_TYPE)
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
DRAIN_PERIOD = 1.0  # s: longest time spent, once stopped, on messages still waiting


def message_classes():
    """Return {type name: rclpy message class} of the recorded types.

    :raises BagError: if lift_kinematics_interfaces is not built into this environment
    """
    try:
        from lift_kinematics_interfaces.msg import CarState, Journey, LiftReference
    except ImportError as error:
        raise BagError(f'cannot import lift_kinematics_interfaces ({error}); build it first '
                       '(tools/setup.sh)') from None
    from sensor_msgs.msg import Imu, JointState
    from std_msgs.msg import Float64, Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory
    return {REFERENCE_TYPE: LiftReference, JOURNEY_TYPE: Journey, VELOCITY_TYPE: Float64,
            JOINT_STATE_TYPE: JointState, COMMAND_TYPE: Float64MultiArray,
            TRAJECTORY_TYPE: JointTrajectory, CAR_STATE_TYPE: CarState, IMU_TYPE: Imu}


# The recorder's subscription QoS by topic kind, matching the node's publishers.
_RECORD_QOS = {'journey': RECORD_JOURNEY_QOS, 'joint_trajectory': RECORD_TRAJECTORY_QOS,
               'car_state': RECORD_CAR_STATE_QOS}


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

    def __init__(self, node, writer, target, typestore, classes, joint_states=None,
                 imu=None):
        """Create one raw subscription per topic of the node named ``target`` (``/ns/name``).

        :param typestore: rosbags typestore with our types (:func:`installed_typestore`)
        :param classes: {type name: rclpy message class} (:func:`message_classes`)
        :param joint_states: the measured car's JointState topic to record too, or None
        :param imu: an accelerometer's sensor_msgs/Imu topic to record too, or None
        """
        self._node = node
        self.writer = writer
        self._clock = node.get_clock()
        self._typestore = typestore
        self.topics = {f'{target}/{kind}': msgtype for kind, msgtype in TOPIC_TYPES.items()}
        qos = {f'{target}/{kind}': profile for kind, profile in _RECORD_QOS.items()}
        self.joint_states = joint_states
        if joint_states is not None:
            self.topics[joint_states] = JOINT_STATE_TYPE
            qos[joint_states] = RECORD_SENSOR_QOS
        if imu is not None:
            self.topics[imu] = IMU_TYPE
            qos[imu] = RECORD_SENSOR_QOS
        self.outputs = [f'{target}/{kind}' for kind in OUTPUT_TOPICS]
        self._target = target.rsplit('/', 1)  # (namespace, name)
        self._stream_topics = [f'{target}/reference', f'{target}/reference_velocity']
        self._journey_topic = f'{target}/journey'
        self._journey_class = classes[JOURNEY_TYPE]
        self.counts = dict.fromkeys(self.topics, 0)
        self._connections = {}
        self._subscriptions = {
            topic: node.create_subscription(
                classes[msgtype], topic, lambda data, topic=topic: self._on_message(topic, data),
                qos.get(topic, RECORD_STREAM_QOS), raw=True)
            for topic, msgtype in self.topics.items()}

    def ready(self):
        """Return True once what the node publishes is being recorded.

        Both streams (reference, reference_velocity) have delivered a message, so the node's
        writers have matched the recorder's readers (a reader can match a writer before the
        writer matches it); ~/journey and ~/car_state have a matched publisher; and so has
        each standard output that the node itself publishes, by the graph. An older node has
        no output publishers, and a switched-off output keeps its publisher but sends
        nothing, so output messages are not waited for; a motion's ~/joint_trajectory
        (transient local) comes on the match. Publishers of other nodes on these names are
        never waited for. The measured car's joint states, if recorded, have a matched
        publisher (reliable, as the stream: a best-effort publisher is not matched).
        """
        if not all(self.counts[topic] for topic in self._stream_topics):
            return False
        for topic, subscription in self._subscriptions.items():
            if subscription.get_publisher_count() == 0 and (
                    topic not in self.outputs or self._published_by_node(topic)):
                return False
        return True

    def _published_by_node(self, topic):
        """Return True if the graph shows a publisher of the recorded node on ``topic``."""
        namespace, name = self._target
        return any(info.node_name == name and info.node_namespace == (namespace or '/')
                   for info in self._node.get_publishers_info_by_topic(topic))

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
        for subscription in self._subscriptions.values():
            self._node.destroy_subscription(subscription)
        self._subscriptions = {}


class _StopFlag:
    """Set by SIGINT or SIGTERM; the spin loop checks it at least every _SPIN_PERIOD."""

    def __init__(self):
        self.signal = None
        for number in (signal.SIGINT, signal.SIGTERM):
            signal.signal(number, self._on_signal)

    def _on_signal(self, number, _frame):
        self.signal = signal.Signals(number).name


def record(output, storage='mcap', duration=None, node='/lift_kinematics',
           joint_states=None, imu=None):
    """Record the topics of ``node`` into a new bag ``output`` until ``duration`` or a signal.

    With ``joint_states`` (a topic name), the measured car's sensor_msgs/JointState there too;
    with ``imu``, an accelerometer's sensor_msgs/Imu (reliable, as the stream).

    Prints ``record: ready`` once the node's topics are being recorded
    (:meth:`BagRecorder.ready`), and a summary at the end. Returns 0 with a
    closed, valid bag; 1 if the bag cannot be created or written, or the interfaces are
    missing (the message says which), or if no message of the node came while it recorded
    (no such node: then no bag is left behind).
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
        recorder = BagRecorder(ros_node, writer, node, typestore, classes, joint_states, imu)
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
    if not any(recorder.counts[topic] for topic in recorder.topics
               if topic.startswith(f'{node}/')):
        shutil.rmtree(output, ignore_errors=True)
        print(f'record: error: no message of node {node} in {elapsed:.2f} s (is it running, '
              f'named {node}, in ROS_DOMAIN_ID {os.environ.get("ROS_DOMAIN_ID", "0")}?): '
              f'no bag written', file=sys.stderr)
        return 1
    total = sum(recorder.counts.values())
    counts = ', '.join(f'{topic} {count}' for topic, count in recorder.counts.items())
    why = f' on {stop.signal}' if stop.signal else ''
    print(f'record: stopped{why} after {elapsed:.2f} s: {total} messages ({counts}) in '
          f'{output}', flush=True)
    for topic, count in recorder.counts.items():
        if not count and topic == recorder.joint_states:
            print(f'record: warning: no message on {topic} (the measured car: is its '
                  'simulator or joint_state_broadcaster running, publishing reliably?)',
                  file=sys.stderr)
        elif not count and topic in recorder.outputs:
            print(f'record: note: no message on {topic} (an output the node has switched '
                  'off, or does not have)', flush=True)
        elif not count:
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

    Flushes the bag every :data:`FLUSH_PERIOD` s. At the end, takes the messages that arrived
    before it and still wait (at most :data:`DRAIN_PERIOD` s of them).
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
            print('record: ready (both streams arriving; the node\'s other publishers matched)',
                  flush=True)
        wait = _SPIN_PERIOD if deadline is None else min(_SPIN_PERIOD, deadline - now)
        executor.spin_once(timeout_sec=wait)
    elapsed = time.monotonic() - started
    # A loaded recorder lags the stream: write what already waits in the subscriptions'
    # queues, until none is waiting or DRAIN_PERIOD has passed.
    drain_end = time.monotonic() + DRAIN_PERIOD
    while time.monotonic() < drain_end:
        taken = sum(recorder.counts.values())
        executor.spin_once(timeout_sec=0.0)
        if sum(recorder.counts.values()) == taken:
            break
    return elapsed
