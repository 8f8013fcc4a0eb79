"""Open-RMF over DDS: the test plays a fleet adapter against the real node (issue 15, section 4).

One node (``rmf_lift_name`` 'lift_1', the config YAML's building, use_sim_time) serves the
tests of this module in order, under the test's sim clock (sim_clock.py: ticked in lockstep
with ~/reference, so a second of the protocol is a second of the node clock and the run is as
fast as both processes keep up). The test's RMF side (:class:`Fleet`) is what RMF's Jazzy
sources do (the team's note, shared/notes/rmf-lift.md): the supervisor's publisher of
/lift_requests (reliable, transient local, depth 100), fleet adapters that send
REQUEST_AGV_MODE with DOOR_OPEN, re-sent every second and on every LiftState, that count
the lift as arrived on the four-part condition and end with one END_SESSION; and the
supervisor's END_SESSION with the lift's session '' on every LiftState while no fleet holds
the lift. Before the node starts, the supervisor's history holds a stale request.

Every check is exact, against the node's own stamped events: the announced motions
(~/journey, rebuilt with the library) and the door transitions on ~/car_state, each stamped
with its exact instant on the node clock. The last test judges every LiftState against the
car at its ``lift_time``, each change's latency (``lift_time`` minus the change's instant),
the period while idle, and every set-point against the door.
"""

from support.car_client import CarClient, segment
from support.nodes import report
from support.load_clients import stamp_ns
from lift_kinematics.car.announcement import KIND_NAMES
from lift_kinematics_interfaces.srv import PlanJourney
import pytest
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rmf_lift_msgs.msg import LiftRequest, LiftState
from support.sim_clock import NS, SimClock
from std_srvs.srv import SetBool, Trigger
from support.car_client import floor_at, height, NAMES, nearest, CAR_RATINGS
from support.car_client import door_log, DOOR_NAMES as DOORS
from support.constants import NOTE_HASHES

LIFT = 'lift_1'
ROBOT = 'tinyRobot/tinyRobot1'  # "<fleet name>/<robot name>"
OTHER = 'deliveryRobot/deliveryRobot1'
OPEN_NS, CLOSE_NS = 1_000_000_000, 1_500_000_000  # the door's times (s) in ns
# The sim clock steps 50 ms, one tick of a 20 Hz stream each: the node's car-state check
# (CAR_STATE_CHECK_NS, 50 ms) runs at every tick, so the latency bound is the node's, and the
# file's wall time is a fifth of a 100 Hz stream's (each tick is a round trip of both
# processes). Quick ratings (as test_car_node's) and doors keep the sim time short.
STEP_NS = 50_000_000
PARAMS = {'use_sim_time': True, 'rmf_lift_name': LIFT, 'publish_rate': NS / STEP_NS,
          **CAR_RATINGS, 'door_open_time': OPEN_NS / NS, 'door_close_time': CLOSE_NS / NS,
          'publish_joint_trajectory': False, 'publish_joint_states': False,
          'publish_velocity_command': False, 'publish_markers': False}
INITIAL = 'G'  # the config YAML's initial floor
LATENCY_NS = 50_000_000  # a LiftState within this of every change (issue 15)
PERIOD_NS = NS  # and at least once a second
# RMF's supervisor relays requests reliable, transient local, depth 100 (the note).
SUPERVISOR_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                            reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.TRANSIENT_LOCAL)
# What the supervisor subscribes with (reliable, volatile), deep enough to keep every state.
STATES_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
# LiftState.door_state of each door state of the car.
LIFT_DOORS = {'CLOSED': LiftState.DOOR_CLOSED, 'OPENING': LiftState.DOOR_MOVING,
              'CLOSING': LiftState.DOOR_MOVING, 'OPEN': LiftState.DOOR_OPEN}
TIMEOUT_S = 60.0  # s of sim time for any one wait
SETTLE_S = 1.0  # s (wall) for the messages of a tick on other topics to come


def lift_ns(state):
    """Return a LiftState's ``lift_time`` in ns."""
    return stamp_ns(state.lift_time)


