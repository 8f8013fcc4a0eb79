"""A fresh recording made in process: a node's session as ``lift-kinematics record`` writes it.

No node is started. The car's controller (:mod:`lift_kinematics.car.controller`, the rules the
node runs) is driven on a hand-set clock, a tick every :data:`TICK_NS`, through :func:`_run`'s
steps: a journey, a re-home, a
goal that opens the door on arrival, a goal that waits for the door to close and is
re-targeted into a reversal, the door opened and closed by ``~/door``, a canceled goal, a
stopped goal, a journey after the stop. :class:`NodeMessages` turns what the controller says
into the messages the node publishes, field by field as :mod:`lift_kinematics.ros.node`'s
publisher and :mod:`lift_kinematics.ros.outputs` fill them (the same values, typed with
rosbags): ``~/journey`` and ``~/joint_trajectory`` when a motion starts, ``~/reference``,
``~/reference_velocity``, ``~/joint_states`` and ``~/velocity_command`` at each tick,
``~/car_state`` when the controller says it, and the zero ``~/velocity_command`` at shutdown.

Log times come from a model of the recorder (:func:`log_times`): one thread that takes one
message of each topic with messages waiting, in the order the recorder subscribed, per wait;
each message reaches it :data:`DELIVERY_NS` after it is published, and the thread stalls
(takes nothing) during :data:`STALLS`, as a loaded recorder does. So the bag has the bursts
real recordings have: values logged after the next set-point, set-points after their value.

The session is exact (the node's values to the bit, the stamps on its clock): check-bag must
pass it, and every change the mutation tests make is a change of what the node wrote.
"""

import functools
import random

from lift_kinematics.car.announcement import KIND_CODES
from lift_kinematics.car.controller import CarController, Listener
from lift_kinematics.car.door import CLOSED, CLOSING, Door, OPEN, OPENING
from lift_kinematics.car.ratings import four_jerk_fields
from lift_kinematics.car.rules import Car
from lift_kinematics.plan.journey import LiftLimits
from lift_kinematics.plan.knots import trajectory_knots
from lift_kinematics.plan.move import MotionState, plan_stop
from lift_kinematics.ros import topics
import numpy as np
from support.bag_records import Record, STORE, time_msg
from support.constants import CONFIG_BUILDING, CONFIG_VALUES

NODE = topics.DEFAULT_NODE
JOINT = topics.DEFAULT_JOINT_NAME
FRAME = CONFIG_VALUES['frame_id']
TICK_NS = 40_000_000  # a 25 Hz stream
START_NS = 1_800_000_000 * 1_000_000_000  # the node clock at its first tick (a wall clock)
RATINGS = LiftLimits(max_velocity=5.0, max_acceleration=4.0, max_jerk=16.0)
# The four-jerk session's ratings (issue 24): a gentle start, j1 < j4 < j3 < j2, and a
# deceleration limit below the acceleration limit.
FOUR_JERK_RATINGS = LiftLimits(max_velocity=5.0, max_acceleration=4.0, max_jerk=16.0,
                               jerk_start=6.0, jerk_end_accel=16.0, jerk_start_decel=12.0,
                               jerk_stop=9.0, max_deceleration=3.0)
DOOR_OPEN_S, DOOR_CLOSE_S = 0.3, 0.4
# The recorder: delivery after publishing, its cost per message taken, a node's messages of
# one callback apart, and stalls (s after START_NS, length in s) in which it takes nothing:
# two begin between a tick's set-point and its value (the value is then logged after the
# next set-point), two between ticks.
DELIVERY_NS = 200_000
TAKE_NS = 25_000
PUBLISH_STEP_NS = 40_000
STALLS = ((1.04023, 0.045), (4.21, 0.015), (7.76023, 0.085), (10.31, 0.025),
          (13.52023, 0.045))
# The recorder's subscriptions, in the order it creates them (lift_kinematics.bags.record).
SUBSCRIPTION_ORDER = tuple(f'{NODE}/{kind}' for kind in topics.TOPIC_TYPES)
# A recorder on another host under loss (network_delivery): the streams it takes apart.
STREAMS = ('reference', 'reference_velocity', 'velocity_command', 'joint_states')
HISTORY = 10  # the node's writer history of each stream (REFERENCE_QOS)
LOSS = 0.04  # share of a topic's messages whose datagram is lost
# s: how long a repair takes (uniform): the 25 Hz session's history holds 0.4 s, so the
# longer repairs lose messages for good, and the gaps they leave stay shorter than check-bag's
# --max-gap (0.5 s beyond the period; a longer one fails as a gap, "set-points missing").
REPAIR_S = (0.3, 0.85)
_MOTION_STATES = {0: 0, 1: 1, -1: 2}  # CarStatus.direction -> CarState.motion_state
_DOOR_CODES = {CLOSED: 0, OPENING: 1, OPEN: 2, CLOSING: 3}


