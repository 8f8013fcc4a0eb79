"""ROS 2 node ``lift_kinematics_node``: plans lift journeys on request and streams them.

Thin glue around the :mod:`lift_kinematics` library; the node does no kinematics of its own,
only clock arithmetic. Every name is private (``~/``), so remapping, renaming
(``-r __node:=car_2``) and namespaces (``-r __ns:=/bank_a``) let several lifts run side by side.

Interface
    ``~/plan_journey`` (lift_kinematics_interfaces/srv/PlanJourney)
        Plans a journey. The limit parameters are the car's ratings: a request may ask for
        less, never more (0 means the rating; above it is refused, naming the rating; see
        :mod:`lift_kinematics.ratings`); a period of 0 means the ``sample_period``
        parameter. A bad request gets ``success: false`` and a message naming the field and
        the value. With ``start: true`` the journey also begins streaming, unless one still
        streams (refused with the remaining time and the end time). ``journey_id`` counts
        started journeys (1, 2, ...); a plan-only answer has ``journey_id`` 0.
    ``~/journey`` (lift_kinematics_interfaces/msg/Journey)
        One message per started journey (reliable, transient local, depth 10).
    ``~/reference`` (LiftReference) and ``~/reference_velocity`` (std_msgs/Float64)
        Published at ``publish_rate`` from the node clock (so ``use_sim_time`` with ``/clock``
        drives it). Each message is the closed form at t = (now - journey start), with
        ``time_from_start`` exactly that t in whole ns and ``header.stamp`` = now:

        - while the node clock does not run (time 0: sim time and no ``/clock`` yet):
          nothing, and a start is refused (the node waits for its clock), so the stream never
          jumps from time 0 to the simulator's time;

        - before any journey: ``journey_id`` 0, ``time_from_start`` 0, at rest at
          ``start_position``;
        - during a journey: J, A, V, D of the journey at t, position = start + D;
        - after the journey ended: still that journey's id and t since its start, which the
          closed form turns into rest at start + d, so every message can be checked the same
          way; this lasts until the next journey starts or the car is re-homed.
    ``~/joint_trajectory``, ``~/joint_states``, ``~/velocity_command``, ``~/markers``
        Standard messages for ros2_control, simulators and RViz, each switched by a
        ``publish_*`` parameter: see :mod:`lift_kinematics.ros_outputs`.

        If the node clock goes backwards (a simulator reset), the node logs a warning and
        re-homes the car at rest at its reference position at the latest time it saw
        (``journey_id`` 0; a journey in progress is dropped), so ``time_from_start`` is never
        negative and a new start is accepted at once.

Parameters (defaults in config/lift_kinematics.yaml; see :data:`PARAMETERS`)
    ``max_velocity``, ``max_acceleration`` and ``max_jerk`` are the car's rated limits (set
    them when commissioning). A whole number is accepted for every float parameter, at
    start-up (``-p max_velocity:=3``, a YAML ``3``) and on a set, and stored as a double.
    Ratings, ``sample_period`` and ``max_samples`` are read when a journey is planned, so a
    change applies to the next journey; the streaming journey is immutable. ``publish_rate``
    changes the timer period at once (values come from the clock, not from counting ticks).
    ``start_position`` and ``frame_id`` are refused while a journey streams; at rest a new
    ``start_position`` re-homes the car there (the stream goes back to ``journey_id`` 0) and
    a new ``frame_id`` applies from the next message. Journeys chain: each starts where the
    previous one ended, so ``start_position`` is the car's position only until it moves.

Executor
    A :class:`MultiThreadedExecutor` with the timer in its own callback group, so a large
    response (e.g. 100,000 samples) does not hold up the stream (measured: see the tests).
"""

import array
from dataclasses import dataclass
import math
import signal
import sys
import threading
import traceback
from typing import NamedTuple, Optional

