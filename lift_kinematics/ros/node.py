"""ROS 2 node ``lift_kinematics_node``: a lift car that plans, streams and serves goals.

Thin glue: the car's rules are :mod:`lift_kinematics.car.rules`, the lock, the clock policy, the
car state's change detection and the goals' pacing are
:mod:`lift_kinematics.car.controller`; the node declares parameters and translates requests,
goals and the controller's events into messages. Every callback is guarded: an unexpected
error is logged with its traceback and answered as a failure, and the node keeps serving
and streaming. Every name is private (``~/``), so remapping, renaming
(``-r __node:=car_2``) and namespaces (``-r __ns:=/bank_a``) let several lifts run side by side.

Interface
    ``~/go_to_floor`` (lift_kinematics_interfaces/action/GoToFloor)
        Sends the car to a floor from its exact current state. Every goal is accepted, and
        the car has it before the node answers "accepted" (:mod:`lift_kinematics.ros.goals`):
        whatever the node answers after that (~/door, ~/estimate, a cancel, another goal,
        ~/car_state) sees it. One the car cannot serve (unknown floor, a limit above a
        rating, limits below what the car is doing now) is aborted at once with the reason in
        the result; the floor the car rests at succeeds at once. A goal while the car moves
        preempts the goal (or journey) it is on: that one ends aborted, "preempted by ...".
        A cancel takes the car to its next stoppable floor (CANCELED there). Feedback every
        50 ms of the node clock (at most 25 Hz of wall time; none while sim time is paused).
        A goal succeeds when the reference arrives (open-loop: ``measured_joint_states`` '')
        or, following the measured car, when it has arrived and the car is level (below).
    ``~/stop`` (std_srvs/srv/Trigger)
        The shortest jerk-limited stop of the reference under the ratings; a running goal is
        aborted with that reason; at rest it succeeds and does nothing. If that stop cannot
        be planned, the current motion's limits, then the ratings, are tried before it
        answers.
    ``~/door`` (std_srvs/srv/SetBool)
        Opens (``data`` true) or closes the car's door, at rest at a floor with no goal
        active; refused with the reason otherwise. The car moves only with its door CLOSED:
        a goal taken with the door not closed closes it and starts its motion at the instant
        it is CLOSED; ``open_door`` in a goal opens it on arrival (the goal succeeds when it
        is OPEN). ``door_open_time`` and ``door_close_time`` give how long that takes.
    ``~/estimate`` (lift_kinematics_interfaces/srv/EstimateArrival)
        For each floor asked, when a goal to it taken now would arrive (at rest, door
        closed) and have its door open, from the car's exact state (moving or not, the door
        closing first if it is not closed), exactly as the goal would be served (the same
        plan and checks: the instants are the goal's to the nanosecond); a floor a goal to
        which would be refused (unknown, a limit, the shaft) gets its reason. A read:
        answered while an RMF session holds the lift.
    ``~/car_state`` (lift_kinematics_interfaces/msg/CarState)
        Current, destination and next stoppable floor, motion state, position, velocity, the
        door's state; on every change of a floor, the motion state or the door and at least
        every second, and one at each door transition stamped with its exact instant.
    ``~/plan_journey`` (lift_kinematics_interfaces/srv/PlanJourney)
        Plans a journey. The limit parameters are the car's ratings: a request may ask for
        less, never more (0 means the rating; above it is refused, naming the rating; see
        :mod:`lift_kinematics.car.ratings`); a period of 0 means the ``sample_period``
        parameter. A bad request gets ``success: false`` and a message naming the field and
        the value; so does a journey that would leave the shaft (checked from the car's
        position now, plan-only too). With ``start: true`` the journey also begins streaming,
        unless the car moves (refused with the remaining time and the end time) or a rating
        was lowered below the journey's limits while it was planned; a goal preempts it.
        ``journey_id`` counts the motions the stream followed (journeys, goals, re-targets,
        cancels, stops: 1, 2, ...); a plan-only answer has ``journey_id`` 0.
        ``start_time`` is the started journey's start on the node clock (its ``~/journey``
        stamp; 0 plan-only), ``start_position`` the car's position it starts from (m).
    ``~/journey`` (lift_kinematics_interfaces/msg/Journey)
        One message per motion the stream follows, as it starts and before its first
        set-point (reliable, transient local, depth 10): a started journey, a goal (taken at
        rest), a re-target (a goal taken while the car moved), a cancel or a stop. Each
        carries its kind, goal floor, start stamp, exact start state (position, velocity,
        acceleration), target, limits, duration and switch times, so a recorded bag is
        rebuilt exactly (:mod:`lift_kinematics.car.announcement`).
    ``~/joint_trajectory``, ``~/joint_states``, ``~/velocity_command``, ``~/markers``
        Standard messages for ros2_control, simulators and RViz, each switched by a
        ``publish_*`` parameter: see :mod:`lift_kinematics.ros.outputs`. A trajectory goes
        out for every motion that starts (journey, goal, re-target, cancel, stop).
    ``~/reference`` (LiftReference) and ``~/reference_velocity`` (std_msgs/Float64)
        Published at ``publish_rate`` from the node clock (so ``use_sim_time`` with ``/clock``
        drives it). Each message is the closed form at t = (now - motion start), with
        ``time_from_start`` exactly that t in whole ns and ``header.stamp`` = now:

        - while the node clock does not run (time 0: sim time and no ``/clock`` yet):
          nothing, and a start is refused (the node waits for its clock), so the stream never
          jumps from time 0 to the simulator's time;

        - before any motion: ``journey_id`` 0, ``time_from_start`` 0, at rest where the car
          started (``initial_floor`` or ``start_position``);
        - during a motion: J, A, V of the motion at t, its absolute position, and
          ``distance`` = position - the motion's start position (for a journey: D(t));
        - after the motion ended: still that motion's id and t since its start, which the
          closed form turns into rest at its end; this lasts until the next motion starts
          or the car is re-homed.

        If the node clock goes backwards (a simulator reset), the node logs a warning and
        re-homes the car at rest at its reference position at the latest time it saw
        (``journey_id`` 0; a journey in progress is dropped), so ``time_from_start`` is never
        negative and a new start is accepted at once.

The measured car (``measured_joint_states``: a sensor_msgs/JointState topic; '' = off)
    With a topic, the node reads ``joint_name``'s measured position and velocity there
    (best effort, keep last 5: it matches reliable and best-effort publishers, and a late
    measurement is worth less than the next one) and follows the rules of
    :mod:`lift_kinematics.car.measured`: it streams nothing and refuses motions until the first
    measurement, then rests the reference exactly there (``initial_floor`` ignored, with a
    warning if it disagrees; ``start_position`` refused); a tracking error above
    ``max_tracking_error`` or no measurement for ``measurement_timeout`` is a fault (the
    shortest stop, the goal aborted with the reason, ``CarState.fault`` set until the next
    motion, and at rest a re-home at the measured car with a one-point
    ``~/joint_trajectory`` holding it); a goal succeeds once the measured car is within
    ``levelling_tolerance`` of the floor, else it is aborted ``levelling_timeout`` after the
    reference arrived and the reference re-homes at the car; the door opens only with the
    measured car that close to the floor (``~/door`` refuses, giving the offset; a goal's
    ``open_door`` waits for it as arrival does); a simulator reset re-homes at
    the first measurement stamped after the jump. With a power door (``door_width`` > 0)
    the door joints there gate the car's starts (:mod:`lift_kinematics.car.door_lock`,
    ``door_lock_tolerance``; a door joint missing: the commanded door is trusted). The node
    refuses to start if the topic is the one its own ``~/joint_states`` publishes to.

Parameters (one table: :data:`lift_kinematics.car.parameters.PARAMETERS`)
    Declared from it, each change checked against it and handed to who applies it (the
    controller, this node, the outputs, the stream's timer: :mod:`lift_kinematics.ros.parameters`).
    ``floor_names``, ``floor_heights`` and ``initial_floor`` are read once, at start-up (a
    bad table ends the node with a FATAL line saying why); the lowest and highest floor bound
    the car's travel. ``max_velocity``, ``max_acceleration`` and ``max_jerk`` are the car's
    rated limits (set them when commissioning). A whole number is accepted for every float
    parameter, at start-up (``-p max_velocity:=3``, a YAML ``3``) and on a set, and stored as
    a double. Ratings, ``sample_period`` and ``max_samples`` are read when a motion is
    planned, so a change applies to the next one; the moving one is immutable.
    ``publish_rate`` changes the timer period at once (values come from the clock, not from
    counting ticks). ``start_position`` and ``frame_id`` are refused while the car moves; at
    rest a new ``start_position`` (inside the shaft) re-homes the car there (the stream goes
    back to ``journey_id`` 0) and a new ``frame_id`` applies from the next message. At
    start-up ``start_position`` may be given only with ``initial_floor`` '' or at the same
    height (the rules: :mod:`lift_kinematics.car.startup`). Motions chain: each starts where
    the car is.

Executors
    A :class:`MultiThreadedExecutor` for the services and the action, with goals, cancels
    and ``~/stop`` in a reentrant group, so a goal's feedback loop never blocks the next
    goal, a cancel or a stop; Open-RMF's requests in a mutually exclusive group of their
    own, so they are served one at a time in the order they came; the stream's timer on a
    hidden node of its own
    (``_<name>_stream``) in a :class:`StreamThread`, so a large response (e.g. 100,000
    samples) does not hold up the stream and the services' executor does not wake at every
    tick.
"""