def timed_door_fields(car_state_type):
    """Return the power door's CarState fields (issue 26) as a timed door says them: all 0.

    Only those ``car_state_type`` (a rosbags message class) has: an older type has none.
    """
    return {name: 0.0 for name in car_state_type.__dataclass_fields__
            if name.startswith('door_') and name != 'door_state'}


def _header(stamp_ns, frame_id=FRAME):
    return STORE.types['std_msgs/msg/Header'](stamp=time_msg(stamp_ns), frame_id=frame_id)


def _array(*values):
    return np.array(values, dtype=np.float64)


class NodeMessages(Listener):
    """The node's messages for what the controller says: [(publish ns, topic, type, message)].

    :param clock: returns the node clock's now (ns): when a message goes out
    """

    def __init__(self, clock):
        self.clock = clock
        self.published = []
        self._callback = (None, 0)  # the clock at the latest message, and how many then

    def _publish(self, kind, message):
        now_ns = self.clock()
        last_ns, count = self._callback
        count = count + 1 if now_ns == last_ns else 0  # one callback's messages, in order
        self._callback = (now_ns, count)
        self.published.append((now_ns + count * PUBLISH_STEP_NS, f'{NODE}/{kind}',
                               topics.TOPIC_TYPES[kind], message))

    def motion_started(self, segment, a):
        types = STORE.types
        self._publish('journey', types[topics.JOURNEY_TYPE](
            header=_header(a.start_ns), journey_id=a.motion_id, kind=KIND_CODES[a.kind],
            goal_floor=a.goal_floor, start_position=a.start.position,
            start_velocity=a.start.velocity, start_acceleration=a.start.acceleration,
            target_position=a.target, distance=a.distance, max_velocity=a.limits.max_velocity,
            max_acceleration=a.limits.max_acceleration, max_jerk=a.limits.max_jerk,
            condition=a.condition, journey_time=a.duration, peak_velocity=a.peak_velocity,
            peak_acceleration=a.peak_acceleration, switch_times=_array(*a.switch_times),
            **four_jerk_fields(a.limits)))
        knots = trajectory_knots(segment.motion)
        if len(knots.time_ns) > 1:
            point = types['trajectory_msgs/msg/JointTrajectoryPoint']
            self._publish('joint_trajectory', types[topics.TRAJECTORY_TYPE](
                header=_header(a.start_ns), joint_names=[JOINT], points=[
                    point(positions=_array(p), velocities=_array(v), accelerations=_array(acc),
                          effort=_array(), time_from_start=time_msg(
                              t, 'builtin_interfaces/msg/Duration'))
                    for t, p, v, acc in zip(knots.time_ns.tolist(), knots.position.tolist(),
                                            knots.velocity.tolist(),
                                            knots.acceleration.tolist())]))

    def reference(self, r, now_ns, door):
        types = STORE.types
        self._publish('reference', types[topics.REFERENCE_TYPE](
            header=_header(now_ns), journey_id=r.motion_id,
            time_from_start=time_msg(r.time_ns, 'builtin_interfaces/msg/Duration'),
            jerk=r.jerk, acceleration=r.acceleration, velocity=r.velocity,
            distance=r.distance, position=r.position))
        self._publish('reference_velocity', types[topics.VELOCITY_TYPE](data=r.velocity))
        self._publish('joint_states', types[topics.JOINT_STATE_TYPE](
            header=_header(now_ns, ''), name=[JOINT], position=_array(r.position),
            velocity=_array(r.velocity), effort=_array()))
        self.command(r.velocity)

    def command(self, velocity):
        """Publish a ~/velocity_command of ``velocity`` (m/s)."""
        types = STORE.types
        layout = types['std_msgs/msg/MultiArrayLayout'](dim=[], data_offset=0)
        self._publish('velocity_command', types[topics.COMMAND_TYPE](
            layout=layout, data=_array(velocity)))

    def car_state(self, status, now_ns):
        self._publish('car_state', STORE.types[topics.CAR_STATE_TYPE](
            header=_header(now_ns), current_floor=status.current_floor,
            destination_floor=status.destination_floor,
            next_stoppable_floor=status.next_stoppable_floor,
            motion_state=_MOTION_STATES[status.direction], position=status.position,
            velocity=status.velocity, door_state=_DOOR_CODES[status.door], fault=status.fault,
            **timed_door_fields(STORE.types[topics.CAR_STATE_TYPE])))