from lift_kinematics import defaults, Journey, LiftLimits, plan_journey
from lift_kinematics.node_entry import release_stop_signals, STOP_SIGNALS
from lift_kinematics.ratings import LIMIT_NAMES, resolve_limits
from lift_kinematics.ros_outputs import StandardOutputs
from lift_kinematics.trajectory import trajectory_knots
from lift_kinematics.qos import JOURNEY_QOS, REFERENCE_QOS, SERVICE_QOS
from lift_kinematics_interfaces.msg import Journey as JourneyMsg
from lift_kinematics_interfaces.msg import LiftReference
from lift_kinematics_interfaces.srv import PlanJourney
import numpy as np
from rcl_interfaces.msg import FloatingPointRange, IntegerRange
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
import rclpy
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import Float64

NODE_NAME = 'lift_kinematics'
# Longest wait of the spin loop (s): how late a SIGINT or SIGTERM may be acted on.
_SIGNAL_POLL_S = 0.1


class _Spec(NamedTuple):
    """A node parameter: default (same as the config YAML), description, allowed range."""

    default: object
    description: str
    low: Optional[float] = None
    high: Optional[float] = None

    def descriptor(self):
        """Return a new ParameterDescriptor (rclpy checks its type and range on every set)."""
        descriptor = ParameterDescriptor(description=self.description)
        if isinstance(self.default, int) and not isinstance(self.default, bool):
            descriptor.integer_range = [IntegerRange(
                from_value=self.low, to_value=self.high, step=1)]
        elif self.low is not None:
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=self.low, to_value=self.high, step=0.0)]
        return descriptor


# The node's parameters, declared from this one table; the limits and period default to the
# library's (lift_kinematics.defaults). config/lift_kinematics.yaml repeats every default (a
# test keeps the two equal); users change the YAML.
PARAMETERS = {
    'max_velocity': _Spec(defaults.MAX_VELOCITY,
                          'v: rated speed (m/s, > 0); no request may exceed it', 0.0, 100.0),
    'max_acceleration': _Spec(defaults.MAX_ACCELERATION,
                              'a: rated acceleration (m/s^2, > 0); no request may exceed it',
                              0.0, 100.0),
    'max_jerk': _Spec(defaults.MAX_JERK, 'j: rated jerk (m/s^3, > 0); no request may exceed it',
                      0.0, 1000.0),
    'publish_rate': _Spec(100.0, 'rate of ~/reference and ~/reference_velocity (Hz)',
                          1.0, 1000.0),
    'sample_period': _Spec(defaults.SAMPLE_PERIOD,
                           'default period of the samples ~/plan_journey returns (s, > 0)',
                           0.0, 10.0),
    'max_samples': _Spec(100000, 'most samples one ~/plan_journey response may hold', 1,
                         1000000),
    'start_position': _Spec(0.0, 'absolute car position before the first journey (m); '
                            'setting it at rest re-homes the car, refused while a journey '
                            'streams'),
    'frame_id': _Spec('lift_shaft', 'header.frame_id of published messages (not empty); '
                      'refused while a journey streams'),
    # The outputs for simulators and ros2_control (lift_kinematics.ros_outputs).
    'joint_name': _Spec('lift_car_joint', 'joint of ~/joint_trajectory and ~/joint_states '
                        '(not empty); refused while a journey streams'),
    'publish_joint_trajectory': _Spec(True, 'publish ~/joint_trajectory for each journey'),
    'publish_joint_states': _Spec(True, 'publish ~/joint_states at publish_rate'),
    'publish_velocity_command': _Spec(True, 'publish ~/velocity_command at publish_rate '
                                      '(and a 0 when switched off or shut down)'),
    'publish_markers': _Spec(True, 'publish ~/markers (RViz) at about 10 Hz'),
}
# Parameters that must be > 0 (their ranges are closed intervals from 0).
_POSITIVE = LIMIT_NAMES + ('sample_period',)
# Parameters of type double (whole numbers are accepted for them).
_FLOATS = tuple(name for name, spec in PARAMETERS.items() if isinstance(spec.default, float))
# Parameters that change what the stream shows, so a journey in progress must not see them.
_REST_ONLY = ('start_position', 'frame_id', 'joint_name')


