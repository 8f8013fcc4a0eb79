"""The node's stream: its timer on a hidden node of its own, spun in a thread of its own.

The timer of ``~/reference`` (and the other per-tick outputs) lives on a hidden node
(``_<name>_stream``: no parameter services, no rosout, no remaps but the node's of /clock) on
the node's clock, so sim time drives it, and that node holds the clock's /clock subscription
(:func:`create_stream_node`);
:class:`StreamThread` spins it alone in rclpy's ``EventsExecutor`` (a
``SingleThreadedExecutor`` under sim time). The
node's own executor then wakes for requests only instead of building its wait set of every
service at each tick, and a large response (e.g. 100,000 samples) does not hold up the
stream.

Why the ``EventsExecutor`` (``rclpy.experimental``, C++): the timer's dispatch costs less
than half of what it costs under a ``SingleThreadedExecutor`` (measured: a timer publishing
six Float64 at 100 Hz, 4.3 against 10.4 % of a core; see ``bench/bench_idle.py``). Its
``spin()`` busy-waits, so the thread calls ``spin_once`` with a timeout. Under sim time the
stream keeps the ``SingleThreadedExecutor`` (:func:`stream_executor`): there the
EventsExecutor queues a check of the timer at every ``/clock`` message, and each check that
runs before the timer's dispatch queues one more dispatch, each moving the timer's next call
on by a period, so ticks are lost (seen: test_sim_loop's clock in 1 ms steps got no tick at
the next 10 ms). The choice is made when the stream starts: ``use_sim_time`` switched on
later keeps the EventsExecutor.

:class:`StreamMessages` keeps a tick's ``~/reference`` and ``~/reference_velocity`` messages
and fills them in place, a quarter less Python per tick than building them anew.
"""

import threading
import traceback

from lift_kinematics_interfaces.msg import LiftReference
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.parameter import Parameter
from rclpy.time_source import CLOCK_TOPIC, USE_SIM_TIME_NAME
from std_msgs.msg import Float64

# Longest wait of the stream thread's spin (s): how late it sees a stop.
SPIN_TIMEOUT_S = 0.1
NS_PER_S = 1_000_000_000


def stream_node_name(name):
    """Return the name of the stream node of the node named ``name``: ``_<name>_stream``."""
    return f'_{name}_stream'


def create_stream_node(node):
    """Return the hidden node of ``node``'s stream (``_<name>_stream``, same namespace).

    ``node``'s clock is driven from then on by the stream node's time source: under sim time
    /clock is subscribed on the stream node, so each /clock message reaches the timer in the
    stream's thread, not through ``node``'s MultiThreadedExecutor (bench/bench_sim_clock.py,
    the node in lockstep with one /clock a tick: 669 against 60 ticks per wall second, 1.15
    against 16.6 ms of the node's CPU a tick). ``node``'s own time source keeps its
    ``use_sim_time`` parameter (its clock's flag) but no subscription; a change of the
    parameter is passed on.
    The stream node takes one remap, ``node``'s of /clock (if any).
    """
    sim_time = Parameter(USE_SIM_TIME_NAME, value=node.get_parameter(USE_SIM_TIME_NAME).value)
    clock_topic = node.resolve_topic_name(CLOCK_TOPIC)
    remap = [] if clock_topic == CLOCK_TOPIC else [
        '--ros-args', '-r', f'{CLOCK_TOPIC}:={clock_topic}']
    stream_node = rclpy.create_node(
        stream_node_name(node.get_name()), namespace=node.get_namespace(), context=node.context,
        cli_args=remap, use_global_arguments=False, start_parameter_services=False,
        enable_rosout=False, parameter_overrides=[sim_time])
    # rclpy (7.1, Jazzy) has no public call for this: Node._time_source is each node's.
    node._time_source.detach_node()
    stream_node._time_source.attach_clock(node.get_clock())

    def pass_on(parameters):
        changed = [p for p in parameters if p.name == USE_SIM_TIME_NAME]
        if changed:
            stream_node.set_parameters(changed)

    node.add_post_set_parameters_callback(pass_on)
    return stream_node


def stream_executor(clock):
    """Return the executor class for a stream timer on ``clock`` (see the module docstring).

    :param clock: the node's clock (rclpy Clock; a ROSClock under sim time)
    """
    if getattr(clock, 'ros_time_is_active', False):
        return SingleThreadedExecutor
    return EventsExecutor


class StreamMessages:
    """A tick's LiftReference (``reference``) and Float64 (``velocity``), filled in place.

    A message's constructor and setters check every field, and rclpy's Duration and Time
    objects on the way cost about as much again: in process, with no subscriber, a tick that
    built them took 36 us, one that fills these 28 us (best of 40 x 200 ticks). A publish
    serialises the message at once, so filling it again at the next tick changes nothing sent.
    """

    def __init__(self):
        """Create the two messages (zero)."""
        self.reference = LiftReference()
        self.velocity = Float64()

    def fill(self, r, now_ns, frame_id):
        """Fill both from ``r`` (a :class:`lift_kinematics.car.rules.Reference`) at ``now_ns``.

        :param now_ns: the tick's node clock time (ns), the header stamp
        :param frame_id: the header's frame_id
        :return: the LiftReference (``velocity`` holds its velocity)
        """
        reference = self.reference
        reference.journey_id = r.motion_id
        elapsed = reference.time_from_start
        elapsed.sec, elapsed.nanosec = divmod(r.time_ns, NS_PER_S)
        reference.jerk, reference.acceleration = r.jerk, r.acceleration
        reference.velocity, reference.distance, reference.position = (
            r.velocity, r.distance, r.position)
        header = reference.header
        header.stamp.sec, header.stamp.nanosec = divmod(now_ns, NS_PER_S)
        header.frame_id = frame_id
        self.velocity.data = r.velocity
        return reference


class StreamThread:
    """A thread spinning the node's stream node (its timer) in an executor of its own.

    The executor is :func:`stream_executor`'s for the node's clock as the thread starts.

    A callback that raises ends the thread: the exception is logged (FATAL) and
    :attr:`failed` becomes True, so the node's main loop can end with an error.
    """

    def __init__(self, node):
        """Start spinning ``node.stream_node``."""
        self._executor = stream_executor(node.get_clock())(context=node.context)
        self._executor.add_node(node.stream_node)
        self._logger = node.get_logger()
        self._stopping = threading.Event()
        self.failed = False
        self._thread = threading.Thread(target=self._spin, name='lift_kinematics_stream',
                                        daemon=True)
        self._thread.start()

    @property
    def running(self):
        """Whether the thread still spins."""
        return self._thread.is_alive()

    def _spin(self):
        """Spin until :meth:`stop` or rclpy shuts down."""
        try:
            while not self._stopping.is_set():
                self._executor.spin_once(timeout_sec=SPIN_TIMEOUT_S)
        except ExternalShutdownException:
            pass
        except Exception:  # noqa: B902 - any error of a callback ends the node, said once
            self.failed = True
            self._logger.fatal(f'the stream failed:\n{traceback.format_exc()}')

    def stop(self):
        """Stop spinning (a tick under way finishes first) and shut the executor down."""
        self._stopping.set()
        self._thread.join()
        self._executor.shutdown()