class Session:
    """The controller of a car of the shipped building, its clock and the node's messages."""

    def __init__(self, ratings=RATINGS, timer=None):
        """:param timer: a :class:`LoadedTimer`, or None: every tick at its grid instant."""
        self.now = START_NS
        self.messages = NodeMessages(lambda: self.now)
        self.car = Car(CONFIG_BUILDING, ratings, 0.0,
                       door=Door(DOOR_OPEN_S, DOOR_CLOSE_S, START_NS))
        self.controller = CarController(self.car, lambda: self.now, self.messages, 0.01,
                                        100_000)
        self.tick_ns = START_NS  # the grid instant of the next tick
        self.timer = timer
        self.fired_ns = 0  # the clock at the latest tick that fired

    def tick(self, count=1):
        """Run ``count`` ticks of the stream (the clock at each tick's instant).

        With a :class:`LoadedTimer`, each grid instant's tick comes late or is skipped.
        """
        for _ in range(count):
            late_ns = 0 if self.timer is None else self.timer.lateness_ns()
            if late_ns is not None:
                self.now = self.fired_ns = self.tick_ns + late_ns
                self.controller.tick()
            self.tick_ns += TICK_NS

    def at(self, offset_ns):
        """Set the clock ``offset_ns`` after the latest tick: a request between two ticks.

        After a late tick, ``offset_ns`` (< TICK_NS) is scaled into what remains of its period,
        so that the request still comes before the next tick.
        """
        base = max(self.fired_ns, self.tick_ns - TICK_NS)
        self.now = base + offset_ns * (self.tick_ns - base) // TICK_NS

    def until(self, done, then=0):
        """Tick until ``done()`` holds at a tick, then ``then`` ticks more."""
        for _ in range(10_000):
            self.tick()
            if done():
                self.tick(then)
                return
        raise AssertionError('the session did not get there')

    def resting(self):
        """Whether the car rests (its reference ended, no goal waits for the door)."""
        return not self.car.moving(self.now) and self.car._pending is None

    def door(self):
        return self.car.door.state(self.now)

    def speed(self):
        return abs(self.car.reference(self.now).velocity)


class LoadedTimer:
    """The stream's timer on a loaded node: on its grid, each tick late or skipped (seeded).

    rcl's timer keeps its next call on the grid of its period; a tick whose callback runs
    more than a period late skips the grid instants it missed (seen: a node under three CPU
    burners on two cores streamed at 75 Hz of its 100 Hz). Here each grid instant's tick
    is skipped with probability ``skip``, else comes late by up to ``late`` periods
    (uniform).
    """

    def __init__(self, seed, skip, late):
        self._random = random.Random(seed)
        self.skip, self.late = skip, late
        self.fired = []  # per grid instant so far, whether its tick fired

    def lateness_ns(self):
        """Return how late the next grid instant's tick comes (ns), None if it is skipped."""
        self.fired.append(self._random.random() >= self.skip)
        return round(self._random.random() * self.late * TICK_NS) if self.fired[-1] else None


def skipped_ticks(timer):
    """Return how many ticks the session's :class:`LoadedTimer` ``(seed, skip, late)`` skipped.

    Only those between its first and its last tick that fired (a bag shows no other).
    """
    fired = _session(RATINGS, timer).timer.fired
    first, last = fired.index(True), len(fired) - 1 - fired[::-1].index(True)
    return fired[first:last + 1].count(False)


def _run(session):
    """Drive the session's steps on ``session`` (see the module docstring)."""
    s, c = session, session.controller
    s.tick(10)
    s.at(3_000_000)
    c.plan_journey(2.5, start=True)  # 1 JOURNEY, from G
    s.until(s.resting, 5)
    s.at(7_000_000)
    assert not c.set_parameters({'start_position': 4.5})  # a re-home to floor 1
    s.tick(8)
    s.at(11_000_000)
    c.accept_goal('up', '2', open_door=True)  # 2 GOAL; the door opens on arrival
    s.until(lambda: s.door() == OPEN, 4)
    s.at(5_000_000)
    c.accept_goal('down', 'B1')  # 3 GOAL, once the door has closed
    s.until(lambda: s.car.moving(s.now) and s.speed() >= 1.5)
    s.at(9_000_000)
    c.accept_goal('back', '3')  # 4 RETARGET: a reversal
    s.until(s.resting, 3)
    s.at(2_000_000)
    c.set_door(True)  # ~/door
    s.until(lambda: s.door() == OPEN, 3)
    s.at(13_000_000)
    c.set_door(False)
    s.until(lambda: s.door() == CLOSED, 3)
    s.at(6_000_000)
    c.accept_goal('canceled', 'G')  # 5 GOAL
    s.until(lambda: s.speed() >= 2.0)
    s.at(1_000_000)
    c.cancel_goal('canceled')  # 6 CANCEL, to the next stoppable floor
    s.until(s.resting, 3)
    s.at(17_000_000)
    c.accept_goal('stopped', '5')  # 7 GOAL
    s.until(lambda: s.speed() >= 2.0)
    s.at(4_000_000)
    c.stop()  # 8 STOP
    s.until(s.resting, 4)
    s.at(8_000_000)
    c.plan_journey(-1.0, start=True)  # 9 JOURNEY, from where the stop left the car
    s.until(s.resting, 10)
    s.at(3_000_000)  # the node shuts down
    s.messages.command(0.0)


