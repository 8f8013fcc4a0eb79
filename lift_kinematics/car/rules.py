"""The lift car: the motion its reference follows and the rules of goals, stops and journeys.

ROS-free and not thread-safe (:class:`lift_kinematics.car.controller.CarController` serialises
the calls); times are integer nanoseconds of the caller's clock, passed in, so the rules are
tested in process. The car
follows one *segment* at a time: a motion (a ``plan_journey`` journey, a goal's motion to a
floor, taken at rest or as a re-target, a cancel's motion to the next stoppable floor, or a
stop) from an exact start state at a start instant, held as a motion with absolute positions
(a :class:`~lift_kinematics.plan.motion.CarMotion`: a :class:`~lift_kinematics.Motion`, or a
:class:`~lift_kinematics.plan.placed.PlacedJourney`); what ``~/journey`` says of it is
:func:`lift_kinematics.car.announcement.announce`. Every new segment starts from the exact
state of the one it replaces at that instant, so position, velocity and acceleration are
continuous across every re-target.

Rules (each method's docstring has the detail):

- a journey (``~/plan_journey`` with start) starts only at rest and inside the shaft;
- a goal to a floor is refused (with the reason) for an unknown floor, limits above a rating,
  or limits the car's current state cannot keep; the floor the car rests at succeeds at once;
  a goal while the car moves preempts the goal (or journey) it is on and re-targets;
- no motion the car takes leaves the shaft (it stays within [lowest, highest floor height] at
  every instant, by its closed-form extent): a goal whose motion would is refused, saying
  where it would reach, and the car keeps what it was doing;
- a cancel takes the car to its next stoppable floor under the limits of the motion it is on;
- a stop is the shortest jerk-limited stop under, limit by limit, the larger of the ratings and
  the current motion's limits; at rest it does nothing.
"""

from dataclasses import dataclass, replace
from enum import IntEnum, StrEnum
import math
from typing import Any, cast, Hashable, Iterator, NamedTuple, Optional, Union

import numpy as np

from lift_kinematics.plan.arrival import arrival_times
from lift_kinematics.plan.journey import LiftLimits, RestJourney
from lift_kinematics.plan.move import MotionState, plan_move, plan_stop, stopping_position
from lift_kinematics.car.door import CLOSED, Door, DoorState, OPEN
from lift_kinematics.car.door_lock import DoorLock
from lift_kinematics.car.door_motion import AnyDoor, door_panel, PanelDoor
from lift_kinematics.plan.floors import Floors, ROUNDING_M, SHAFT_SLACK_M
from lift_kinematics.plan.motion import CarMotion
from lift_kinematics.plan.placed import PlacedJourney
from lift_kinematics.car.ratings import limit_values, RATING_NAMES, resolve_limits


def metres(position: float) -> str:
    """Return the car's position (m) as a refusal gives it: to the mm, '0.694 m'.

    Not for a shaft's extremes: an overshoot of a few nm, which the refusal is about, would
    not show (those are exact).
    """
    return f'{position:.3f} m'


def motion_ns(duration: float) -> int:
    """Return the ns a motion of ``duration`` s takes: the least t >= 0 with t * 1e-9 >= it.

    The instant a segment started ``t`` ns ago has ended (:meth:`Segment.moving`).
    """
    def ended(t_ns):
        return t_ns * 1e-9 >= duration  # monotone in t_ns (float(t_ns) is)

    # ceil(duration * 1e9) is the answer or a few ns off; beyond 2**53 ns (104 days) the
    # ints round to floats 2 ns apart or more, so the answer is bracketed in steps that
    # double (not ns by ns: a duration of 1e15 s would take 1e8 steps), then bisected.
    done = math.ceil(duration * 1e9)
    step = 1
    if ended(done):
        not_done = done - step
        while not_done >= 0 and ended(not_done):
            done, step = not_done, 2 * step
            not_done = done - step
        not_done = max(not_done, -1)
    else:
        not_done = done
        while not ended(not_done + step):
            not_done, step = not_done + step, 2 * step
        done = not_done + step
    while done - not_done > 1:
        middle = (done + not_done) // 2
        done, not_done = (middle, not_done) if ended(middle) else (done, middle)
    return done


def motions_ns(durations: np.ndarray) -> list[int]:
    """Return :func:`motion_ns` of each of ``durations`` (s, float64, finite, >= 0).

    Vectorised below 1e6 s (1e15 ns: every int64 and product there is as exact as
    motion_ns's Python ints and floats, so the same steps give the same ns); one by one
    beyond.
    """
    short = durations < 1e6
    kept = np.where(short, durations, 0.0)
    t_ns = np.ceil(kept * 1e9).astype(np.int64)
    while True:
        late = (t_ns > 0) & ((t_ns - 1) * 1e-9 >= kept)
        if not late.any():
            break
        t_ns -= late
    while True:
        early = t_ns * 1e-9 < kept
        if not early.any():
            break
        t_ns += early
    result: list[int] = t_ns.tolist()
    for case in np.flatnonzero(~short).tolist():
        result[case] = motion_ns(float(durations[case]))
    return result


class GoalStatus(StrEnum):
    """How a goal ended; the value is what logs say."""

    SUCCEEDED = 'succeeded'
    ABORTED = 'aborted'
    CANCELED = 'canceled'


class Kind(StrEnum):
    """What a segment is (see Segment.kind): at rest, or one of the kinds of motion.

    A journey (~/plan_journey with start), a goal taken at rest, a re-target (a goal taken
    while the car moved), a cancel's motion to the next stoppable floor, a stop.
    """

    REST = 'rest'
    JOURNEY = 'journey'
    GOAL = 'goal'
    RETARGET = 'retarget'
    CANCEL = 'cancel'
    STOP = 'stop'


class Direction(IntEnum):
    """Which way the car moves (CarStatus.direction): the sign of its motion."""

    DOWN = -1
    STOPPED = 0
    UP = 1


# The statuses and kinds as names of this module too (as socket's AF_INET is
# AddressFamily.AF_INET).
SUCCEEDED, ABORTED, CANCELED = GoalStatus
REST, JOURNEY, GOAL, RETARGET, CANCEL, STOP = Kind


class Refused(ValueError):
    """A request the car does not carry out; the text is the reason."""


class Reference(NamedTuple):
    """The car's reference at one instant; SI units, signed, up positive."""

    motion_id: int  # the segment's id: 0 at rest before any motion, then 1, 2, ...
    time_ns: int  # since the segment start (ns; 0 at rest before any motion)
    jerk: float  # m/s^3
    acceleration: float  # m/s^2
    velocity: float  # m/s
    position: float  # absolute, m
    distance: float  # travelled since the segment start, m