class Adapter:
    """One robot's fleet adapter: its request, re-sent every second and on every LiftState."""

    def __init__(self, fleet, session_id, lift_name=LIFT):
        """Ask nothing yet."""
        self.fleet, self.session_id, self.lift_name = fleet, session_id, lift_name
        self.floor = ''  # the floor it asks for; '' while it asks for nothing
        self.last_ns = 0  # when it last sent (sim ns)
        self.sends = 0

    def ask(self, floor):
        """Ask for ``floor`` (REQUEST_AGV_MODE, DOOR_OPEN) from now on; send it now."""
        self.floor = floor
        self.send()

    def send(self):
        """Send the request (again)."""
        self.fleet.publish(self.lift_name, self.session_id, LiftRequest.REQUEST_AGV_MODE,
                           self.floor, LiftRequest.DOOR_OPEN)
        self.last_ns, self.sends = self.fleet.now(), self.sends + 1

    def quiet(self):
        """Stop asking (a robot that gave up: no END_SESSION)."""
        self.floor = ''

    def end(self):
        """Send REQUEST_END_SESSION, once, and stop asking."""
        self.floor = ''
        self.fleet.publish(self.lift_name, self.session_id, LiftRequest.REQUEST_END_SESSION,
                           '', LiftRequest.DOOR_CLOSED)

    def arrived(self, state=None):
        """Return the adapter's four-part condition on ``state`` (default the latest)."""
        if state is None and not self.fleet.states:
            return False
        state = state or self.fleet.states[-1]
        return (state.lift_name, state.current_floor, state.door_state, state.session_id) == (
            self.lift_name, self.floor, LiftState.DOOR_OPEN, self.session_id)


class Fleet:
    """The test's Open-RMF side: the supervisor, the adapters, the sim clock and the car."""

    def __init__(self, probe, node, supervisor):
        """Subscribe to /lift_states, then start the node's clock (CarClient)."""
        self.probe, self.node, self.supervisor = probe, node, supervisor
        self.states = []  # every LiftState, in order
        self.adapters = []
        self.spam = 0  # the supervisor's END_SESSION '' sent
        self.idle = None  # (begin, end) ns of a stretch with nothing asked
        self.held = None  # the adapter of a session one test leaves to the next
        self.subscription = probe.node.create_subscription(
            LiftState, '/lift_states', self._on_state, STATES_QOS)
        assert probe.spin_until(lambda: self.subscription.get_publisher_count() > 0)
        self.clock = SimClock(probe, STEP_NS)
        self.car = CarClient(probe, node, self.clock)

    def now(self):
        """Return the sim clock's time (ns)."""
        return self.clock.published[-1] if self.clock.published else 0

    def publish(self, lift_name, session_id, request_type, floor, door_state):
        """Publish a LiftRequest as the supervisor relays it."""
        message = LiftRequest(lift_name=lift_name, session_id=session_id,
                              request_type=request_type, destination_floor=floor,
                              door_state=door_state)
        message.request_time.sec, message.request_time.nanosec = divmod(self.now(), NS)
        self.supervisor.publish(message)

    def adapter(self, session_id, lift_name=LIFT):
        """Return a new :class:`Adapter` of ``session_id``."""
        adapter = Adapter(self, session_id, lift_name)
        self.adapters.append(adapter)
        return adapter

    def _on_state(self, state):
        """Keep a LiftState; every adapter that asks re-sends; the supervisor's END_SESSION."""
        self.states.append(state)
        asking = [adapter for adapter in self.adapters if adapter.floor]
        for adapter in asking:
            adapter.send()
        if not asking and state.session_id == '':
            self.publish(LIFT, state.session_id, LiftRequest.REQUEST_END_SESSION, '',
                         LiftRequest.DOOR_CLOSED)
            self.spam += 1

    def advance_until(self, predicate, timeout_s=TIMEOUT_S):
        """Tick the clock on until ``predicate()``; adapters re-send every second of it."""
        def tick():
            now_ns = self.now()
            for adapter in self.adapters:
                if adapter.floor and now_ns - adapter.last_ns >= NS:
                    adapter.send()
            return predicate()
        self.clock.advance_until(tick, self.car.references, timeout_s)
        self._settle()

    def _settle(self):
        """Wait for the car states said with the latest LiftState (other topics come apart).

        A door transition is said on ~/car_state before the LiftState of its tick; one a
        request starts, after the request's LiftState, at the next tick: tick on for it.
        """
        def agree():
            return LIFT_DOORS[DOORS[self.car.states.messages[-1].door_state]] == \
                self.states[-1].door_state
        for _ in range(3):
            if self.probe.spin_until(agree, SETTLE_S):
                return
            self.clock.tick(self.now() + STEP_NS)
            self.clock.wait_stamped(self.car.references)
        raise AssertionError('~/car_state does not say the door /lift_states says')

    def advance(self, seconds):
        """Let ``seconds`` s of sim time pass (adapters re-sending)."""
        end_ns = self.now() + round(seconds * NS)
        return self.advance_until(lambda: self.now() >= end_ns, seconds + 1.0)

    def since(self, t_ns):
        """Return the LiftStates with ``lift_time`` >= ``t_ns``."""
        return [state for state in self.states if lift_ns(state) >= t_ns]

    def first(self, t_ns, predicate):
        """Return the first LiftState at or after ``t_ns`` for which ``predicate`` holds."""
        found = next((state for state in self.since(t_ns) if predicate(state)), None)
        assert found is not None, f'no such LiftState from {t_ns} ns on'
        return found

    def doors(self, t_ns=0):
        """Return [(instant ns, door state)] of the door transitions at or after ``t_ns``."""
        return [(t, state) for t, state in door_log(self.car) if t >= t_ns]

    def journeys(self, t_ns=0):
        """Return the announced motions stamped at or after ``t_ns``."""
        return [j for j in self.car.journeys.messages if stamp_ns(j.header.stamp) >= t_ns]

    def wait_closed(self):
        """Tick on until the door is CLOSED."""
        self.advance_until(lambda: self.states[-1].door_state == LiftState.DOOR_CLOSED)

    def close(self):
        """Destroy the subscription and the clock's publisher."""
        self.probe.node.destroy_subscription(self.subscription)
        self.clock.close()