@dataclass(frozen=True)
class _Motion:
    """What the reference stream follows; immutable, replaced whole on a start or re-home.

    :ivar journey_id: 0 for the car at rest with no journey, else the started journey's id
    :ivar start_position: absolute car position at the journey start (m)
    :ivar start_ns: journey start on the node clock (ns)
    :ivar journey: the journey, or None when at rest with no journey
    """

    journey_id: int
    start_position: float
    start_ns: int = 0
    journey: Optional[Journey] = None

    @property
    def end_position(self):
        """Absolute position where this motion leaves the car (m)."""
        if self.journey is None:
            return self.start_position
        return self.start_position + self.journey.distance

    def remaining(self, now_ns):
        """Seconds of the journey left at ``now_ns`` (node clock, ns); <= 0 once it ended."""
        if self.journey is None:
            return 0.0
        return self.journey.duration - (now_ns - self.start_ns) * 1e-9

    def reference(self, now_ns):
        """Return the LiftReference at ``now_ns`` (node clock, ns), header left empty."""
        message = LiftReference(journey_id=self.journey_id, position=self.start_position)
        if self.journey is None:
            return message
        t_ns = now_ns - self.start_ns
        state = self.journey.sample(t_ns * 1e-9)
        message.time_from_start = Duration(nanoseconds=t_ns).to_msg()
        message.jerk = float(state.jerk)
        message.acceleration = float(state.acceleration)
        message.velocity = float(state.velocity)
        message.distance = float(state.position)
        message.position = self.start_position + message.distance
        return message


def _count_text(count):
    """Return a sample count exactly, or in e-notation if it has more than 12 digits."""
    return str(count) if count < 10 ** 12 else f'{count:.3e}'


class _Refused(Exception):
    """A request the node answers with ``success: false``; the text is the reason."""


def _float64s(values):
    """Return ``values`` (numpy float64) as array('d'), copied as one buffer (fast)."""
    return array.array('d', np.ascontiguousarray(values, dtype=np.float64).tobytes())