class CarStatus(NamedTuple):
    """What the car's state says to a lift adapter (see lift_kinematics_interfaces CarState)."""

    current_floor: str  # nearest floor by height ('' with no floors)
    destination_floor: str  # floor where the segment ends ('' if it ends between floors)
    next_stoppable_floor: str  # first floor at or beyond the stopping position
    direction: Direction  # UP, DOWN or STOPPED
    position: float  # m
    velocity: float  # m/s
    door: DoorState  # the door (lift_kinematics.car.door)
    fault: str = ''  # the measured car's fault ('' when none; the controller fills it)
    # A power door's panels (door_width > 0; 0 for the timed door): travel from closed (m),
    # velocity (m/s, + opening) and acceleration (m/s^2) of each panel.
    door_position: float = 0.0
    door_velocity: float = 0.0
    door_acceleration: float = 0.0


class Feedback(NamedTuple):
    """A goal's feedback (see lift_kinematics_interfaces GoToFloor)."""

    current_floor: str
    next_stoppable_floor: str
    position: float  # m
    velocity: float  # m/s
    acceleration: float  # m/s^2
    distance_to_go: float  # |destination height - position|, m
    remaining_time: float  # s until the goal succeeds (at rest there, the door open if asked)


class Estimate(NamedTuple):
    """When a goal to one floor taken now would be served (see :meth:`Car.estimate`)."""

    floor: str
    error: str  # '' if the goal would be taken, else why it would be refused
    arrival_ns: int  # first instant at rest at the floor, door closed (-1 with an error)
    door_open_ns: int  # first instant at rest there with the door OPEN (-1 with an error)


class Outcome(NamedTuple):
    """How a goal ended."""

    status: GoalStatus
    message: str
    floor: str  # where the car ended, or the nearest floor
    position: float  # m
    journey_time: float  # s from the goal's acceptance to its end


@dataclass(frozen=True)
class Segment:
    """One motion the reference follows: immutable, replaced whole.

    :ivar motion_id: 0 for rest before any motion (or after a re-home), else 1, 2, ...
    :ivar kind: REST, JOURNEY, GOAL (taken at rest), RETARGET (a goal taken while the car
        moved), CANCEL or STOP
    :ivar start_ns: start instant on the caller's clock (ns)
    :ivar start: the exact state at ``start_ns`` (MotionState, absolute, SI)
    :ivar motion: the planned motion (:class:`~lift_kinematics.plan.motion.CarMotion`,
        absolute positions), or None at rest
    :ivar limits: the limits the motion keeps (LiftLimits), None at rest
    :ivar end_position: where the motion leaves the car at rest (m)
    :ivar goal_floor: the goal's floor (GOAL, RETARGET), the floor a CANCEL stops at, else ''
    """

    motion_id: int
    kind: Kind
    start_ns: int
    start: MotionState
    motion: Optional[CarMotion] = None
    limits: Optional[LiftLimits] = None
    end_position: float = math.nan
    goal_floor: str = ''

    @classmethod
    def rest(cls, position: float, motion_id: int = 0, start_ns: int = 0) -> 'Segment':
        """Return the segment of the car at rest at ``position`` (m)."""
        return cls(motion_id, REST, start_ns, MotionState(position, 0.0, 0.0),
                   end_position=position)

    def moving(self, now_ns: int) -> bool:
        """Return whether the motion still runs at ``now_ns`` (the end instant is rest)."""
        return self.motion is not None and (now_ns - self.start_ns) * 1e-9 < \
            self.motion.duration

    def end_ns(self) -> int:
        """Return the first instant (ns) at which the motion has ended (``start_ns`` at rest).

        As :meth:`moving` decides it: the least t with (t - start_ns) * 1e-9 >= duration.
        """
        if self.motion is None:
            return self.start_ns
        return self.start_ns + motion_ns(self.motion.duration)

    def remaining(self, now_ns: int) -> float:
        """Return the seconds of motion left at ``now_ns`` (0 at rest)."""
        if self.motion is None:
            return 0.0
        return max(self.motion.duration - (now_ns - self.start_ns) * 1e-9, 0.0)

    def reference(self, now_ns: int) -> Reference:
        """Return the :class:`Reference` at ``now_ns``: the closed form at exactly that ns."""
        if self.motion is None:
            return Reference(self.motion_id, 0, 0.0, 0.0, 0.0, self.start.position, 0.0)
        t_ns = now_ns - self.start_ns
        values = self.motion.stream_values(t_ns * 1e-9)
        return Reference(self.motion_id, t_ns, *(float(x) for x in values))

    def state(self, now_ns: int) -> MotionState:
        """Return the exact MotionState at ``now_ns`` (for a re-target from it)."""
        r = self.reference(now_ns)
        return MotionState(position=r.position, velocity=r.velocity,
                           acceleration=r.acceleration)


@dataclass
class _Goal:
    """The goal the car serves: who asked (an opaque token), where to, since when."""

    token: Hashable
    floor: str
    accepted_ns: int
    canceled: bool = False
    door: DoorState = CLOSED  # the door it ends with: OPEN (open_door), else CLOSED
    moves: bool = True  # a motion was begun for it (else it is served at its floor)
    door_asked: bool = False  # the door was told to go to ``door`` for it


def _sign(value: float) -> int:
    """Return +1, -1 or 0 for the sign of ``value``."""
    return (value > 0.0) - (value < 0.0)


def _refused(floor: str, reason: Refused) -> str:
    """Return the message of a goal to ``floor`` refused for ``reason``."""
    return f'goal to floor {floor!r} refused: {reason}'