@pytest.fixture(scope='module')
def fleet(ros_probe, start_lift_node):
    """Yield the Fleet of a node started after the supervisor published a stale request."""
    supervisor = ros_probe.node.create_publisher(LiftRequest, '/lift_requests',
                                                 SUPERVISOR_QOS)
    stale = LiftRequest(lift_name=LIFT, session_id=ROBOT,
                        request_type=LiftRequest.REQUEST_AGV_MODE, destination_floor='5',
                        door_state=LiftRequest.DOOR_OPEN)
    supervisor.publish(stale)  # before the node starts: in the history, transient local
    node = start_lift_node('lift_kinematics', namespace='/test_rmf', params=PARAMS)
    fleet = Fleet(ros_probe, node, supervisor)
    yield fleet
    fleet.close()
    ros_probe.node.destroy_publisher(supervisor)


def test_type_hashes_and_qos_as_discovered(fleet):
    """The node's /lift_states and /lift_requests over DDS: RMF's types, hashes and QoS."""
    probe = fleet.probe

    def endpoints(infos):
        return [(i.topic_type, str(i.topic_type_hash), i.qos_profile.reliability,
                 i.qos_profile.durability) for i in infos()
                if (i.node_namespace, i.node_name) == ('/test_rmf', 'lift_kinematics')]

    publishers = lambda: probe.node.get_publishers_info_by_topic('/lift_states')  # noqa: E731
    readers = lambda: probe.node.get_subscriptions_info_by_topic('/lift_requests')  # noqa
    assert probe.spin_until(lambda: endpoints(publishers) and endpoints(readers))
    assert endpoints(publishers) == [('rmf_lift_msgs/msg/LiftState', NOTE_HASHES['LiftState'],
                                      ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE)]
    # Volatile on purpose: the supervisor's transient-local history is not for a new lift.
    assert endpoints(readers) == [('rmf_lift_msgs/msg/LiftRequest',
                                   NOTE_HASHES['LiftRequest'], ReliabilityPolicy.RELIABLE,
                                   DurabilityPolicy.VOLATILE)]