class LiftKinematicsNode(Node):
    """Plans journeys on ``~/plan_journey`` and streams the started one on ``~/reference``."""

    def __init__(self, **kwargs):
        """Declare and validate the parameters, then create the interfaces.

        :raises rclpy.exceptions.ParameterException: if a parameter override is refused
        """
        super().__init__(NODE_NAME, **kwargs)
        # Guards the state the callbacks share: the streamed motion (changed on a journey
        # start or a re-home, read by the timer), the journey count and the timer itself.
        self._lock = threading.Lock()
        self._motion = None  # set by the start_position declaration (a re-home)
        self._timer = None
        self._journey_count = 0
        self._latest_ns = 0  # the latest node clock time seen (ns); see _clock_now
        self.add_pre_set_parameters_callback(_whole_numbers_as_doubles)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        for name, spec in PARAMETERS.items():
            self._declare(name, spec)

        self._reference_pub = self.create_publisher(LiftReference, '~/reference', REFERENCE_QOS)
        self._velocity_pub = self.create_publisher(Float64, '~/reference_velocity',
                                                   REFERENCE_QOS)
        self._journey_pub = self.create_publisher(JourneyMsg, '~/journey', JOURNEY_QOS)
        self._outputs = StandardOutputs(self, REFERENCE_QOS, self._lock)
        # The service shares the default group with the parameter services; the timer has its
        # own, so a long response does not delay the stream.
        service = self.create_service(PlanJourney, '~/plan_journey', self._on_plan_journey,
                                      qos_profile=SERVICE_QOS)
        rate = self._parameter('publish_rate')
        self._timer = self.create_timer(1.0 / rate, self._publish_reference,
                                        callback_group=MutuallyExclusiveCallbackGroup())
        self.get_logger().info(f'ready: {self.resolve_service_name(service.srv_name)}, '
                               f'streaming at {rate} Hz')

    def _declare(self, name, spec):
        """Declare parameter ``name``, taking a whole-number override of a float as a double.

        rclpy types a parameter by its default and refuses an INTEGER override of a DOUBLE
        (``-p max_velocity:=3`` would end the node). Declaration calls no pre-set callback,
        and rclpy has no public accessor for the overrides, so the override is read here
        (``Node._parameter_overrides``, filled by Node.__init__ from the ROS arguments) and
        declared as a double; the descriptor's range and the on-set callback still check it.
        """
        override = self._parameter_overrides.get(name)
        if (isinstance(spec.default, float) and override is not None
                and override.type_ == Parameter.Type.INTEGER):
            self.declare_parameter(name, float(override.value), spec.descriptor(),
                                   ignore_override=True)
        else:
            self.declare_parameter(name, spec.default, spec.descriptor())

    def _parameter(self, name):
        """Return the current value of parameter ``name``."""
        return self.get_parameter(name).value

    # ------------------------------------------------------------------ parameters
    def _on_set_parameters(self, parameters):
        """Validate a set of parameters and apply the ones the node acts on at once.

        rclpy has already checked type and range against the descriptors. The changes are
        applied here, not in a post-set callback, so that "no journey streams" and the re-home
        happen under one hold of the lock; this is the node's only on-set callback, so rclpy
        stores the values once it returns success.
        """
        with self._lock:
            now_ns = self._clock_now().nanoseconds
            for parameter in parameters:
                reason = self._refusal(parameter, now_ns)
                if reason:
                    return SetParametersResult(successful=False, reason=reason)
            for parameter in parameters:
                if parameter.name == 'start_position':
                    self._motion = _Motion(journey_id=0, start_position=parameter.value)
                    self.get_logger().info(f'car at rest at {parameter.value!r} m')
                elif parameter.name == 'publish_rate' and self._timer is not None:
                    self._timer.timer_period_ns = round(1e9 / parameter.value)
        return SetParametersResult(successful=True)

    def _refusal(self, parameter, now_ns):
        """Return why ``parameter`` cannot be set now, or '' if it can."""
        name, value = parameter.name, parameter.value
        if name in _POSITIVE and not value > 0.0:
            return f'{name} must be > 0, got {value!r}'
        if name == 'start_position' and not math.isfinite(value):
            return f'start_position must be finite, got {value!r}'
        if name in ('frame_id', 'joint_name') and not value:
            return f'{name} must not be empty'
        if name in _REST_ONLY and self._motion is not None:
            remaining = self._motion.remaining(now_ns)
            if remaining > 0.0:
                return (f'{name} cannot change while journey {self._motion.journey_id} '
                        f'streams; it ends in {remaining:.3f} s')
        return ''

    # ------------------------------------------------------------------ service
    def _on_plan_journey(self, request, response):
        """Answer a PlanJourney request; never raises (a failure is an answer too)."""
        try:
            return self._plan(request, response)
        except (ValueError, _Refused) as error:
            self.get_logger().warning(f'plan_journey refused: {error}')
            return PlanJourney.Response(success=False, message=str(error))
        except Exception as error:  # noqa: B902 - the node must answer and keep serving
            self.get_logger().error(f'plan_journey failed:\n{traceback.format_exc()}')
            return PlanJourney.Response(success=False, message=f'internal error: {error!r}')

    def _plan(self, request, response):
        """Plan (and with ``start`` begin) the requested journey; fill ``response``.

        :raises ValueError: for a bad field (the library's message names field and value)
            or a limit above the car's rating (the message names the rating)
        :raises _Refused: if there are too many samples or a journey still streams
        """
        ratings = LiftLimits(**{name: self._parameter(name) for name in LIMIT_NAMES})
        limits = resolve_limits(ratings, **{
            name: getattr(request, name) for name in LIMIT_NAMES})
        journey = plan_journey(request.distance, limits)
        period = request.sample_period
        if period == 0.0:
            period = self._parameter('sample_period')
        count = journey.sample_count(period)
        cap = self._parameter('max_samples')
        if count > cap:
            raise _Refused(
                f'sample_period {period!r} s gives {_count_text(count)} samples over the '
                f'{journey.duration:.6g} s journey, more than max_samples ({cap})')
        samples = journey.sample_uniform(period)
        journey_id = self._start(journey).journey_id if request.start else 0

        response.success = True
        response.message = (
            f'condition {journey.condition}: {journey.distance!r} m in '
            f'{journey.duration:.6g} s, {count} samples; '
            + (f'started as journey {journey_id}' if journey_id else 'not started'))
        response.condition = journey.condition
        response.journey_time = journey.duration
        response.peak_velocity = journey.peak_velocity
        response.peak_acceleration = journey.peak_acceleration
        response.switch_times = _float64s(journey.switch_times)
        response.time = _float64s(samples.time)
        response.jerk = _float64s(samples.jerk)
        response.acceleration = _float64s(samples.acceleration)
        response.velocity = _float64s(samples.velocity)
        response.position = _float64s(samples.position)
        response.journey_id = journey_id
        return response

    def _start(self, journey):
        """Make ``journey`` the streamed motion from now on and announce it on ~/journey.

        The announcement is published under the lock, so it precedes the journey's first
        set-point on ~/reference.

        :raises _Refused: if the node clock does not run yet or the current journey has not
            ended
        """
        with self._lock:
            now = self._clock_now()
            if now.nanoseconds == 0:
                raise _Refused('the node clock is not running (time 0: use_sim_time is true and '
                               'no /clock has arrived yet); the node waits for its clock')
            current = self._motion
            remaining = current.remaining(now.nanoseconds)
            if remaining > 0.0:
                end_s = current.start_ns * 1e-9 + current.journey.duration
                raise _Refused(
                    f'journey {current.journey_id} is still streaming: it ends in '
                    f'{remaining:.3f} s, at t = {end_s:.3f} s on the node clock')
            self._journey_count += 1
            motion = _Motion(self._journey_count, current.end_position, now.nanoseconds,
                             journey)
            self._motion = motion
            self._journey_pub.publish(self._announcement(motion, now))
            self._outputs.motion_started(trajectory_knots(journey, motion.start_position),
                                         now.to_msg(), self._parameter('frame_id'))
        self.get_logger().info(
            f'journey {motion.journey_id}: {journey.distance!r} m from '
            f'{motion.start_position!r} m, {journey.duration:.6g} s')
        return motion

    def _announcement(self, motion, start):
        """Return the Journey message of ``motion``, stamped with its ``start`` (rclpy Time)."""
        journey, limits = motion.journey, motion.journey.limits
        message = JourneyMsg(
            journey_id=motion.journey_id, start_position=motion.start_position,
            distance=journey.distance, max_velocity=limits.max_velocity,
            max_acceleration=limits.max_acceleration, max_jerk=limits.max_jerk,
            condition=journey.condition, journey_time=journey.duration,
            peak_velocity=journey.peak_velocity, peak_acceleration=journey.peak_acceleration,
            switch_times=_float64s(journey.switch_times))
        message.header.stamp = start.to_msg()
        message.header.frame_id = self._parameter('frame_id')
        return message

    # ------------------------------------------------------------------ stream
    def _publish_reference(self):
        """Publish the set-point at the node clock's now (timer callback)."""
        with self._lock:
            if self._timer is None:
                return  # the node is being destroyed
            now = self._clock_now()
            if now.nanoseconds == 0:
                return  # the clock does not run yet (sim time, no /clock): nothing to stamp
            reference = self._motion.reference(now.nanoseconds)
            reference.header.stamp = now.to_msg()
            reference.header.frame_id = self._parameter('frame_id')
            self._reference_pub.publish(reference)
            self._velocity_pub.publish(Float64(data=reference.velocity))
            self._outputs.tick(reference)

    def _clock_now(self):
        """Return the node clock's now (rclpy Time); re-home the car if the clock went back.

        Call with the lock held. A clock that goes backwards (a simulator reset) would put
        the journey start in the future; the car is re-homed at rest where its reference was
        at the latest time seen, so time_from_start stays >= 0 and a new start can follow.
        """
        now = self.get_clock().now()
        if now.nanoseconds < self._latest_ns:
            motion = self._motion
            position = motion.reference(self._latest_ns).position
            dropped = (f'journey {motion.journey_id} dropped'
                       if motion.remaining(self._latest_ns) > 0.0 else 'at rest')
            self.get_logger().warning(
                f'node clock went back from {self._latest_ns * 1e-9:.9f} s to '
                f'{now.nanoseconds * 1e-9:.9f} s (simulator reset?): {dropped}; car re-homed '
                f'at rest at {position!r} m')
            self._motion = _Motion(journey_id=0, start_position=position)
        self._latest_ns = now.nanoseconds
        return now

    def destroy_node(self):
        """Stop the stream (waiting for a tick in progress), destroy the timer, then the node."""
        with self._lock:
            timer, self._timer = self._timer, None
        if timer is not None:
            timer.cancel()
            self.destroy_timer(timer)
            self._outputs.stop()  # a velocity controller holds the last command: send 0
        super().destroy_node()