def log_times(published):
    """Return the recorder's log time (ns) of each of ``published`` (see the module docstring).

    :param published: [(publish ns, topic, ...)] in publishing order
    """
    arrivals = {topic: [] for topic in SUBSCRIPTION_ORDER}
    for index, (publish_ns, topic, *_) in enumerate(published):
        arrivals[topic].append((publish_ns + DELIVERY_NS, index))
    stalls = [(START_NS + round(at * 1e9), START_NS + round((at + length) * 1e9))
              for at, length in STALLS]
    logged = [0] * len(published)
    heads = dict.fromkeys(SUBSCRIPTION_ORDER, 0)
    t = min(queue[0][0] for queue in arrivals.values() if queue)
    while any(heads[topic] < len(queue) for topic, queue in arrivals.items()):
        t = max([t] + [end for begin, end in stalls if begin <= t < end])
        ready = [topic for topic in SUBSCRIPTION_ORDER if heads[topic] < len(arrivals[topic])
                 and arrivals[topic][heads[topic]][0] <= t]
        if not ready:
            t = min(queue[heads[topic]][0] for topic, queue in arrivals.items()
                    if heads[topic] < len(queue))
            continue
        for topic in ready:  # one message of each ready subscription per wait
            t = max([t] + [end for begin, end in stalls if begin <= t < end])
            logged[arrivals[topic][heads[topic]][1]] = t
            heads[topic] += 1
            t += TAKE_NS
    return logged


def network_delivery(records, seed):
    """Return ``records`` as a recorder on another host logs them under loss, and the lost.

    Each stream topic (``~/reference``, ``~/reference_velocity``, ``~/velocity_command``,
    ``~/joint_states``) is a reliable DDS writer with a history of :data:`HISTORY` of its own,
    so a lost datagram (a share :data:`LOSS` of each topic's) stalls that topic alone until its
    repair (:data:`REPAIR_S`), the messages published meanwhile then come at once, and those
    pushed out of the writer's history before the repair are lost for good. Every topic keeps
    its order.

    :return: (the records logged, in log-time order; the records lost)
    """
    rng = random.Random(seed)
    out, lost = [], []
    for kind in STREAMS:
        indices = [i for i, record in enumerate(records) if _kind(record) == kind]
        stall_end, queued = -1, []
        for i in indices:
            record = records[i]
            if record.log_ns >= stall_end:
                out += [records[j].at(stall_end) for j in queued[-HISTORY:]]
                lost += queued[:-HISTORY]
                queued = []
                if rng.random() < LOSS:  # this datagram is lost: the topic stalls
                    stall_end = record.log_ns + round(rng.uniform(*REPAIR_S) * 1e9)
                    queued.append(i)
                    continue
                out.append(record)
            else:
                queued.append(i)
        out += [records[j].at(stall_end) for j in queued[-HISTORY:]]
        lost += queued[:-HISTORY]
    taken = {id(r) for r in out}
    rest = [r for r in records if _kind(r) not in STREAMS]
    assert not taken & {id(r) for r in rest}
    return sorted(out + rest, key=lambda r: r.log_ns), [records[i] for i in lost]


def _kind(record):
    return record.topic.rsplit('/', 1)[1]


def four_jerks_move():
    """Whether the library plans four jerks from a moving state (plan_stop), as the car needs.

    Until it does (branch jmove, issue 24), the car refuses every four-jerk motion, and the
    four-jerk session cannot be made: its tests skip, saying so.
    """
    try:
        plan_stop(MotionState(0.0, 1.0, 0.5), FOUR_JERK_RATINGS)
    except ValueError:
        return False
    return True


WAITS_FOR_JMOVE = ('the library plans four jerks rest to rest only: plan_stop and plan_move '
                   'from a moving state (branch jmove) are what a four-jerk car needs')


@functools.lru_cache(maxsize=None)
def _session(ratings, timer=None):
    session = Session(ratings, None if timer is None else LoadedTimer(*timer))
    _run(session)
    return session


def session_records(ratings=RATINGS, timer=None):
    """Return the session's records (:class:`~support.bag_records.Record`) in log-time order.

    :param ratings: the car's (:data:`FOUR_JERK_RATINGS`: the session with four jerks)
    :param timer: None, or (seed, skip, late): the session of a loaded node
        (:class:`LoadedTimer`)
    """
    published = _session(ratings, timer).messages.published
    records = [Record(topic, msgtype, log_ns, message)
               for (_, topic, msgtype, message), log_ns in zip(published, log_times(published))]
    return sorted(records, key=lambda r: r.log_ns)