def test_a_stale_request_is_not_served(fleet):
    """The history's request reaches a late transient-local reader, never the node."""
    late = fleet.probe.subscribe(LiftRequest, '/lift_requests', SUPERVISOR_QOS)
    fleet.probe.wait_for_publisher(late)
    assert [(m.session_id, m.destination_floor) for m in late.messages[:1]] == [(ROBOT, '5')]
    late.close()
    begin = fleet.now()
    fleet.advance(3.0)
    fleet.idle = (begin, fleet.now())
    free = (LIFT, NAMES, INITIAL, '', LiftState.DOOR_CLOSED, LiftState.MOTION_STOPPED,
            [LiftState.MODE_HUMAN, LiftState.MODE_AGV], LiftState.MODE_HUMAN, '')
    assert len(fleet.states) >= 4
    for state in fleet.states:
        assert (state.lift_name, list(state.available_floors), state.current_floor,
                state.destination_floor, state.door_state, state.motion_state,
                list(state.available_modes), state.current_mode, state.session_id) == free
    assert fleet.journeys() == [] and fleet.doors() == []
    assert fleet.spam == len(fleet.states)  # END_SESSION '' on each: it changed nothing


def test_a_fleet_adapters_session(fleet):
    """Boarding floor with the door open, re-sent; arrived; the target floor; END_SESSION."""
    car, robot = fleet.car, fleet.adapter(ROBOT)
    asked = fleet.now()
    robot.ask('1')  # the holder of the stale request, re-sending: served within a second
    fleet.advance_until(robot.arrived)
    granted = fleet.first(asked, lambda s: s.session_id == ROBOT)
    (boarding,) = fleet.journeys(asked)
    assert lift_ns(granted) == stamp_ns(boarding.header.stamp) and \
        lift_ns(granted) - asked < NS
    assert (KIND_NAMES[boarding.kind], boarding.goal_floor, boarding.start_position,
            boarding.start_velocity, boarding.target_position) == ('goal', '1', height(INITIAL),
                                                                   0.0, height('1'))
    arrival = segment(boarding).end_ns()
    assert fleet.doors(asked) == [(arrival, 'OPENING'), (arrival + OPEN_NS, 'OPEN')]
    arrived = fleet.first(asked, robot.arrived)
    assert 0 <= lift_ns(arrived) - (arrival + OPEN_NS) <= LATENCY_NS
    assert (arrived.destination_floor, arrived.current_mode, arrived.motion_state) == (
        '1', LiftState.MODE_AGV, LiftState.MOTION_STOPPED)
    assert car.last().position == height('1')
    # Re-sent on every LiftState and every second: it changed nothing (one motion, no flicker).
    assert robot.sends >= len(fleet.since(asked))
    # The action, a started journey and ~/door are refused while the session holds the lift;
    # the car is not disturbed (the door's transitions and the motions are checked below).
    held = f'the lift is held by RMF session {ROBOT!r}'
    goal = car.send('3')
    status = car.wait_result(goal)
    assert (status.result.success, status.result.message) == (False, held)
    probe, node = fleet.probe, fleet.node
    journey = probe.call(probe.plan_client(node.topic('plan_journey')),
                         PlanJourney.Request(distance=3.5, start=True))
    assert (journey.success, journey.message) == (False, held)
    door = probe.call(probe.client(SetBool, node.topic('door')), SetBool.Request(data=False))
    assert (door.success, door.message) == (False, f'door refused: {held}')
    # The target floor, from the same session: the door closes, the car goes, it opens.
    target_asked = fleet.now()
    robot.ask('3')
    fleet.advance_until(robot.arrived)
    to_target = fleet.first(target_asked, lambda s: s.destination_floor == '3')
    closing = lift_ns(to_target)
    (ride,) = fleet.journeys(target_asked)
    assert stamp_ns(ride.header.stamp) == closing + CLOSE_NS  # moves the instant it is CLOSED
    assert (KIND_NAMES[ride.kind], ride.goal_floor, ride.start_position, ride.target_position) \
        == ('goal', '3', height('1'), height('3'))
    arrival = segment(ride).end_ns()
    assert fleet.doors(target_asked) == [
        (closing, 'CLOSING'), (closing + CLOSE_NS, 'CLOSED'), (arrival, 'OPENING'),
        (arrival + OPEN_NS, 'OPEN')]
    assert car.last().position == height('3')
    # The robot has left: END_SESSION once; the phase ends on session_id ''.
    robot.end()
    ending = fleet.now()
    fleet.advance_until(lambda: fleet.states[-1].session_id != ROBOT)
    ended = fleet.first(ending, lambda s: s.session_id != ROBOT)
    assert (ended.session_id, ended.current_mode, ended.destination_floor, ended.door_state) \
        == ('', LiftState.MODE_HUMAN, '', LiftState.DOOR_MOVING)
    fleet.wait_closed()
    assert fleet.doors(lift_ns(ended)) == [(lift_ns(ended), 'CLOSING'),
                                           (lift_ns(ended) + CLOSE_NS, 'CLOSED')]
    assert len(fleet.journeys(asked)) == 2