def _whole_numbers_as_doubles(parameters):
    """Return ``parameters`` with each INTEGER value of a float parameter made a DOUBLE.

    A pre-set callback: it runs before rclpy checks type and range, so ``ros2 param set
    /lift_kinematics max_velocity 3`` sets 3.0, checked like any double.
    """
    return [Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
            if p.type_ == Parameter.Type.INTEGER and p.name in _FLOATS else p
            for p in parameters]


def _raise_keyboard_interrupt_on_first_signal():
    """Make the first SIGINT or SIGTERM raise KeyboardInterrupt in the main thread.

    rclpy's own signal handlers shut the context down at once from another thread while a
    callback may be publishing ("publisher's context is invalid"); this way the node is taken
    down in order before rclpy. Later signals (a terminal's Ctrl-C plus a launcher's SIGINT)
    are ignored, so they cannot interrupt the clean-up.
    """
    received = []

    def handler(signum, frame):
        if not received:
            received.append(signum)
            raise KeyboardInterrupt

    for signum in STOP_SIGNALS:
        signal.signal(signum, handler)


def main(args=None):
    """Run the node until SIGINT or SIGTERM.

    :return: exit status: 0 after a signal, 1 if a parameter was refused, 2 for bad ROS arguments
    """
    _raise_keyboard_interrupt_on_first_signal()
    node = None
    executor = None
    status = 0
    try:
        release_stop_signals()  # one held since start-up (node_entry) is raised here
        try:
            rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        except Exception as error:  # noqa: B902 - bad --ros-args; rcl's error type is private
            print(f'lift_kinematics_node: cannot start: {error}', file=sys.stderr)
            return 2
        executor = MultiThreadedExecutor(num_threads=2)
        node = LiftKinematicsNode()
        executor.add_node(node)
        while rclpy.ok():
            # A bounded wait lets Python run its signal handler even when nothing is due
            # (e.g. under use_sim_time with the clock paused).
            executor.spin_once(timeout_sec=_SIGNAL_POLL_S)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ParameterException as error:
        rclpy.logging.get_logger(NODE_NAME).fatal(str(error))
        status = 1
    finally:
        if node is not None:
            node.destroy_node()
        if executor is not None:
            executor.shutdown()
        rclpy.try_shutdown()
    return status