class Car:
    """A lift car in a shaft: floors, ratings, the segment it follows, the goal it serves.

    Not thread-safe: the caller serialises calls (the controller holds its lock around each).

    :param floors: the building's :class:`Floors` (empty: an unbounded shaft, no goals)
    :param ratings: the car's rated limits (LiftLimits): no motion exceeds them
    :param position: where the car rests at start-up (m, inside the shaft)
    :param door: its :class:`~lift_kinematics.car.door.Door` (default times) or
        :class:`~lift_kinematics.car.door_motion.PanelDoor`, CLOSED at start-up
    :raises ValueError: if ``position`` is not finite or outside the shaft
    """

    def __init__(self, floors: Floors, ratings: LiftLimits, position: float,
                 door: Optional[AnyDoor] = None) -> None:
        """Rest the car at ``position`` with its door closed; no goal, no motion yet."""
        self.floors = floors
        self.ratings = ratings
        self.check_home(position)
        self.segment = Segment.rest(float(position))
        self.door = Door() if door is None else door
        # A goal's segment that starts when the door is CLOSED.
        self._pending: Optional[Segment] = None
        # (segment, ns, Reference): each tick asks several times.
        self._last: tuple[Optional[Segment], Optional[int], Optional[Reference]] = (
            None, None, None)
        self._motion_count = 0
        self._goal: Optional[_Goal] = None
        # Outcomes of goals that ended, until collected.
        self._outcomes: dict[Hashable, Outcome] = {}
        # A goal's door opens only when told (:meth:`open_goal_door`): the controller, following
        # a measured car, opens it once that car is level at the floor.
        self.door_waits_level = False
        # The measured door panels gate the car's starts (a power door, measured car), or None.
        self.door_lock: Optional[DoorLock] = None

    # ------------------------------------------------------------------ queries
    def reference(self, now_ns: int) -> Reference:
        """Return the car's :class:`Reference` at ``now_ns`` (the last one is kept)."""
        self._advance(now_ns)
        segment, at_ns, reference = self._last
        if reference is None or segment is not self.segment or at_ns != now_ns:
            reference = self.segment.reference(now_ns)
            self._last = (self.segment, now_ns, reference)
        return reference

    def _state(self, now_ns: int) -> MotionState:
        """Return the car's exact MotionState at ``now_ns``."""
        r = self.reference(now_ns)
        return MotionState(r.position, r.velocity, r.acceleration)

    def moving(self, now_ns: int) -> bool:
        """Return whether the car's reference moves at ``now_ns``."""
        self._advance(now_ns)
        return self.segment.moving(now_ns)

    def next_stoppable_floor(self, now_ns: int) -> str:
        """Return the first floor at or beyond the car's stopping position, going its way.

        The stopping position is where the shortest stop under the limits of the current
        motion ends; the way is the direction that stop moves the car (the direction of
        travel, except in the instant before a reversal), else the direction the car moves
        in. A floor within rounding of the stopping position counts. At rest: the nearest
        floor. '' with no floors.
        """
        if not self.segment.moving(now_ns):
            return self.floors.nearest(self.reference(now_ns).position)
        return self.floors.first_at_or_beyond(*self._stopping(now_ns))

    def _stopping(self, now_ns: int) -> tuple[float, int]:
        """Return the moving car's stopping position (m) and its way (+1, -1): see above."""
        state, limits = self._state(now_ns), self.segment.limits
        assert limits is not None  # a moving segment keeps limits
        stop = float(stopping_position(state, limits))
        return stop, (_sign(stop - state.position) if abs(stop - state.position) > ROUNDING_M
                      else self._direction(state))

    def _direction(self, state: MotionState) -> int:
        """Return the way the moving car goes: sign of v, else of a, else to its end."""
        return (_sign(state.velocity) or _sign(state.acceleration)
                or _sign(self.segment.end_position - state.position))

    def status(self, now_ns: int) -> CarStatus:
        """Return the :class:`CarStatus` at ``now_ns`` (for ~/car_state)."""
        self._settle(now_ns)
        segment = self.segment
        reference = self.reference(now_ns)
        direction = Direction.STOPPED
        if segment.moving(now_ns):
            direction = Direction(self._direction(self._state(now_ns)))
        panel = door_panel(self.door, now_ns)
        return CarStatus(
            current_floor=self.floors.nearest(reference.position),
            destination_floor=self.floors.at(segment.end_position),
            next_stoppable_floor=self.next_stoppable_floor(now_ns),
            direction=direction, position=reference.position, velocity=reference.velocity,
            door=self.door.state(now_ns), door_position=panel.position,
            door_velocity=panel.velocity, door_acceleration=panel.acceleration)

    def feedback(self, now_ns: int) -> Feedback:
        """Return the :class:`Feedback` of the goal the car serves at ``now_ns``."""
        reference = self.reference(now_ns)
        return Feedback(
            current_floor=self.floors.nearest(reference.position),
            next_stoppable_floor=self.next_stoppable_floor(now_ns),
            position=reference.position, velocity=reference.velocity,
            acceleration=reference.acceleration,
            distance_to_go=abs(self._segment().end_position - reference.position),
            remaining_time=self._remaining(now_ns))

    def _segment(self) -> Segment:
        """Return the segment the car follows or, if one waits for the door, that one."""
        return self._pending or self.segment

    def _remaining(self, now_ns: int) -> float:
        """Return the s until the goal the car serves succeeds (the door counted), else 0."""
        goal, pending = self._goal, self._pending
        if pending is not None:
            assert pending.motion is not None  # a pending segment is a planned motion
            left = max(pending.start_ns - now_ns, 0) * 1e-9 + pending.motion.duration
        else:
            left = self.segment.remaining(now_ns)
        if goal is None or goal.canceled or goal.door != OPEN:
            return left
        if goal.door_asked:
            return max((self.door.end_ns - now_ns) * 1e-9, 0.0)  # opening, or open
        return left + self.door.opening_ns * 1e-9

    # ------------------------------------------------------------------ journeys
    def check_journey(self, journey: RestJourney, now_ns: int) -> None:
        """Refuse a journey of ``journey.distance`` from the car's position that leaves the shaft.

        A journey is monotone: its extent is [start, start + d] (in order), checked as every
        motion's is (:meth:`_beyond_shaft`).

        :raises Refused: saying where the journey would end and what the shaft is
        """
        position = self.reference(now_ns).position
        end = position + journey.distance
        beyond = self._beyond_shaft((min(position, end), max(position, end)))
        if beyond:
            low, high = self.floors.bounds
            raise Refused(f'a journey of {journey.distance!r} m from the car at '
                          f'{metres(position)} would end at {end!r} m, outside the shaft '
                          f'[{low!r}, {high!r}] m ({beyond})')

    def _beyond_shaft(self, extent: tuple[float, float]) -> str:
        """Say how a motion of ``extent`` (its lowest, highest position, m) leaves the shaft.

        A motion leaves the shaft if an extreme lies more than :data:`SHAFT_SLACK_M` beyond
        the lowest or highest floor; with no floors none does.

        :return: '' if it stays inside, else a phrase naming the extreme and the overshoot (m)
        """
        if not self.floors:
            return ''
        (low, high), (bottom, top) = extent, self.floors.bounds
        if high > top + SHAFT_SLACK_M:
            return (f'it reaches {high!r} m, {high - top!r} m above the top floor '
                    f'{self.floors.names[-1]!r} at {top!r} m')
        if low < bottom - SHAFT_SLACK_M:
            return (f'it reaches {low!r} m, {bottom - low!r} m below the lowest floor '
                    f'{self.floors.names[0]!r} at {bottom!r} m')
        return ''

    def start_journey(self, journey: RestJourney, now_ns: int) -> Segment:
        """Start ``journey`` (a plan_journey Journey) from where the car rests; return its segment.

        The segment holds it as a PlacedJourney at the car's position. Its limits must be
        within the ratings now: a journey is planned under the ratings of the instant it was
        asked for, and a rating may have been lowered since.

        :raises Refused: while the car moves (saying what moves it and when that ends), while
            its door is not closed, if a limit of the journey is above its rating now, or if
            the journey would leave the shaft
        """
        self.check_at_rest(now_ns)
        door = self.door.state(now_ns)
        if door != CLOSED:
            raise Refused(f'the door is {door}: a journey starts only with the door closed')
        locked = self.lock_refusal()
        if locked:
            raise Refused(locked)
        try:
            resolve_limits(self.ratings, **limit_values(journey.limits))
        except ValueError as error:
            raise Refused(f'the ratings changed since the journey was planned: {error}') \
                from None
        self.check_journey(journey, now_ns)
        position = self.reference(now_ns).position
        placed = PlacedJourney(journey, position)
        return self._begin(JOURNEY, now_ns, placed.state, placed, journey.limits,
                           placed.end_position)

    def check_at_rest(self, now_ns: int) -> None:
        """Raise Refused, saying what moves the car and when that ends, if it moves.

        A goal waiting for the door to close counts as moving.
        """
        self._settle(now_ns)
        if self._pending is not None:
            raise Refused(f'a goal to floor {self._pending.goal_floor!r} waits for the door to '
                          f'close: it starts at t = {self._pending.start_ns * 1e-9:.3f} s on the '
                          'node clock')
        segment = self.segment
        if not segment.moving(now_ns) or segment.motion is None:
            return
        end_s = segment.start_ns * 1e-9 + segment.motion.duration
        what = (f'journey {segment.motion_id} is still streaming' if segment.kind == JOURNEY
                else f'the car is moving ({self._what_moves()})')
        raise Refused(f'{what}: it ends in {segment.remaining(now_ns):.3f} s, at t = '
                      f'{end_s:.3f} s on the node clock')

    def _what_moves(self) -> str:
        """Return a phrase for the moving segment: 'a goal to floor ...', 'a stop', ..."""
        kind = self.segment.kind
        if kind == STOP:
            return 'stopping'
        floor = self.floors.at(self.segment.end_position)
        if kind == JOURNEY:
            return f'journey {self.segment.motion_id}'
        return f'{"canceled, to" if kind == CANCEL else "a goal to"} floor {floor!r}'

    def rehome(self, position: float, now_ns: int) -> None:
        """Re-home the car at rest at ``position`` (m): the stream goes back to motion id 0.

        :raises Refused: while the car moves, while its door is not closed, or if
            ``position`` is outside the shaft
        """
        self.check_rehome(position, now_ns)
        self.segment = Segment.rest(float(position), start_ns=now_ns)

    def check_rehome(self, position: float, now_ns: int) -> None:
        """Raise Refused, saying why, unless the car can be re-homed at ``position`` now."""
        self.check_at_rest(now_ns)
        door = self.door.state(now_ns)
        if door != CLOSED:
            raise Refused(f'the door is {door}: the car is re-homed only with the door closed')
        self.check_home(position)

    def check_home(self, position: float) -> None:
        """Raise Refused unless ``position`` (m) is finite and inside the shaft."""
        if not math.isfinite(position):
            raise Refused(f'start_position must be finite, got {position!r}')
        if not self.floors.inside(position):
            low, high = self.floors.bounds
            raise Refused(f'start_position {position!r} m is outside the shaft '
                          f'[{low!r}, {high!r}] m (floors {self.floors.names[0]!r} to '
                          f'{self.floors.names[-1]!r})')

    # ------------------------------------------------------------------ goals
    def go_to_floor(self, token: Hashable, floor: str, now_ns: int, max_velocity: float = 0.0,
                    max_acceleration: float = 0.0, max_jerk: float = 0.0,
                    open_door: bool = False, **four_jerks: float) -> Optional[Outcome]:
        """Take a goal to ``floor``; return its :class:`Outcome` if it ends at once, else None.

        An outcome at once is also kept for :meth:`goal_outcome`, as every goal's is.

        A goal ends at once, aborted with the reason, for: no floors, an unknown floor, a
        limit above a rating (0 = the rating) or not > 0, limits the car's current state
        cannot keep (the car moves faster, or accelerates harder, than the goal allows), or
        a motion that would leave the shaft (the message names its extreme and the
        overshoot, m); such a goal does not disturb the car. A goal for the floor the car
        rests at succeeds at once. Otherwise the goal the car served (if any) ends aborted,
        "preempted by ...", a journey streaming is replaced, and the car re-targets from its
        exact state now (a RETARGET segment; a GOAL one when the car was at rest).

        The door: a goal taken while the door is not CLOSED (the car rests at a floor) is
        planned now, closes the door, and its motion starts at the instant the door is
        CLOSED (until then it waits, and the car rests). With ``open_door`` the door opens at
        the instant of arrival and the goal succeeds when it is OPEN; it then stays open. A
        goal for the floor the car rests at opens the door (``open_door``) or closes it, and
        succeeds when the door is there (at once if it is).

        :param token: an opaque, hashable key for the goal (the node's goal id)
        :param four_jerks: the request's jerk_start .. max_deceleration (0 = the rating; see
            :func:`~lift_kinematics.car.ratings.resolve_limits`)
        """
        self._settle(now_ns)
        reference = self.reference(now_ns)
        try:
            target, limits = self._goal_target(floor, self._goal_limits(
                max_velocity, max_acceleration, max_jerk, **four_jerks))
            state = self._state(now_ns)
            moving = self.segment.moving(now_ns)
            if not moving and self.floors.at(reference.position) == floor:
                return self._at_floor(token, floor, now_ns, open_door)
            motion = self._goal_motion(state, target, limits)
        except Refused as error:
            return self._end(token, Outcome(
                ABORTED, _refused(floor, error), self.floors.nearest(reference.position),
                reference.position, 0.0))
        self._end_goal(now_ns, f'preempted by a goal to floor {floor!r}')
        self._pending = None
        self.door, start_ns = self._goal_door(moving, now_ns)
        previous = self.segment
        self._begin(RETARGET if moving else GOAL, start_ns, state, motion, limits, target, floor)
        if start_ns > now_ns or (not moving and self.lock_refusal()):  # or for the lock
            self.segment, self._pending = previous, self.segment
        self._goal = _Goal(token, floor, now_ns, door=OPEN if open_door else CLOSED)
        return None

    def estimate(self, floor: str, now_ns: int, max_velocity: float = 0.0,
                 max_acceleration: float = 0.0, max_jerk: float = 0.0,
                 **four_jerks: float) -> Estimate:
        """Return the :class:`Estimate` of a goal to ``floor`` taken at ``now_ns``.

        :meth:`estimates` of that one floor.
        """
        return self.estimates([floor], now_ns, max_velocity, max_acceleration, max_jerk,
                              **four_jerks)[0]

    def estimates(self, floors: list[str], now_ns: int, max_velocity: float = 0.0,
                  max_acceleration: float = 0.0, max_jerk: float = 0.0,
                  **four_jerks: float) -> list[Estimate]:
        """Return the :class:`Estimate` of a goal to each of ``floors`` taken at ``now_ns``.

        Each is what :meth:`go_to_floor` with ``open_door`` does with the goal at this
        instant, and the car is left as it was (settled at ``now_ns``, as any query does):
        the same checks, in the same order, with the same refusals as the error (-1 for
        the instants); at the floor the car rests at, arrival now and the door opening from
        where it is now (OPEN now if it is); else the motion from the car's exact state
        now, started at once or, at rest with the door not CLOSED, once it has closed:
        arrival at the end of the motion (:meth:`Segment.end_ns`), and the door OPEN its
        opening time after (it is CLOSED at rest by then, and :meth:`_settle` opens it at
        arrival).

        The motions of all floors are one :func:`~lift_kinematics.plan.arrival.arrival_times`
        call; a floor where that does not give plan_move's result to the bit
        (:meth:`_motion_times`) is planned by plan_move as the goal would be
        (:meth:`_goal_motion`), so every result is the goal's own.
        """
        self._settle(now_ns)
        state = self._state(now_ns)
        moving = self.segment.moving(now_ns)
        resting_at = '' if moving else self.floors.at(state.position)
        resolved = self._goal_limits(max_velocity, max_acceleration, max_jerk, **four_jerks)
        answers: list[Optional[Estimate]] = []
        planned: list[tuple[int, float]] = []  # (index in floors, target height m)
        for floor in floors:
            try:
                target, limits = self._goal_target(floor, resolved)
            except Refused as error:
                answers.append(Estimate(floor, _refused(floor, error), -1, -1))
                continue
            if floor == resting_at:
                answers.append(Estimate(floor, '', now_ns,
                                        max(now_ns, self.door.open(now_ns).end_ns)))
                continue
            planned.append((len(answers), target))
            answers.append(None)
        if planned:
            door, start_ns = self._goal_door(moving, now_ns)
            for (index, target), motion_time in zip(planned, self._motion_times(
                    state, [target for _, target in planned], limits)):
                floor = floors[index]
                if isinstance(motion_time, Refused):
                    answers[index] = Estimate(floor, _refused(floor, motion_time), -1, -1)
                else:
                    arrival_ns = start_ns + motion_time
                    answers[index] = Estimate(floor, '', arrival_ns,
                                              arrival_ns + door.opening_ns)
        return cast(list[Estimate], answers)

    def _motion_times(self, state: MotionState, targets: list[float],
                      limits: LiftLimits) -> list[Union[int, Refused]]:
        """Return the ns of the goal motion to each target (m) from ``state``, or its Refused.

        See :meth:`estimates`. arrival_times' durations are plan_move's to the bit (its
        floats are plan_move's, operation for operation) but for journeys from rest shorter
        than ``full_acceleration_distance`` (condition C: numpy's cube root, a few float
        steps from plan_journey's); its extremes are plan_move's to 1e-12 of the positions'
        scale. plan_move decides those journeys, a motion whose extreme lies within 4e-12
        of the shaft's scale of the slack's edge or beyond it (its refusal gives the extreme
        exactly), and every target if arrival_times refuses the state or limits.
        """
        heights = np.array(targets)
        try:
            arrivals = arrival_times(state, heights, limits)
        except ValueError:  # the reference's error for the first case: each goal's own
            durations, replan = np.zeros(heights.size), np.ones(heights.size, dtype=bool)
        else:
            (bottom, top), durations = self.floors.bounds, arrivals.duration
            scale = max(abs(state.position), abs(bottom), abs(top), 1.0)
            slack = SHAFT_SLACK_M - 4e-12 * scale  # inside by more than the extremes' error
            replan = (arrivals.lowest < bottom - slack) | (arrivals.highest > top + slack)
            if state.velocity == 0.0 and state.acceleration == 0.0:
                replan |= np.abs(heights - state.position) <= limits.full_acceleration_distance
        refused: dict[int, Refused] = {}
        for case in np.flatnonzero(replan).tolist():
            try:
                durations[case] = self._goal_motion(state, targets[case], limits).duration
            except Refused as error:
                durations[case], refused[case] = 0.0, error
        times: list[Union[int, Refused]] = list(motions_ns(durations))
        for case, reason in refused.items():
            times[case] = reason
        return times

    def serve_level(self, token: Hashable, floor: str, now_ns: int) -> Optional[Outcome]:
        """Serve a goal to ``floor`` (door closed) as one for the floor the car rests at.

        For a measured car level at ``floor`` while the reference rests within
        levelling_tolerance of it: the goal the car served ends preempted (a motion waiting
        for the door is dropped) and the door closes; the outcome is returned (and kept) if
        the door is closed already, else the goal succeeds once it is.
        """
        self._settle(now_ns)
        return self._at_floor(token, floor, now_ns, open_door=False)

    def _at_floor(self, token: Hashable, floor: str, now_ns: int,
                  open_door: bool) -> Optional[Outcome]:
        """Serve a goal for the floor the car rests at: the door there as the goal asks."""
        self._end_goal(now_ns, f'preempted by a goal to floor {floor!r}')
        self._pending = None
        want = OPEN if open_door else CLOSED
        if open_door and self.door_waits_level and self.door.state(now_ns) != OPEN:
            self._goal = _Goal(token, floor, now_ns, door=OPEN, moves=False)
            return None  # the door opens when the car is level (door_to_level)
        self.door = self.door.open(now_ns) if open_door else self.door.close(now_ns)
        position = self.reference(now_ns).position
        if self.door.state(now_ns) == want:
            said = f'the car is at floor {floor!r}' + (', door open' if open_door else '')
            return self._end(token, Outcome(SUCCEEDED, said, floor, position, 0.0))
        self._goal = _Goal(token, floor, now_ns, door=want, moves=False, door_asked=True)
        return None

    def _goal_limits(self, max_velocity: float, max_acceleration: float, max_jerk: float,
                     **four_jerks: float) -> Union[LiftLimits, Refused]:
        """Return a goal's LiftLimits (0 = the rating), or the Refused saying why not."""
        try:
            return resolve_limits(self.ratings, max_velocity, max_acceleration, max_jerk,
                                  **four_jerks)
        except ValueError as error:
            return Refused(str(error))

    def _goal_target(self, floor: str, limits: Union[LiftLimits, Refused]
                     ) -> tuple[float, LiftLimits]:
        """Return (height m, LiftLimits) of a goal (:meth:`_goal_limits`), or raise Refused.

        The reason, first that applies: no floors, an unknown floor, the limits' refusal.
        """
        if not self.floors:
            raise Refused('this car has no floors (set floor_names and floor_heights)')
        try:
            target = self.floors.height(floor)
        except ValueError as error:
            raise Refused(str(error)) from None
        if isinstance(limits, Refused):
            raise Refused(str(limits))
        return target, limits

    def _goal_motion(self, state: MotionState, target: float, limits: LiftLimits) -> Any:
        """Return a goal's motion from ``state`` to ``target`` (m), or raise Refused saying why.

        Refused if the car cannot keep ``limits`` from ``state``, or if the motion would
        leave the shaft.
        """
        try:
            motion = plan_move(state, target, limits)
        except ValueError as error:
            raise Refused(f'the car cannot keep these limits from its state now '
                          f'({error})') from None
        beyond = self._beyond_shaft(motion.extent)
        if beyond:
            raise Refused(f'its motion would leave the shaft: {beyond}')
        return motion

    def _goal_door(self, moving: bool, now_ns: int) -> tuple[AnyDoor, int]:
        """Return the door a goal taken at ``now_ns`` leaves, and when its motion starts (ns).

        At rest with the door not CLOSED the door closes and the motion starts once it is
        CLOSED; else the door is as it is and the motion starts now.
        """
        if not moving and self.door.state(now_ns) != CLOSED:  # it waits for the door
            door = self.door.close(now_ns)
            return door, door.end_ns
        return self.door, now_ns

    def cancel(self, token: Hashable, now_ns: int) -> bool:
        """Cancel goal ``token``: the car goes to its next stoppable floor; True if accepted.

        The motion keeps the limits of the motion the car is on; the goal ends CANCELED when
        the car arrives there. False if ``token`` is not the goal the car serves (it ended).

        A cancel always stays inside the shaft. The motion to the next stoppable floor (at
        or beyond the stopping point) does but in the corners :meth:`stop` names, where the
        goal's motion reverses close to an end: the stopping point may lie beyond the end,
        or the cancel turn nearer it than the goal's motion. Then the car goes to the first
        floor on from there (further the same way, then back the other way, nearest first)
        whose motion stays inside, at the latest the goal's own floor: the motion to it
        from the car's state is the motion the car is on (re-planning from a motion's own
        state continues it, to rounding far below :data:`SHAFT_SLACK_M`), which stays inside
        because it was checked when taken.
        """
        self._settle(now_ns)
        goal = self._goal
        if goal is None or goal.token != token:
            return False
        if goal.canceled:
            return True
        if self._pending is not None or not self.segment.moving(now_ns):
            # Not moving (its motion waits for the door, or it waits for the door to open at
            # its floor): it ends at once where the car rests; the door goes on as it was.
            self._pending = None
            position = self.reference(now_ns).position
            where = self.floors.nearest(position)
            self._outcomes[token] = Outcome(
                CANCELED, f'canceled at floor {where!r}', where, position,
                (now_ns - goal.accepted_ns) * 1e-9)
            self._goal = None
            return True
        state, limits = self._state(now_ns), self.segment.limits
        assert limits is not None  # a goal being served moves the car
        for floor in self._cancel_floors(now_ns):  # every floor: the goal's among them
            motion = plan_move(state, self.floors.height(floor), limits)
            if floor == goal.floor or not self._beyond_shaft(motion.extent):
                break
        self._begin(CANCEL, now_ns, state, motion, limits, self.floors.height(floor), floor)
        goal.canceled = True
        goal.floor = floor
        return True

    def stop(self, now_ns: int, limits: Optional[LiftLimits] = None) -> str:
        """Stop the car by the shortest jerk-limited stop; return a summary.

        The stop's limits are, limit by limit, the larger of the ratings and the current
        motion's limits: the state keeps the current motion's limits, so it keeps these,
        and no limit is lower than the current motion's even after the ratings were lowered
        mid-motion. Given ``limits`` (LiftLimits), the stop is planned under those instead
        (the controller's fall-back when the plan fails). At rest this does nothing. A goal
        the car serves ends aborted ("stopped by ~/stop").

        A stop never leaves the shaft. The shortest stop from a state can pass the current
        motion's extreme, and so an end of the shaft the motion stays inside, in two
        corners: a motion reversing near the end reaches V = 0 with its braking at the peak,
        short of where the shortest stop (which eases the braking first) ends, by up to
        a^3/(24 j^2) m; and a car that must reverse anyway (v0 + a0|a0|/(2j) of the other
        sign) turns later the faster a stop eases its braking (the larger jerk of the
        ratings). There, the car comes to rest, under the current motion's limits, where
        nearest that motion's own stopping point it can without leaving the shaft
        (:meth:`_rest_inside`): the motion it is on is one way, so there always is one.
        """
        self._settle(now_ns)
        if not self.segment.moving(now_ns):
            position = self.reference(now_ns).position
            waited = self._pending is not None
            self._pending = None
            self._end_goal(now_ns, 'stopped by ~/stop' + (
                ' while the goal waited for the door to close' if waited else ''), position)
            return f'the car is at rest at {position!r} m'
        state, current = self._state(now_ns), self.segment.limits
        assert current is not None  # a motion keeps limits
        if limits is None:
            rated, kept = limit_values(self.ratings), limit_values(current)
            limits = LiftLimits(**{name: max(rated[name], kept[name]) for name in RATING_NAMES})
        motion = plan_stop(state, limits)
        if self._beyond_shaft(motion.extent):
            limits = current
            motion = self._rest_inside(state, limits)
        end = motion.end_position
        where = self.floors.at(end)
        summary = (f'stopping from {state.velocity:.6g} m/s at {state.position:.6g} m: at '
                   f'rest at {end:.6g} m ({f"floor {where!r}" if where else "between floors"}'
                   f') in {motion.duration:.6g} s')
        self._end_goal(now_ns, f'stopped by ~/stop; {summary}', end)
        self._begin(STOP, now_ns, state, motion, limits, end)
        return summary

    def _rest_inside(self, state: MotionState, limits: LiftLimits) -> Any:
        """Return the motion to rest from ``state`` nearest its stopping point inside the shaft.

        ``limits`` are the current motion's. The shortest stop if it stays inside, else the
        motion to the rest position found by bisection (to :data:`ROUNDING_M`) between the
        stopping point and where the current motion ends: the motion to there is the one the
        car is on (re-planning from a motion's own state continues it, to rounding far
        below :data:`SHAFT_SLACK_M`), inside because it was checked when taken.
        """
        stop = plan_stop(state, limits)
        if not self._beyond_shaft(stop.extent):
            return stop
        out, inside = stop.end_position, self.segment.end_position
        motion = plan_move(state, inside, limits)
        while abs(out - inside) > ROUNDING_M:
            middle = 0.5 * (out + inside)
            candidate = plan_move(state, middle, limits)
            if self._beyond_shaft(candidate.extent):
                out = middle
            else:
                inside, motion = middle, candidate
        return motion

    def _cancel_floors(self, now_ns: int) -> Iterator[str]:
        """Yield the floors a cancel tries, in order (see :meth:`cancel`).

        The next stoppable floor, the floors beyond it the same way, then those back from it
        the other way, nearest first.
        """
        stop, direction = self._stopping(now_ns)
        names = self.floors.names
        first = names.index(self.floors.first_at_or_beyond(stop, direction))
        yield from names[first::direction]
        yield from names[first - direction::-direction] if 0 <= first - direction < len(names) \
            else ()

    def refuse_goal(self, token: Hashable, reason: str, now_ns: int) -> Outcome:
        """End goal ``token`` at once, aborted with ``reason`` (the car is not disturbed)."""
        reference = self.reference(now_ns)
        return self._end(token, Outcome(ABORTED, reason, self.floors.nearest(reference.position),
                                        reference.position, 0.0))

    def clock_went_back(self, latest_ns: int, now_ns: int) -> str:
        """Re-home at rest where the reference was at ``latest_ns``: the clock went back.

        A simulator reset puts ``now_ns`` before the motion's start; the car rests where it
        was at the latest instant the caller saw, a goal it served ends aborted, the door is
        CLOSED from ``now_ns`` (as a reset simulator has it; a transition says so if it was
        not), and a new motion can start at once. Return a summary.
        """
        self._settle(latest_ns)
        position = self.reference(latest_ns).position
        what = (f'{self._what_moves()} dropped' if self.segment.moving(latest_ns)
                else 'at rest')
        self._end_goal(latest_ns, f'the clock went back (simulator reset?): {what}', position)
        self._pending = None
        self.segment = Segment.rest(position, start_ns=now_ns)
        door = self.door
        self.door = door.closed_at(now_ns, said=door.state(latest_ns) != CLOSED)
        return f'{what}; car re-homed at rest at {position!r} m'

    def goal_outcome(self, token: Hashable, now_ns: int) -> Optional[Outcome]:
        """Return the :class:`Outcome` of goal ``token`` once it ended (once), else None."""
        self._settle(now_ns)
        return self._outcomes.pop(token, None)

    def goal_floor(self) -> str:
        """Return the floor of the goal the car serves, '' if none."""
        return self._goal.floor if self._goal is not None else ''

    def end_goal(self, token: Hashable, now_ns: int, message: str) -> None:
        """End goal ``token``, if the car serves it, as aborted with ``message``.

        A motion that has left goes on (to the goal's floor); one that waits for the door
        to close is dropped (the departure is canceled: the car stays where it rests).
        """
        self._settle(now_ns)
        if self.goal_active(token):
            self._pending = None
            self._end_goal(now_ns, message)

    def goal_active(self, token: Hashable) -> bool:
        """Return whether ``token`` is the goal the car serves."""
        return self._goal is not None and self._goal.token == token

    # ------------------------------------------------------------------ the door
    def set_door(self, open_door: bool, now_ns: int) -> str:
        """Open (True) or close (False) the door at ``now_ns``; return a summary.

        Closing is allowed between floors too (a fault's re-home may leave the car there).

        :raises Refused: while the car moves or a goal waits for the door, while a goal is
            active, or opening with the car between floors (the door opens only at a floor)
        """
        self._settle(now_ns)
        self.check_at_rest(now_ns)
        if self._goal is not None:
            raise Refused(f'a goal to floor {self._goal.floor!r} is active')
        position = self.reference(now_ns).position
        floor = self.floors.at(position)
        if not floor and open_door:
            raise Refused(f'the car is between floors, at {metres(position)}')
        self.door = self.door.open(now_ns) if open_door else self.door.close(now_ns)
        ends = self.door.end_ns  # open, or closed
        where = f'floor {floor!r}' if floor else metres(position)
        state = 'open' if open_door else 'closed'
        if ends < now_ns:  # it was already so: no motion, nothing to wait for
            return (f'door already {state} at {where} (since t = {ends * 1e-9:.9f} s on the '
                    'node\'s clock)')
        return (f'door {"opening" if open_door else "closing"} at {where}: '
                f'{state} in {(ends - now_ns) * 1e-9:.1f} s '
                f'(at t = {ends * 1e-9:.9f} s on the node\'s clock)')

    def door_to_level(self, now_ns: int) -> Optional[tuple[str, int]]:
        """Return (floor, since ns) of the goal whose door waits for the car to be level.

        With :attr:`door_waits_level`, a goal with ``open_door`` whose reference is at rest
        at its floor waits there, door closed, until :meth:`open_goal_door`; since the
        arrival (or the goal's acceptance, at the floor the car rested at). None if no goal
        waits so.
        """
        self._settle(now_ns)
        goal = self._goal
        if goal is None or goal.door != OPEN or goal.door_asked or goal.canceled \
                or self._pending is not None or self.segment.moving(now_ns):
            return None
        return goal.floor, self.segment.end_ns() if goal.moves else goal.accepted_ns

    def open_goal_door(self, now_ns: int) -> None:
        """Open the door of the goal that waits for it (:meth:`door_to_level`) at ``now_ns``."""
        self.door = self.door.open(now_ns)
        if self._goal is not None:
            self._goal.door_asked = True

    def door_transitions(self, now_ns: int) -> list[Any]:
        """Return the door's transitions up to ``now_ns``, once.

        Each a :class:`~.door.Transition` (a :class:`~.door_motion.PanelTransition` for a
        power door).

        Each is returned by one call only (then forgotten), in order, with its exact instant.
        """
        self._settle(now_ns)
        happened = [t for t in self.door.transitions if t.instant_ns <= now_ns]
        if happened:
            self.door = self.door.forget(now_ns)
        return happened

    def set_door_times(self, open_time: float, close_time: float, now_ns: int) -> None:
        """Take new door times (s) from ``now_ns``: they apply to the door's next motion.

        The car settles first: a goal whose reference arrived with ``open_door`` has its door
        opening from the arrival, so the change is refused until it is OPEN.

        With a :class:`~.door_motion.PanelDoor` the times are its motion's: a time other
        than its duration (to the ns) raises ValueError and the door is unchanged.

        :raises Refused: while the door opens or closes
        :raises TypeError, ValueError: for a bad time (see
            :func:`lift_kinematics.plan.door_times.check_door_time`)
        """
        self.check_door_resting(now_ns)
        door = self.door
        if isinstance(door, PanelDoor):  # the motion's times: only they may be given
            door.drive.check_times(open_time, close_time, (None, None))
            return
        state = door.state(now_ns)
        new = Door(open_time, close_time, now_ns, transitions=door.transitions)
        self.door = replace(new, start_position=new.scale, target=OPEN) if state == OPEN \
            else new

    def check_door_resting(self, now_ns: int) -> None:
        """Raise Refused while the door opens or closes (its times cannot change then)."""
        self._settle(now_ns)
        state = self.door.state(now_ns)
        if state not in (OPEN, CLOSED):
            raise Refused(f'the door is {state}: door times change only while it is open or '
                          'closed')

    # ------------------------------------------------------------------ internals
    def _end(self, token: Hashable, outcome: Outcome) -> Outcome:
        """Keep ``outcome`` of goal ``token`` for :meth:`goal_outcome`; return it."""
        self._outcomes[token] = outcome
        return outcome

    def _begin(self, kind: Kind, now_ns: int, state: MotionState, motion: CarMotion,
               limits: Optional[LiftLimits], end_position: float,
               goal_floor: str = '') -> Segment:
        """Make a new segment from ``state`` at ``now_ns`` the one the car follows; return it."""
        self._motion_count += 1
        self.segment = Segment(self._motion_count, kind, now_ns, state, motion, limits,
                               end_position, goal_floor)
        return self.segment

    def _advance(self, now_ns: int) -> None:
        """Start the motion that waited for the door once it is CLOSED (by ``now_ns``).

        With a :attr:`door_lock`, once it is locked too: at its planned instant if the lock
        was taken by then, else at the instant the lock was taken (the car rested until then).
        """
        pending = self._pending
        if pending is None or now_ns < pending.start_ns:
            return
        if self.door_lock is not None:
            since_ns = self.door_lock.locked_since_ns
            if since_ns is None or since_ns > now_ns:
                return  # it waits for the lock
            if since_ns > pending.start_ns:
                pending = replace(pending, start_ns=since_ns)
        self.segment, self._pending = pending, None

    def lock_refusal(self) -> str:
        """Return why the door lock keeps the car from starting ('' if it does not)."""
        return '' if self.door_lock is None else self.door_lock.refusal()

    def lock_wait(self, now_ns: int) -> str:
        """Return the lock's text while a goal's motion waits for it at ``now_ns``, else ''."""
        self._advance(now_ns)
        pending = self._pending
        if pending is None or now_ns < pending.start_ns:
            return ''
        return self.lock_refusal()

    def take_door_lock(self, travels: dict[str, float], now_ns: int) -> None:
        """Give the measured door panels ({joint: travel m}) at ``now_ns`` to the door lock.

        A motion due by ``now_ns`` starts first (it was due under the lock as it was).
        """
        assert self.door_lock is not None  # the controller gives panels only with a lock
        self._advance(now_ns)
        self.door_lock.take(travels, now_ns)

    def _settle(self, now_ns: int) -> None:
        """End the goal the car served if it is done by ``now_ns``.

        Done: its motion arrived (a cancel's too) and, for a goal with ``open_door`` or one
        served at its floor, the door is where the goal wants it. The door is told to open
        at the instant of arrival.
        """
        self._advance(now_ns)
        goal = self._goal
        if goal is None or self._pending is not None or self.segment.moving(now_ns):
            return
        segment = self.segment
        position = float(segment.reference(now_ns).position)
        if goal.canceled or (goal.moves and goal.door == CLOSED):
            assert segment.motion is not None  # a goal that moved ends on its motion
            journey_time = (segment.start_ns - goal.accepted_ns) * 1e-9 + \
                segment.motion.duration
            outcome = (Outcome(CANCELED, f'canceled: the car stopped at floor {goal.floor!r}',
                               goal.floor, position, journey_time) if goal.canceled else
                       Outcome(SUCCEEDED, f'arrived at floor {goal.floor!r}', goal.floor,
                               position, journey_time))
        else:
            if not goal.door_asked:
                if self.door_waits_level:
                    return  # see door_to_level
                self.door = self.door.open(segment.end_ns())
                goal.door_asked = True
            if self.door.state(now_ns) != goal.door:
                return
            done_ns = self.door.end_ns  # when it became as the goal wants it
            outcome = Outcome(
                SUCCEEDED, f'{"arrived" if goal.moves else "the car is"} at floor '
                f'{goal.floor!r}, door {goal.door.lower()}', goal.floor, position,
                (done_ns - goal.accepted_ns) * 1e-9)
        self._outcomes[goal.token] = outcome
        self._goal = None

    def _end_goal(self, now_ns: int, message: str, position: Optional[float] = None) -> None:
        """End the goal the car serves (if any) as aborted with ``message``."""
        goal = self._goal
        if goal is None:
            return
        if position is None:
            position = self.reference(now_ns).position
        self._outcomes[goal.token] = Outcome(
            ABORTED, message, self.floors.nearest(position), position,
            (now_ns - goal.accepted_ns) * 1e-9)
        self._goal = None

    # ------------------------------------------------------------------ the measured car
    def abort_goal(self, now_ns: int, message: str) -> None:
        """End the goal the car serves (if any) aborted with ``message``; the motion goes on."""
        self._settle(now_ns)
        self._end_goal(now_ns, message)

    def rest_at(self, position: float, now_ns: int, message: str) -> None:
        """Rest at ``position`` (m, inside the shaft) from ``now_ns``, whatever the car does.

        A goal it serves ends aborted with ``message``; the stream goes back to motion id 0.
        Resting off a floor, a door not CLOSED closes from ``now_ns`` (a door is never open
        between floors). For a re-home at the measured car (a simulator reset may come
        mid-motion, a fault at a floor with the door open).
        """
        self.abort_goal(now_ns, message)
        self.segment = Segment.rest(float(position), start_ns=now_ns)
        if not self.floors.at(position):
            self.door = self.door.close(now_ns)
