"""The test's side of a lift car node: ~/go_to_floor goals, ~/stop, the streams it publishes.

Shared by the real-node tests of the car (test_car_node.py) and of bags of goals
(test_bag.py); it drives a node started by conftest's fixtures through its probe.
:func:`go_when_ready` sends a goal to a node that follows a simulator just started
(test_sim_launch.py, test_run_sim.py).
"""

from dataclasses import dataclass, field
import time

from lift_kinematics import MotionState
from lift_kinematics.car.announcement import announced_limits, KIND_NAMES, rebuild
from lift_kinematics.car.controller import CLOCK_NOT_RUNNING
from lift_kinematics.car.measured import NOT_MEASURED_YET
from lift_kinematics.car.rules import Segment
from lift_kinematics.ros.node import JOURNEY_QOS
from lift_kinematics.ros.outputs import TRAJECTORY_QOS
from lift_kinematics_interfaces.action import GoToFloor
from lift_kinematics_interfaces.msg import CarState, Journey, LiftReference
from rclpy.action import ActionClient
from rclpy.qos import QoSProfile
from std_srvs.srv import Trigger
from support.constants import CONFIG_VALUES as CONFIG
from support.nodes import START_TIMEOUT_S
from support.load_clients import stamp_ns
from trajectory_msgs.msg import JointTrajectory

DEEP = QoSProfile(depth=5000)  # reliable, volatile: keeps every message for the checks
# Reliable, transient local (a late match still gets the latest) and deep: every motion's
# trajectory, and every motion's announcement, as it starts.
DEEP_TRAJECTORIES = QoSProfile(depth=DEEP.depth, reliability=TRAJECTORY_QOS.reliability,
                               durability=TRAJECTORY_QOS.durability)
DEEP_JOURNEYS = QoSProfile(depth=DEEP.depth, reliability=JOURNEY_QOS.reliability,
                           durability=JOURNEY_QOS.durability)
TIMEOUT = 60.0  # s (of sim time, with a clock)
SIM_START_NS = 1000 * 1_000_000_000  # where a sim clock starts: far from the wall clock's time


def segment(journey):
    """Return the car's Segment of an announced motion (a ~/journey message), rebuilt."""
    start = MotionState(journey.start_position, journey.start_velocity,
                        journey.start_acceleration)
    motion = rebuild(KIND_NAMES[journey.kind], start, journey.target_position,
                     journey.distance, announced_limits(journey))
    return Segment(journey.journey_id, KIND_NAMES[journey.kind], stamp_ns(journey.header.stamp),
                   start, motion, end_position=journey.target_position)


@dataclass
class Goal:
    """A goal the test sent: its handle, feedback (receipt time, message), result."""

    floor: str
    handle: object
    feedback: list = field(default_factory=list)
    result: object = None