import array
import functools
import math
import threading
import traceback

from lift_kinematics.car.announcement import KIND_CODES, largest_acceleration
from lift_kinematics.car.rules import ABORTED, CANCELED, Car, Direction, Refused, SUCCEEDED
from lift_kinematics.car.startup import ignored_initial_floor, start_position, StartupError
from lift_kinematics.car.controller import CarController, Listener
from lift_kinematics.car.door import CLOSED, CLOSING, OPEN, OPENING
from lift_kinematics.car.door_lock import DoorLock
from lift_kinematics.car.door_motion import DOOR_JOINT_NAMES, make_door, PanelDoor
from lift_kinematics.plan.floors import Floors
from lift_kinematics.car.measured import MeasuredCar, SETTING_NAMES, Settings
from lift_kinematics.ros.qos import (
    JOURNEY_QOS, LIFT_REQUEST_QOS, LIFT_STATE_QOS, NO_PUBLISHER_EVENTS, REFERENCE_QOS,
    SERVICE_QOS)
from lift_kinematics.car.ratings import (four_jerk_fields, FOUR_JERK_NAMES, LIMIT_NAMES,
                                         rated_limits, RATING_NAMES)
from lift_kinematics.ros.rmf_msgs import import_rmf_lift_msgs, RmfLiftMsgsMissing
from lift_kinematics.car.parameters import PARAMETERS
from lift_kinematics.car.rmf_adapter import RmfAdapter
from lift_kinematics.car.rmf_session import Request
from lift_kinematics.car.schema import CAR, NODE, OUTPUTS, STREAM
from lift_kinematics.ros.goals import GoalTokens
from lift_kinematics.ros.outputs import StandardOutputs
from lift_kinematics.ros.parameters import NodeParameters
from lift_kinematics.ros.run import run_node, StartupRefused
from lift_kinematics.ros.stream import create_stream_node, StreamMessages, StreamThread
from lift_kinematics.plan.knots import trajectory_knots
from lift_kinematics.plan.journey import LiftLimits
from lift_kinematics_interfaces.action import GoToFloor
from lift_kinematics_interfaces.msg import CarState
from lift_kinematics_interfaces.msg import Journey as JourneyMsg
from lift_kinematics_interfaces.msg import LiftReference
from lift_kinematics_interfaces.srv import EstimateArrival, PlanJourney
import numpy as np
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.exceptions import ParameterUninitializedException
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from rclpy.time import Time
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import SetBool, Trigger

