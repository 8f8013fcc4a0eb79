"""Tests of the node's stream (ros.stream), in process: its timer and its thread."""

import threading
import time
from types import SimpleNamespace

from lift_kinematics.car.rules import Reference
from lift_kinematics.ros.stream import create_stream_node, stream_executor, StreamMessages
from lift_kinematics.ros.stream import StreamThread
import pytest
from support.constants import NS

WAIT_S = 10.0  # longest wait for the stream thread (s)


@pytest.fixture
def node(rclpy_context):
    """Yield a node with the stream node ``_test_stream_owner_stream`` as ``stream_node``."""
    import rclpy
    owner = rclpy.create_node('test_stream_owner', context=rclpy_context,
                              start_parameter_services=False)
    owner.stream_node = create_stream_node(owner)
    yield owner
    owner.stream_node.destroy_node()
    owner.destroy_node()


def test_stream_node_is_hidden_beside_its_node(node):
    assert (node.stream_node.get_name(), node.stream_node.get_namespace()) == \
        ('_test_stream_owner_stream', '/')


@pytest.mark.parametrize('clock_topic', ['/clock', '/sim_7/clock'])
def test_clock_is_read_on_the_stream_node_and_drives_the_nodes_clock(
        rclpy_context, clock_topic):
    """Under sim time /clock (as remapped) is read once, on the stream node; the clock runs."""
    import rclpy
    from rclpy.parameter import Parameter
    from rosgraph_msgs.msg import Clock

    def _clock_readers(node):
        return [sub for sub in node.subscriptions if sub.topic_name in ('/clock', clock_topic)]

    owner = rclpy.create_node('test_stream_sim_owner', context=rclpy_context,
                              cli_args=['--ros-args', '-r', f'/clock:={clock_topic}'],
                              start_parameter_services=False,
                              parameter_overrides=[Parameter('use_sim_time', value=True)])
    owner.stream_node = create_stream_node(owner)
    clock = owner.get_clock()
    publisher = owner.create_publisher(Clock, clock_topic, 10)
    stream = StreamThread(owner)
    try:
        readers = _clock_readers(owner.stream_node)
        assert [r.topic_name for r in readers] == [clock_topic] and not _clock_readers(owner)
        assert clock.ros_time_is_active and clock.now().nanoseconds == 0
        for t_ns in (5 * NS + 3, 7 * NS):
            message = Clock()
            message.clock.sec, message.clock.nanosec = divmod(t_ns, NS)
            assert wait_for(lambda: publisher.publish(message) or
                            clock.now().nanoseconds == t_ns), clock.now()
        owner.set_parameters([Parameter('use_sim_time', value=False)])  # passed on
        assert not clock.ros_time_is_active and not _clock_readers(owner.stream_node)
        assert owner.stream_node.get_parameter('use_sim_time').value is False
        owner.set_parameters([Parameter('use_sim_time', value=True)])
        assert clock.ros_time_is_active and clock.now().nanoseconds == 7 * NS
        assert len(_clock_readers(owner.stream_node)) == 1 and not _clock_readers(owner)
    finally:
        stream.stop()
        owner.stream_node.destroy_node()
        owner.destroy_node()


def test_stream_executor_is_single_threaded_under_sim_time_only():
    from rclpy.clock import Clock, ClockType, ROSClock
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.experimental.events_executor import EventsExecutor
    clock = ROSClock()
    assert stream_executor(clock) is EventsExecutor
    clock._set_ros_time_is_active(True)  # use_sim_time: /clock drives it
    assert stream_executor(clock) is SingleThreadedExecutor
    assert stream_executor(Clock(clock_type=ClockType.STEADY_TIME)) is EventsExecutor


def wait_for(condition):
    """Return whether ``condition()`` became true within WAIT_S."""
    deadline = time.monotonic() + WAIT_S
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.01)
    return True


def test_stream_thread_ticks_until_stopped(node):
    """Ticks only in the stream's thread, and none after stop() returned.

    Each tick notes whether stop() had returned. Once the thread has ended, every tick it
    will ever make is noted (the timer has no other executor), so none noted after stop()
    returned is none at all.
    """
    ticks, returned = [], threading.Event()
    node.stream_node.create_timer(0.01, lambda: ticks.append(
        (threading.current_thread().name, returned.is_set())))
    stream = StreamThread(node)
    try:
        assert wait_for(lambda: len(ticks) >= 5), ticks
    finally:
        stream.stop()
        returned.set()
        running = stream.running
    assert wait_for(lambda: not stream.running)
    assert ticks == [('lift_kinematics_stream', False)] * len(ticks)
    assert not running and not stream.failed  # stop() joined the thread


def test_stream_thread_ends_failed_when_a_tick_raises(node):
    calls = []

    def tick():
        calls.append(None)
        raise RuntimeError('a broken tick')

    node.stream_node.create_timer(0.01, tick)
    logged = []
    logger = SimpleNamespace(fatal=logged.append)
    stream = StreamThread(SimpleNamespace(context=node.context, stream_node=node.stream_node,
                                          get_clock=node.get_clock, get_logger=lambda: logger))
    try:
        assert wait_for(lambda: not stream.running)
        assert stream.failed and len(calls) == 1
        assert logged and logged[0].startswith('the stream failed:') and \
            'RuntimeError: a broken tick' in logged[0], logged
    finally:
        stream.stop()


@pytest.mark.parametrize('time_ns', [0, 1, NS - 1, NS, NS + 1, 3 * NS + 7, 2 ** 40 + 3])
def test_stream_messages_are_the_reference_at_the_tick(time_ns):
    """Filled in place, the messages equal ones built anew with rclpy's Duration and Time."""
    from lift_kinematics_interfaces.msg import LiftReference
    from rclpy.duration import Duration
    from rclpy.time import Time
    from std_msgs.msg import Float64
    messages = StreamMessages()
    now_ns = 1_797_000_000 * NS + time_ns
    messages.fill(Reference(9, 123, 1.0, 2.0, 3.0, 4.0, 5.0), 5, 'old_frame')  # overwritten
    r = Reference(motion_id=7, time_ns=time_ns, jerk=-2.0, acceleration=0.25, velocity=-1.5,
                  position=12.75, distance=-3.5)
    reference = messages.fill(r, now_ns, 'lift_shaft')
    expected = LiftReference(
        journey_id=7, time_from_start=Duration(nanoseconds=time_ns).to_msg(), jerk=-2.0,
        acceleration=0.25, velocity=-1.5, distance=-3.5, position=12.75)
    expected.header.stamp = Time(nanoseconds=now_ns).to_msg()
    expected.header.frame_id = 'lift_shaft'
    assert reference is messages.reference and reference == expected
    assert messages.velocity == Float64(data=-1.5)