def test_requests_the_lift_does_not_serve(fleet):
    """Another lift's name, an unknown floor (logged once): nothing granted, nothing moves."""
    begin = fleet.now()
    elsewhere = fleet.adapter(OTHER, lift_name='lift_2')
    elsewhere.ask('1')
    lost = fleet.adapter(OTHER)
    lost.ask('13')
    fleet.advance(2.0)
    elsewhere.quiet()
    lost.quiet()
    assert lost.sends >= 3 and elsewhere.sends >= 3
    for state in fleet.since(begin):
        assert (state.session_id, state.destination_floor, state.current_floor,
                state.door_state) == ('', '', '3', LiftState.DOOR_CLOSED)
    assert fleet.journeys(begin) == [] and fleet.doors(begin + 1) == []  # (CLOSED at begin)
    said = f"RMF: session {OTHER!r}: unknown floor '13': ignored"
    assert fleet.probe.spin_until(lambda: said in fleet.node.stderr(), 5.0)
    assert fleet.node.stderr().count(said) == 1


def test_competing_sessions(fleet):
    """A second session is served only after the first ends: the first request after it."""
    first, second = fleet.adapter(ROBOT), fleet.adapter(OTHER)
    begin = fleet.now()
    first.ask('2')
    fleet.advance_until(lambda: fleet.states[-1].session_id == ROBOT)
    second.ask('4')  # re-sent every second and on every LiftState while the lift is held
    waiting = fleet.now()
    fleet.advance_until(first.arrived)
    assert {state.session_id for state in fleet.since(waiting)} == {ROBOT}
    assert [j.goal_floor for j in fleet.journeys(begin)] == ['2']
    first.end()
    fleet.advance_until(second.arrived)
    released = fleet.first(waiting, lambda s: s.session_id != ROBOT)
    granted = fleet.first(waiting, lambda s: s.session_id == OTHER)
    assert released.session_id == '' and lift_ns(released) <= lift_ns(granted)
    ride = fleet.journeys(begin)[-1]
    # Taken while the door closed after the release: the car moves the instant it is CLOSED.
    assert (ride.goal_floor, ride.start_position, stamp_ns(ride.header.stamp)) == (
        '4', height('2'), lift_ns(released) + CLOSE_NS)
    assert fleet.doors(lift_ns(released))[:2] == [
        (lift_ns(released), 'CLOSING'), (lift_ns(released) + CLOSE_NS, 'CLOSED')]
    assert fleet.car.last().position == height('4')
    second.end()
    fleet.advance_until(lambda: fleet.states[-1].session_id == '')
    fleet.wait_closed()


def test_a_retarget_by_the_holder(fleet):
    """The holder asks for another floor while the car moves: re-planned from its state."""
    robot, begin = fleet.adapter(ROBOT), fleet.now()
    robot.ask('10')
    fleet.advance_until(lambda: fleet.car.last().position >= 20.0)
    asked = fleet.now()
    robot.ask('7')
    fleet.advance_until(robot.arrived)
    going, retarget = fleet.journeys(begin)
    at = stamp_ns(retarget.header.stamp)
    state = segment(going).state(at)
    assert (KIND_NAMES[retarget.kind], retarget.goal_floor, retarget.target_position) == (
        'retarget', '7', height('7'))
    assert (retarget.start_position, retarget.start_velocity, retarget.start_acceleration) \
        == (state.position, state.velocity, state.acceleration)
    assert state.velocity > 0.0
    assert lift_ns(fleet.first(asked, lambda s: s.destination_floor == '7')) == at
    arrival = segment(retarget).end_ns()
    assert fleet.doors(begin + 1) == [(arrival, 'OPENING'), (arrival + OPEN_NS, 'OPEN')]
    assert fleet.car.last().position == height('7')
    fleet.held = robot  # the next test stops this session's car