NODE_NAME = 'lift_kinematics'
SUMMARY = ('A lift car as a ROS 2 node (Peters\' ideal lift kinematics): it plans journeys, '
           'goes to floors from any moving state, stops, and streams its reference.')
# Longest wait of the spin loop (s): how late a SIGINT or SIGTERM may be acted on.
_SIGNAL_POLL_S = 0.1
MAX_STAMP_NS = 2**63 - 1  # the last instant a builtin_interfaces/Time holds (ns)

# The car's state, published on every change and at least every second: reliable with depth
# 10, so a subscriber that stalls briefly still sees every change; volatile, as Open-RMF's
# /lift_states (a subscriber that joins has the current state within a second).
CAR_STATE_QOS = REFERENCE_QOS
_MOTION_STATES = {Direction.STOPPED: CarState.STOPPED, Direction.UP: CarState.UP,
                  Direction.DOWN: CarState.DOWN}
_DOOR_STATES = {CLOSED: CarState.DOOR_CLOSED, OPENING: CarState.DOOR_OPENING,
                OPEN: CarState.DOOR_OPEN, CLOSING: CarState.DOOR_CLOSING}
_GOAL_STATUS = {SUCCEEDED: 'succeed', ABORTED: 'abort', CANCELED: 'canceled'}
# The measured joint states: best effort (matches a reliable publisher, such as
# joint_state_broadcaster's, and a best-effort one), volatile, keep last 5: a measurement
# that comes late is worth less than the next one.
MEASURED_QOS = qos_profile_sensor_data


def _float64s(values):
    """Return ``values`` (numpy float64) as array('d'), copied as one buffer (fast)."""
    return array.array('d', np.ascontiguousarray(values, dtype=np.float64).tobytes())


def _guarded(what, failure):
    """Return a decorator for a callback of the node: an unexpected error never ends the node.

    rclpy's executor re-raises a callback's exception in ``spin_once``, which would end the
    node. The wrapped callback logs the error with its traceback and returns
    ``failure(node, error, *args)``, an answer that says the call failed.
    """
    def decorate(method):
        @functools.wraps(method)
        def guarded(self, *args):
            try:
                return method(self, *args)
            except Exception as error:  # noqa: B902 - the node keeps serving and streaming
                self.get_logger().error(f'{what} failed:\n{traceback.format_exc()}')
                return failure(self, error, *args)
        return guarded
    return decorate


def _four_jerks(request):
    """Return a request's (or goal's) jerk_start .. max_deceleration as keyword arguments."""
    return {name: getattr(request, name) for name in FOUR_JERK_NAMES}


def _beyond_stamps(instant_ns, now_ns):
    """Return why ``instant_ns`` (ns) cannot be stamped (a ROS Time holds 2**63 - 1 ns), or ''."""
    if instant_ns <= MAX_STAMP_NS:
        return ''
    return (f'the door would open {(instant_ns - now_ns) * 1e-9:.6g} s from now, beyond the '
            f'last instant a ROS time stamp holds ({MAX_STAMP_NS} ns, in 2262)')


def _internal(error):
    """Return the message that answers an unexpected ``error``."""
    return f'internal error: {error!r}'


def _refused_goal(node, error, goal):
    """After a failed acceptance: accept the goal, ended aborted (its execute says why)."""
    node._controller.refuse_goal(node._goals.of(goal), _internal(error))
    return GoalResponse.ACCEPT


def _aborted_goal(node, error, goal_handle):
    """After a failed goal loop: abort the goal, with a result that says why."""
    goal_handle.abort()
    return GoToFloor.Result(success=False, message=_internal(error), position=math.nan,
                            journey_time=math.nan, measured_position=math.nan)


def door_travels(message):
    """Return the door joints' measured travels in a JointState message, {joint: m}."""
    return {name: message.position[i] for i, name in enumerate(message.name)
            if i < len(message.position) and name in DOOR_JOINT_NAMES}