class CarClient:
    """The test's side of the car: action client, ~/stop client, stream subscriptions."""

    def __init__(self, probe, node, clock=None):
        """Create the clients and subscriptions once the node serves them.

        :param clock: a SimClock (sim_clock.py) for a node under ``use_sim_time``, or None.
            With one, the client starts it and every wait for the car (:meth:`wait_result`,
            :meth:`wait_until`, :meth:`advance`) ticks it on in lockstep with ~/reference,
            so each predicate sees the car at each tick of its clock; waits for an answer
            (a goal's acceptance, a cancel, ~/stop) leave it standing.
        """
        self.probe = probe
        self.clock = clock
        self.action = ActionClient(probe.node, GoToFloor, node.topic('go_to_floor'))
        # Polled while spinning: rclpy's wait_for_server sleeps 0.25 s at a time.
        assert probe.spin_until(self.action.server_is_ready, TIMEOUT), 'no ~/go_to_floor'
        self.stop_client = probe.client(Trigger, node.topic('stop'))
        self.references = probe.subscribe(LiftReference, node.topic('reference'), DEEP)
        self.states = probe.subscribe(CarState, node.topic('car_state'), DEEP)
        self.trajectories = probe.subscribe(JointTrajectory, node.topic('joint_trajectory'),
                                            DEEP_TRAJECTORIES)
        self.journeys = probe.subscribe(Journey, node.topic('journey'), DEEP_JOURNEYS)
        if clock is not None:
            clock.start(SIM_START_NS, self.references, self.states)
            self._wait(lambda: len(self.references) >= 5, 'the stream did not come')
        else:
            probe.wait_for_publisher(self.references, 5)
            probe.wait_for_publisher(self.states, 1)  # at rest: within a second
        self.goals = []

    def _wait(self, predicate, what):
        """Wait until ``predicate()`` holds: the clock ticking on, if there is one."""
        if self.clock is None:
            assert self.probe.spin_until(predicate, TIMEOUT), what
        else:
            try:
                self.clock.advance_until(predicate, self.references, TIMEOUT)
            except AssertionError as error:
                raise AssertionError(f'{what}: {error}') from error

    def advance(self, seconds):
        """Let ``seconds`` s of the node's clock pass (needs a clock)."""
        self.clock.advance(seconds, self.references)

    def send(self, floor, **limits):
        """Send a goal; return its :class:`Goal` once accepted."""
        goal = Goal(floor, None)
        future = self.action.send_goal_async(
            GoToFloor.Goal(floor=floor, **limits),
            feedback_callback=lambda m: goal.feedback.append((time.monotonic(), m.feedback)))
        assert self.probe.spin_until(future.done, TIMEOUT), 'no goal response'
        goal.handle = future.result()
        assert goal.handle.accepted, 'every goal is accepted (and maybe aborted at once)'
        self.goals.append(goal)
        return goal

    def wait_result(self, goal):
        """Spin until ``goal`` has its result; return it (status, result)."""
        future = goal.handle.get_result_async()
        self._wait(future.done, f'no result for {goal.floor!r}')
        goal.result = future.result()
        return goal.result

    def cancel(self, goal):
        """Request a cancel of ``goal``; return the CancelGoal response."""
        future = goal.handle.cancel_goal_async()
        assert self.probe.spin_until(future.done, TIMEOUT), 'no cancel response'
        return future.result()

    def stop(self):
        """Call ~/stop; return the Trigger response."""
        return self.probe.call(self.stop_client, Trigger.Request())

    def last(self):
        """Return the latest ~/reference message."""
        return self.references.messages[-1]

    def wait_until(self, predicate, what):
        """Spin until ``predicate(latest reference)`` holds."""
        self._wait(lambda: predicate(self.last()), what)

    def wait_until_now(self, count, predicate, what):
        """Spin until ``predicate(the car's state now)`` holds, once motion ``count`` began.

        The state now is the closed form of the latest announced motion (``count`` + 1 of
        ~/journey) at this instant of the system clock, which the node's clock is: unlike
        the latest ~/reference received, it does not lag when this process falls behind a
        deep 100 Hz stream (a backlog of seconds, seen under load).

        :param predicate: called with a MotionState (position m, velocity m/s, ...)
        """
        assert self.probe.spin_until(lambda: len(self.journeys.messages) > count, TIMEOUT), (
            f'{what}: motion {count + 1} was not announced')
        latest = segment(self.journeys.messages[-1])
        motion, start_s = latest.motion, latest.start_ns * 1e-9

        def holds():
            elapsed = min(max(time.time() - start_s, 0.0), motion.duration)
            return predicate(motion.state_at(elapsed))
        assert self.probe.spin_until(holds, TIMEOUT), what


NAMES = CONFIG['floor_names']


HEIGHTS = CONFIG['floor_heights']


CAR_RATINGS = {'max_velocity': 3.0, 'max_acceleration': 2.0, 'max_jerk': 8.0}


ROUNDING = 1e-9  # m: a floor within it of a position is at that position (floors.py)


def height(floor):
    """Return the height of ``floor`` in the YAML's building, m."""
    return HEIGHTS[NAMES.index(floor)]


def nearest(position):
    """Return the floor nearest to ``position`` (the lower on a tie)."""
    return NAMES[min(range(len(NAMES)), key=lambda i: (abs(HEIGHTS[i] - position), i))]


def floor_at(position):
    """Return the floor within ROUNDING of ``position``, or ''."""
    name = nearest(position)
    return name if abs(height(name) - position) <= ROUNDING else ''


DOOR_NAMES = {CarState.DOOR_CLOSED: 'CLOSED', CarState.DOOR_OPENING: 'OPENING',
              CarState.DOOR_OPEN: 'OPEN', CarState.DOOR_CLOSING: 'CLOSING'}


def end_ns(journey):
    """Return the first ns at rest of an announced motion (as the node's car decides it)."""
    return segment(journey).end_ns()


def door_log(car):
    """Return [(stamp ns, door state name)] of every car state that changed the door."""
    log, last = [], 'CLOSED'
    for message in car.states.messages:
        state = DOOR_NAMES[message.door_state]
        if state != last:
            log.append((stamp_ns(message.header.stamp), state))
            last = state
    return log


def go_when_ready(probe, action, floor, result_timeout):
    """Send a goal to ``floor`` by ``action`` until the node takes it; return its result.

    Until the node has its clock and its first measurement (a simulator just started), a
    goal ends at once, saying so: it is sent again, for up to START_TIMEOUT_S.

    :param result_timeout: wall s a goal's result may take
    """
    deadline = time.monotonic() + START_TIMEOUT_S
    while True:
        sent = action.send_goal_async(GoToFloor.Goal(floor=floor))
        assert probe.spin_until(sent.done, START_TIMEOUT_S), 'no goal response'
        future = sent.result().get_result_async()
        assert probe.spin_until(future.done, result_timeout), f'no result for {floor!r}'
        result = future.result().result
        if result.message not in (CLOCK_NOT_RUNNING, NOT_MEASURED_YET) \
                or time.monotonic() > deadline:
            return result
        probe.spin_for(0.1)