def test_a_stop_in_a_session(fleet):
    """~/stop: MODE_EMERGENCY, re-sends ignored until ~/resume, then served from there."""
    robot, car, begin = fleet.held, fleet.car, fleet.now()
    robot.ask('10')
    fleet.advance_until(lambda: car.last().velocity > 1.0)
    response = car.stop()
    assert response.success and response.message.endswith(
        f'; RMF session {ROBOT!r} held until ~/resume'), response.message
    assert fleet.probe.spin_until(lambda: len(fleet.journeys(begin)) == 2)
    stop = fleet.journeys(begin)[-1]
    stopped = stamp_ns(stop.header.stamp)
    assert KIND_NAMES[stop.kind] == 'stop'
    emergency = fleet.first(begin, lambda s: s.current_mode == LiftState.MODE_EMERGENCY)
    assert lift_ns(emergency) == stopped
    rest_ns, rest = segment(stop).end_ns(), stop.target_position
    sends = robot.sends
    fleet.advance_until(lambda: fleet.now() >= rest_ns + 2 * NS)
    assert robot.sends - sends >= 2 and len(fleet.journeys(begin)) == 2  # ignored
    for state in fleet.since(stopped):  # serving nothing: no destination
        assert (state.current_mode, state.session_id, state.door_state,
                state.destination_floor) == (
            LiftState.MODE_EMERGENCY, ROBOT, LiftState.DOOR_CLOSED, '')
    assert car.last().position == rest and floor_at(rest) == ''  # between floors
    resume = fleet.probe.client(Trigger, fleet.node.topic('resume'))
    answer = fleet.probe.call(resume, Trigger.Request())
    assert (answer.success, answer.message) == (
        True, f'RMF session {ROBOT!r} resumed: its next request is served from where the car '
        'stands')
    resumed = fleet.now()
    fleet.advance_until(robot.arrived)
    after = fleet.journeys(resumed)
    assert [(KIND_NAMES[j.kind], j.goal_floor, j.start_position, j.start_velocity,
             j.target_position) for j in after] == [('goal', '10', rest, 0.0, height('10'))]
    assert fleet.states[-1].current_mode == LiftState.MODE_AGV
    robot.end()
    fleet.advance_until(lambda: fleet.states[-1].session_id == '')
    fleet.wait_closed()


def test_requests_are_served_in_the_order_sent(fleet):
    """Requests that come close together (queued at the node) are served in their order."""
    robot, begin = fleet.adapter(OTHER), fleet.now()
    floors = [NAMES[5 * k % 11] for k in range(60)]  # each another floor, never '10' (here)
    assert fleet.states[-1].current_floor == '10'
    for floor in floors:  # back to back: they queue up at the node
        robot.ask(floor)
    fleet.advance_until(robot.arrived)
    served = fleet.journeys(begin)
    assert [(KIND_NAMES[j.kind], j.goal_floor) for j in served] == [('goal', floors[0])] + [
        ('retarget', floor) for floor in floors[1:]]
    assert fleet.car.last().position == height(floors[-1])
    robot.end()
    fleet.advance_until(lambda: fleet.states[-1].session_id == '')
    fleet.wait_closed()