class LiftKinematicsNode(Node):
    """A lift car: ``~/go_to_floor``, ``~/stop``, ``~/plan_journey``, the reference stream.

    The car's rules live in :class:`lift_kinematics.car.rules.Car`, the lock, clock policy and
    what changed in :class:`lift_kinematics.car.controller.CarController`; this class declares
    the parameters, builds the controller and translates requests, goals and its events
    (:class:`lift_kinematics.car.controller.Listener`) into messages.
    """

    def __init__(self, **kwargs):
        """Declare and validate the parameters, build the car, then create the interfaces.

        :raises rclpy.exceptions.ParameterException: if a parameter override is refused
        :raises StartupRefused: if the floor table or the initial position is not valid
        """
        super().__init__(NODE_NAME, **kwargs)
        self._timer = None
        self._tick_failing = False  # the latest tick failed (its error logged once)
        self._params = NodeParameters(self, PARAMETERS)  # checked, not applied, until below
        self._measured_topic = self._parameter('measured_joint_states')
        car = self._build_car()
        self._joint_name = self._parameter('joint_name')
        measured = None
        if self._measured_topic:
            measured = MeasuredCar(Settings(*(self._parameter(n) for n in SETTING_NAMES)))
            if isinstance(car.door, PanelDoor):
                car.door_lock = DoorLock(car.door.drive.joints,
                                         self._parameter('door_lock_tolerance'))
            self._measured_topic = self._resolve_measured_topic()
        lift_name = self._parameter('rmf_lift_name')
        rmf = None
        if lift_name:
            try:
                self._rmf_types = import_rmf_lift_msgs()
            except RmfLiftMsgsMissing as error:
                raise StartupRefused(str(error)) from None
            rmf = RmfAdapter(lift_name, car.floors.names)
        # One lock orders what the car says and what the outputs send (see StandardOutputs).
        lock = threading.Condition()
        drive = car.door.drive if isinstance(car.door, PanelDoor) else None
        self._outputs = StandardOutputs(self, REFERENCE_QOS, lock,
                                        drive.joints if drive else (),
                                        drive.width if drive else 0.0)
        self._publisher = self._build_publisher(car, measured, rmf)
        self._controller = CarController(
            car, lambda: self.get_clock().now().nanoseconds, self._publisher,
            self._parameter('sample_period'), self._parameter('max_samples'),
            rmf=rmf, measured=measured, lock=lock, rating_values=self._rating_values())
        # Looked up at each change (a test puts a failing one in its place).
        self._params.apply_with(CAR, lambda changes: self._controller.set_parameters(changes))
        self._params.apply_with(NODE, self._take_parameters)
        self._params.apply_with(OUTPUTS, self._outputs.apply)
        if measured is None and \
                car.reference(0).position != self._parameter('start_position'):
            self.set_parameters([Parameter('start_position', value=car.reference(0).position)])

        # The service shares the default group with the parameter services. Goals, cancels and
        # ~/stop share a reentrant group: a goal's loop runs while the next goal or a cancel
        # is taken.
        service = self.create_service(PlanJourney, '~/plan_journey', self._on_plan_journey,
                                      qos_profile=SERVICE_QOS)
        car_group = ReentrantCallbackGroup()
        self._stop_service = self.create_service(Trigger, '~/stop', self._on_stop,
                                                 callback_group=car_group)
        self._door_service = self.create_service(SetBool, '~/door', self._on_door,
                                                 callback_group=car_group)
        self._resume_service = self.create_service(Trigger, '~/resume', self._on_resume,
                                                   callback_group=car_group)
        self._estimate_service = self.create_service(
            EstimateArrival, '~/estimate', self._on_estimate, callback_group=car_group)
        if rmf is not None:
            # Open-RMF's absolute names (remappable). Requests volatile: a (re)started lift
            # gets none of the supervisor's transient-local history of stale requests, and a
            # holder re-sends within a second. Taken one at a time, in the order they came (a
            # reentrant group ran two close requests in parallel threads, so the older could
            # be served last: a fleet's boarding floor after its target floor).
            requests = self.create_subscription(
                self._rmf_types[0], '/lift_requests', self._on_lift_request, LIFT_REQUEST_QOS,
                callback_group=MutuallyExclusiveCallbackGroup())
            rmf_line = (f"; an RMF lift, {lift_name!r}: requests on {requests.topic_name}, "
                        f"states on {self.resolve_topic_name('/lift_states')}")
        # The car takes a goal in goal_callback, before rclpy answers "accepted" (then it
        # calls the default handle_accepted_callback: execute), so every answer after that
        # sees the goal; the car knows it by its token (lift_kinematics.ros.goals).
        self._goals = GoalTokens()
        self._action_server = ActionServer(
            self, GoToFloor, '~/go_to_floor', execute_callback=self._execute_goal,
            goal_callback=self._take_goal, cancel_callback=self._cancel_goal,
            callback_group=car_group)
        rate = self._parameter('publish_rate')
        # The stream's timer is on a hidden node of its own (no parameters, no rosout, no
        # remaps), on this node's clock (so sim time drives it), spun by an executor of its
        # own (see StreamThread): this node's executor then wakes for requests only instead of
        # building its wait set of every service at each tick (measured: about half the CPU).
        self.stream_node = create_stream_node(self)
        self._timer = self.stream_node.create_timer(1.0 / rate, self._tick,
                                                    clock=self.get_clock())
        self._params.apply_with(STREAM, self._set_publish_rate)
        if measured is not None:
            # On the stream node (resolved here: it takes no other remaps), so goal loops and
            # large answers never hold a measurement up; the stream's thread takes it.
            self.stream_node.create_subscription(
                JointState, self._measured_topic, self._on_measured, MEASURED_QOS)
        floors = car.floors
        # Said once the node may serve (lift_kinematics.ros.run.run_node).
        self.ready_line = (
            f'ready: {self.resolve_service_name(service.srv_name)}, streaming at {rate} Hz; '
            + (f'{len(floors)} floors {floors.names[0]!r} to {floors.names[-1]!r}'
               if floors else 'no floors')
            + (f', waiting for the measured car ({self._joint_name!r} on '
               f'{self._measured_topic})' if measured is not None
               else f', car at {car.reference(0).position!r} m')
            + (rmf_line if rmf is not None else ''))

    def _build_publisher(self, car, measured, rmf):
        """Return the :class:`_Publisher` of the car's events on this node's publishers."""
        quiet = {'event_callbacks': NO_PUBLISHER_EVENTS}
        lift_states = None
        if rmf is not None:  # Open-RMF's absolute name (remappable)
            lift_states = (self.create_publisher(self._rmf_types[1], '/lift_states',
                                                 LIFT_STATE_QOS), self._rmf_types[1])
        initial = self._parameter('initial_floor')
        return _Publisher(
            self.get_logger(), self._parameter('frame_id'),
            reference=self.create_publisher(LiftReference, '~/reference', REFERENCE_QOS,
                                            **quiet),
            velocity=self.create_publisher(Float64, '~/reference_velocity', REFERENCE_QOS,
                                           **quiet),
            journey=self.create_publisher(JourneyMsg, '~/journey', JOURNEY_QOS, **quiet),
            car_state=self.create_publisher(CarState, '~/car_state', CAR_STATE_QOS, **quiet),
            outputs=self._outputs, lift_states=lift_states,
            door=car.door.drive if isinstance(car.door, PanelDoor) else None,
            # Asked only at the first measurement, so only with a measured car.
            ignored_initial_floor=lambda position: ignored_initial_floor(
                car.floors, initial, position, measured.settings.levelling_tolerance))

    def _resolve_measured_topic(self):
        """Return the measured topic's full name; refuse the node's own ~/joint_states.

        :raises StartupRefused: if both resolve (remaps applied) to the same topic
        """
        try:
            topic = self.resolve_topic_name(self._measured_topic)
        except Exception as error:  # noqa: B902 - rclpy raises rcl's private error types
            raise StartupRefused(f'measured_joint_states {self._measured_topic!r}: '
                                 f'{error}') from None
        own = self.resolve_topic_name('~/joint_states')
        if topic == own:
            raise StartupRefused(
                f'measured_joint_states {self._measured_topic!r} is {own}, where this node '
                'publishes its own reference joint states (~/joint_states): give the topic '
                "the measured car's states come on (e.g. /joint_states)")
        return topic

    def _parameter(self, name):
        """Return the current value of parameter ``name``."""
        return self.get_parameter(name).value

    def _rating_values(self):
        """Return the rating parameters ({name: value} of RATING_NAMES) as given."""
        return {name: self._parameter(name) for name in RATING_NAMES}

    def _build_car(self):
        """Return the Car of the floor table, the ratings and the initial position.

        :raises StartupRefused: saying what is wrong and how to write it
        """
        def listed(name):  # an empty YAML list or -p name:=[] leaves the parameter unset
            try:
                return self._parameter(name)
            except ParameterUninitializedException:
                return []

        try:
            floors = Floors(listed('floor_names'), listed('floor_heights'))
        except ValueError as error:
            raise StartupRefused(f'bad floor table: {error}') from None
        try:
            # rclpy has no public accessor for the overrides (the params file and -p arguments).
            position = start_position(
                floors, self._parameter('initial_floor'), self._parameter('start_position'),
                given='start_position' in self._parameter_overrides,
                measured=bool(self._measured_topic))
        except StartupError as error:
            raise StartupRefused(str(error)) from None
        try:
            ratings = rated_limits(self._rating_values())
            door = make_door(
                self._parameter('door_open_time'), self._parameter('door_close_time'),
                self._parameter('door_width'), self._parameter('door_type'),
                LiftLimits(self._parameter('door_max_velocity'),
                           self._parameter('door_max_acceleration'),
                           self._parameter('door_max_jerk')),
                (PARAMETERS['door_open_time'].default, PARAMETERS['door_close_time'].default))
            return Car(floors, ratings, position, door)
        except ValueError as error:
            raise StartupRefused(str(error)) from None

    # ------------------------------------------------------------------ parameters
    def _take_parameters(self, changes):
        """Take the node's share of a parameter change the car has taken (``{name: value}``).

        A new ``frame_id`` and ``joint_name`` apply from the next message; a re-home at a
        new ``start_position`` is logged.
        """
        self._publisher.frame_id = changes.get('frame_id', self._publisher.frame_id)
        self._joint_name = changes.get('joint_name', self._joint_name)
        if 'start_position' in changes:
            self.get_logger().info(f'car at rest at {changes["start_position"]!r} m')

    def _set_publish_rate(self, changes):
        """Give the stream's timer the period of a new ``publish_rate`` (Hz), at once."""
        self._timer.timer_period_ns = round(1e9 / changes['publish_rate'])

    # ------------------------------------------------------------------ service
    @_guarded('plan_journey', lambda node, error, request, response: PlanJourney.Response(
        success=False, message=_internal(error)))
    def _on_plan_journey(self, request, response):
        """Answer a PlanJourney request (a refusal is an answer too)."""
        try:
            plan = self._controller.plan_journey(
                request.distance, *(getattr(request, name) for name in LIMIT_NAMES),
                request.sample_period, request.start, **_four_jerks(request))
        except ValueError as error:
            self.get_logger().warning(f'plan_journey refused: {error}')
            return PlanJourney.Response(success=False, message=str(error),
                                        start_position=self._controller.position())
        journey, samples = plan.journey, plan.samples
        if plan.journey_id:
            self.get_logger().info(
                f'journey {plan.journey_id}: {journey.distance!r} m from '
                f'{plan.start_position!r} m, {journey.duration:.6g} s')
        response.success = True
        response.message = (
            f'condition {journey.condition}: {journey.distance!r} m in '
            f'{journey.duration:.6g} s, {plan.count} samples; '
            + (f'started as journey {plan.journey_id}' if plan.journey_id else 'not started'))
        response.condition = journey.condition
        response.journey_time = journey.duration
        response.peak_velocity = journey.peak_velocity
        response.peak_acceleration = largest_acceleration(journey)
        response.switch_times = _float64s(journey.switch_times)
        response.time = _float64s(samples.time)
        response.jerk = _float64s(samples.jerk)
        response.acceleration = _float64s(samples.acceleration)
        response.velocity = _float64s(samples.velocity)
        response.position = _float64s(samples.position)
        response.journey_id = plan.journey_id
        response.start_time = Time(nanoseconds=plan.start_ns).to_msg()
        response.start_position = plan.start_position
        return response

    # ------------------------------------------------------------------ stop and goals
    @_guarded('stop', lambda node, error, request, response: Trigger.Response(
        success=False, message=_internal(error)))
    def _on_stop(self, request, response):
        """Stop the car by the shortest jerk-limited stop (~/stop)."""
        response.message = self._controller.stop()
        response.success = True
        self.get_logger().info(f'stop: {response.message}')
        return response

    @_guarded('door', lambda node, error, request, response: SetBool.Response(
        success=False, message=_internal(error)))
    def _on_door(self, request, response):
        """Open (``data`` true) or close the door at rest at a floor (~/door)."""
        try:
            response.message = self._controller.set_door(request.data)
            response.success = True
        except Refused as error:
            response.success, response.message = False, f'door refused: {error}'
        self.get_logger().info(response.message)
        return response

    @_guarded('resume', lambda node, error, request, response: Trigger.Response(
        success=False, message=_internal(error)))
    def _on_resume(self, request, response):
        """Leave the emergency mode a stop put an RMF session in (~/resume)."""
        response.success, response.message = self._controller.resume()
        self.get_logger().info(f'resume: {response.message}')
        return response

    @_guarded('estimate', lambda node, error, request, response: EstimateArrival.Response(
        success=False, message=_internal(error)))
    def _on_estimate(self, request, response):
        """Answer when goals to the floors asked would arrive, from the car's state now."""
        try:
            now_ns, estimates = self._controller.estimate(
                list(request.floors), *(getattr(request, name) for name in LIMIT_NAMES),
                **_four_jerks(request))
        except Refused as error:
            response.success, response.message = False, f'estimate refused: {error}'
            return response
        response.stamp = Time(nanoseconds=now_ns).to_msg()
        for estimate in estimates:
            error = estimate.error or _beyond_stamps(estimate.door_open_ns, now_ns)
            fine = not error
            response.error.append(error)
            for instant, times, stamps in (
                    (estimate.arrival_ns, response.arrival_time, response.arrival_stamp),
                    (estimate.door_open_ns, response.door_open_time, response.door_open_stamp)):
                times.append((instant - now_ns) * 1e-9 if fine else math.nan)
                stamps.append(Time(nanoseconds=instant if fine else 0).to_msg())
        refused = sum(bool(error) for error in response.error)
        response.success = True
        response.message = f'{len(estimates) - refused} of {len(estimates)} floors estimated' \
            + (f'; {refused} refused' if refused else '')
        return response

    @_guarded('an RMF lift request', lambda node, error, message: None)
    def _on_lift_request(self, message):
        """Hand an Open-RMF LiftRequest to the controller; log what it did about it."""
        answer = self._controller.rmf_request(Request(
            message.lift_name, message.session_id, message.request_type,
            message.destination_floor, message.door_state))
        if answer.decision is not None and answer.decision.logged:
            self.get_logger().info(f'RMF: {answer.decision.reason}')
        if answer.reason:
            self.get_logger().warning(f'RMF: {answer.reason}')

    @_guarded('accepting a goal', _refused_goal)
    def _take_goal(self, goal):
        """Give a goal to the car now, before the action server answers; accept it.

        Every goal is accepted: one the car refuses ends aborted at once, saying why.
        """
        outcome = self._controller.accept_goal(
            self._goals.new(goal), goal.floor, goal.max_velocity, goal.max_acceleration,
            goal.max_jerk, goal.open_door, **_four_jerks(goal))
        if outcome is None:
            self.get_logger().info(f'goal to floor {goal.floor!r}: moving')
        return GoalResponse.ACCEPT

    @_guarded('canceling a goal', lambda node, error, goal_handle: CancelResponse.REJECT)
    def _cancel_goal(self, goal_handle):
        """Cancel a goal: the car heads for its next stoppable floor (refused once it ended)."""
        accepted = self._controller.cancel_goal(self._goals.of(goal_handle.request))
        return CancelResponse.ACCEPT if accepted else CancelResponse.REJECT

    @_guarded('a goal', _aborted_goal)
    def _execute_goal(self, goal_handle):
        """Publish a goal's feedback until it ends; end it as the car says; return the result."""
        try:
            outcome = self._controller.follow_goal(
                self._goals.of(goal_handle.request),
                lambda f: goal_handle.publish_feedback(GoToFloor.Feedback(**f._asdict())),
                lambda: goal_handle.is_cancel_requested)
        finally:
            self._goals.forget(goal_handle.request)
        getattr(goal_handle, _GOAL_STATUS[outcome.status])()
        self.get_logger().info(f'goal {outcome.status}: {outcome.message}')
        return GoToFloor.Result(
            success=outcome.status is SUCCEEDED, message=outcome.message, floor=outcome.floor,
            position=outcome.position, journey_time=outcome.journey_time,
            measured_position=outcome.measured_position)

    # ------------------------------------------------------------------ stream
    def _tick(self):
        """Publish the set-point (and the car state when due) at the node clock's now.

        An unexpected error is logged with its traceback once, until a tick succeeds again
        (the controller stops the car at the first); the timer goes on ticking.
        """
        try:
            self._controller.tick()
        except Exception:  # noqa: B902 - one bad tick must not end the stream
            if not self._tick_failing:
                self.get_logger().error(
                    'stream tick failed (the car is stopped; said once until a tick '
                    f'succeeds):\n{traceback.format_exc()}')
            self._tick_failing = True
        else:
            self._tick_failing = False

    def _on_measured(self, message):
        """Give ``joint_name``'s measured state to the controller (stamp on the node clock).

        A message without the joint, or with a bad value, is logged (at most once a second)
        and skipped.
        """
        try:
            index = message.name.index(self._joint_name)
            velocity = message.velocity[index] if index < len(message.velocity) else math.nan
            self._controller.measured(message.position[index], velocity,
                                      Time.from_msg(message.header.stamp).nanoseconds,
                                      door_travels(message))
        except (ValueError, IndexError) as error:
            self.get_logger().warning(
                f'measured state skipped: {error} (joint {self._joint_name!r}, names '
                f'{list(message.name)!r})', throttle_duration_sec=1.0)
        except Exception:  # noqa: B902 - one bad measurement must not end the stream
            self.get_logger().error(f'measured state failed:\n{traceback.format_exc()}',
                                    throttle_duration_sec=1.0)

    def destroy_node(self):
        """End running goals, stop the stream and the action server, then the node.

        Call after the stream node's executor has stopped (:meth:`StreamThread.stop`).
        """
        self._controller.close()
        timer, self._timer = self._timer, None
        if timer is not None:
            timer.cancel()
            self.stream_node.destroy_timer(timer)
            self.stream_node.destroy_node()
            self._outputs.stop()  # a velocity controller holds the last command: send 0
        if getattr(self, '_action_server', None) is not None:
            self._action_server.destroy()
        super().destroy_node()