class Track:
    """What the node's stamped events say the car did: its motions and its door."""

    def __init__(self, fleet):
        """Rebuild every announced motion and take every door transition."""
        self.segments = [segment(j) for j in fleet.car.journeys.messages]
        self.doors = fleet.doors()

    def segment(self, t_ns):
        """Return the motion the car follows at ``t_ns``, or None before the first."""
        return self.segments_at(t_ns)[-1]

    def segments_at(self, t_ns):
        """Return the motion just before ``t_ns`` (or None), then each that begins at it."""
        before = [s for s in self.segments if s.start_ns < t_ns] or [None]
        return before[-1:] + [s for s in self.segments if s.start_ns == t_ns]

    def position(self, t_ns):
        """Return the reference position at ``t_ns`` (m)."""
        moving = self.segment(t_ns)
        return moving.reference(t_ns).position if moving else height(INITIAL)

    def door(self, t_ns):
        """Return the door's state at ``t_ns``."""
        return self.doors_at(t_ns)[-1]

    def doors_at(self, t_ns):
        """Return the door's state just before ``t_ns``, then after each transition at it."""
        before = [state for instant, state in self.doors if instant < t_ns] or ['CLOSED']
        return before[-1:] + [state for instant, state in self.doors if instant == t_ns]

    def lift(self, t_ns, moving=None, door=None):
        """Return (current_floor, door_state, motion_state) a LiftState says at ``t_ns``.

        ``moving``, ``door``: the car's motion (a Segment) and door state (by default the
        car's at ``t_ns``).
        """
        moving = moving or self.segment(t_ns)
        motion = LiftState.MOTION_STOPPED
        if moving and moving.moving(t_ns):
            r = moving.reference(t_ns)
            way = r.velocity or r.acceleration or moving.end_position - r.position
            motion = LiftState.MOTION_UP if way > 0 else LiftState.MOTION_DOWN
        position = moving.reference(t_ns).position if moving else height(INITIAL)
        return nearest(position), LIFT_DOORS[door or self.door(t_ns)], motion

    def lifts(self, t_ns):
        """Return the LiftStates (as :meth:`lift`) true at ``t_ns``, its events in order.

        Several events at one instant (requests served at a tick, the door opening at it)
        are said in some order: each state between them is true at that instant.
        """
        return {self.lift(t_ns, moving, door) for moving in self.segments_at(t_ns)
                for door in self.doors_at(t_ns)}

    def changes(self, references):
        """Return {kind: the instants (ns)} of every change a LiftState must say.

        Door transitions, motions starting and ending, and the nearest floor changing (the
        exact ns, found between two set-points by bisection of the rebuilt motion).
        """
        segments = self.segments
        floors = []
        for before, after in zip(references, references[1:]):
            new = nearest(after.position)
            if nearest(before.position) == new:
                continue
            low, high = stamp_ns(before.header.stamp), stamp_ns(after.header.stamp)
            while high - low > 1:  # the first ns at which the floor is the new one
                middle = (low + high) // 2
                low, high = (low, middle) if nearest(self.position(middle)) == new else (
                    middle, high)
            floors.append(high)
        return {'door': [t for t, _ in self.doors], 'start': [s.start_ns for s in segments],
                'arrival': [s.end_ns() for s, then in zip(segments, segments[1:] + [None])
                            if then is None or then.start_ns > s.end_ns()],
                'floor': floors}


def test_lift_states_follow_the_car(fleet, capsys):
    """Every LiftState is the car at its lift_time, within 50 ms of every change, >= 1 Hz.

    And no set-point moves while the door is not CLOSED: every one of them, one per tick.
    """
    track = Track(fleet)
    times = [lift_ns(state) for state in fleet.states]
    said = [(state.current_floor, state.door_state, state.motion_state)
            for state in fleet.states]
    for t_ns, lift in zip(times, said):
        assert lift in track.lifts(t_ns), t_ns
    gaps = [b - a for a, b in zip(times, times[1:])]
    assert min(gaps) >= 0 and max(gaps) <= PERIOD_NS
    begin, end = fleet.idle
    idle = [t for t in times if begin <= t < end]  # (at the end, the next request)
    rate = (len(idle) - 1) / ((idle[-1] - idle[0]) / NS)
    references = fleet.car.references.messages
    # Each change's latency: to the first LiftState from its instant on that says it.
    latencies = {kind: [next(t for t, lift in zip(times, said)
                             if t >= change and lift == track.lift(t)) - change
                        for change in changes]
                 for kind, changes in track.changes(references).items()}
    assert max(max(of_kind) for of_kind in latencies.values()) <= LATENCY_NS
    held, checked = None, 0
    for reference in references:
        t_ns = stamp_ns(reference.header.stamp)
        if track.door(t_ns) == 'CLOSED':
            held = None
            continue
        checked += 1
        held = reference.position if held is None else held
        assert (reference.jerk, reference.acceleration, reference.velocity,
                reference.position) == (0.0, 0.0, 0.0, held), t_ns
    first = stamp_ns(references[0].header.stamp)
    assert checked == sum(1 for t in fleet.clock.published
                          if t >= first and track.door(t) != 'CLOSED')
    worst = ', '.join(f'{len(of_kind)} {kind} {max(of_kind) / 1e6:.1f}'
                      for kind, of_kind in latencies.items())
    report(capsys, f'rmf node: {len(times)} lift states; idle {rate:.3f} Hz (node clock), '
           f'longest gap {max(gaps) / 1e6:.1f} ms; worst latency (ms) of {worst}; {checked} '
           'set-points with the door not closed, all at rest')