class _Publisher(Listener):
    """The node's messages for what its controller says (called under the controller's lock).

    :param logger: the node's logger
    :param frame_id: ``header.frame_id`` of the messages (:attr:`frame_id`, set on a change)
    :param reference: the ``~/reference`` publisher; :param velocity: ``~/reference_velocity``;
        :param journey: ``~/journey``; :param car_state: ``~/car_state``
    :param outputs: the :class:`~lift_kinematics.ros.outputs.StandardOutputs`
    :param lift_states: (publisher, LiftState type) of Open-RMF's ``/lift_states``, or None
    :param ignored_initial_floor: returns the warning that ``initial_floor`` is ignored when the
        measured car comes at a position (m) away from it, or ''
    """

    def __init__(self, logger, frame_id, *, reference, velocity, journey, car_state, outputs,
                 lift_states, door, ignored_initial_floor):
        """Publish on the publishers given (``door``: a power door's DoorDrive, or None)."""
        self._logger = logger
        self.frame_id = frame_id
        self._reference_pub, self._velocity_pub = reference, velocity
        self._journey_pub, self._car_state_pub = journey, car_state
        self._outputs = outputs
        self._lift_states = lift_states
        self._ignored_initial_floor = ignored_initial_floor
        # A power door's travel and limits, in every ~/car_state (check-bag rebuilds from them).
        self._door = {} if door is None else {
            'door_travel': door.travel, 'door_max_velocity': door.limits.max_velocity,
            'door_max_acceleration': door.limits.max_acceleration,
            'door_max_jerk': door.limits.max_jerk}
        self._stream_messages = StreamMessages()  # a tick's messages, filled in place

    def _header(self, message, stamp_ns):
        """Fill ``message.header``: the stamp (ns of the node clock) and the frame."""
        message.header.stamp = Time(nanoseconds=stamp_ns).to_msg()
        message.header.frame_id = self.frame_id
        return message

    def motion_started(self, segment, announcement):
        """Announce the motion on ~/journey and send its ~/joint_trajectory."""
        a = announcement
        self._journey_pub.publish(self._header(JourneyMsg(
            journey_id=a.motion_id, kind=KIND_CODES[a.kind], goal_floor=a.goal_floor,
            start_position=a.start.position, start_velocity=a.start.velocity,
            start_acceleration=a.start.acceleration, target_position=a.target,
            distance=a.distance, max_velocity=a.limits.max_velocity,
            max_acceleration=a.limits.max_acceleration, max_jerk=a.limits.max_jerk,
            condition=a.condition, journey_time=a.duration, peak_velocity=a.peak_velocity,
            peak_acceleration=a.peak_acceleration,
            switch_times=array.array('d', a.switch_times),
            **four_jerk_fields(a.limits)), a.start_ns))
        self._outputs.motion_started(trajectory_knots(segment.motion),
                                     Time(nanoseconds=a.start_ns).to_msg(), self.frame_id)

    def reference(self, r, now_ns, door):
        """Publish ~/reference, ~/reference_velocity and the per-tick standard outputs.

        The two messages are kept and filled in place (StreamMessages: cheaper than new ones);
        ``door`` (immutable) gives the markers its state and how far open it is then.
        """
        messages = self._stream_messages
        reference = messages.fill(r, now_ns, self.frame_id)
        self._reference_pub.publish(reference)
        self._velocity_pub.publish(messages.velocity)
        self._outputs.tick(reference, lambda: (door.state(now_ns), door.fraction(now_ns)),
                           lambda: door.panel(now_ns))

    def car_state(self, status, now_ns):
        """Publish ~/car_state."""
        self._car_state_pub.publish(self._header(CarState(
            current_floor=status.current_floor, destination_floor=status.destination_floor,
            next_stoppable_floor=status.next_stoppable_floor,
            motion_state=_MOTION_STATES[status.direction], position=status.position,
            velocity=status.velocity, door_state=_DOOR_STATES[status.door],
            fault=status.fault, door_position=status.door_position,
            door_velocity=status.door_velocity, door_acceleration=status.door_acceleration,
            **self._door), now_ns))

    def door_motion_started(self, door, car_position):
        """Send the ~/joint_trajectory of a power door's motion, the car held where it rests."""
        self._outputs.door_motion_started(
            trajectory_knots(door.motion), car_position,
            Time(nanoseconds=door.start_ns).to_msg(), self.frame_id)

    def lift_state(self, lift, now_ns):
        """Publish Open-RMF's LiftState."""
        publisher, state_type = self._lift_states
        message = state_type(
            lift_name=lift.lift_name, available_floors=list(lift.available_floors),
            current_floor=lift.current_floor, destination_floor=lift.destination_floor,
            door_state=lift.door_state, motion_state=lift.motion_state,
            available_modes=list(lift.available_modes), current_mode=lift.current_mode,
            session_id=lift.session_id)
        message.lift_time = Time(nanoseconds=now_ns).to_msg()
        publisher.publish(message)

    def clock_went_back(self, latest_ns, now_ns, summary):
        """Warn: the node clock went back (a simulator reset?)."""
        self._logger.warning(
            f'node clock went back from {latest_ns * 1e-9:.9f} s to {now_ns * 1e-9:.9f} s '
            f'(simulator reset?): {summary}')

    def error(self, text):
        """Log an error the controller recovered from."""
        self._logger.error(text)

    def measured_home(self, position, now_ns):
        """Log where the measured car is; warn if ``initial_floor`` disagrees."""
        self._logger.info(f'measured car at {position!r} m: the reference rests there')
        ignored = self._ignored_initial_floor(position)
        if ignored:
            self._logger.warning(ignored)

    def rehomed(self, position, now_ns, reason):
        """Log the re-home and send a ~/joint_trajectory holding the car there."""
        self._logger.warning(f're-homed at the measured car, {position!r} m: {reason}')
        self._outputs.hold(position, self.frame_id)

    def fault(self, text, now_ns):
        """Log a fault of the measured car."""
        self._logger.error(f'fault: {text}')


def _serve(node, executor, running):
    """Spin ``node`` and its stream's thread while ``running()``; 1 if the stream failed, else 0.

    The stream stops (its thread, so its timer) before this returns or raises.
    """
    stream = StreamThread(node)
    try:
        while running() and stream.running:
            # A bounded wait: a signal is seen within _SIGNAL_POLL_S even when nothing is due.
            executor.spin_once(timeout_sec=_SIGNAL_POLL_S)
        return 1 if stream.failed else 0
    finally:
        stream.stop()


def main(args=None):
    """Run the node until SIGINT or SIGTERM (:func:`lift_kinematics.ros.run.run_node`).

    Threads: services and a goal's feedback loop (two while one preempts another) must not
    wait for each other; the stream has a thread of its own.

    :return: exit status: 0 after a signal, 1 if a parameter was refused or the stream failed,
        2 for bad ROS arguments
    """
    return run_node('lift_kinematics_node', NODE_NAME, LiftKinematicsNode,
                    lambda: MultiThreadedExecutor(num_threads=3), _serve, args,
                    parameters=PARAMETERS, summary=SUMMARY,
                    described_in='docs/node.md#parameters and config/lift_kinematics.yaml')
