"""The power door as a motion: its panels move on Peters journeys under the door's limits.

ROS-free and exact, the motion twin of :class:`lift_kinematics.car.door.Door` (the timed
door, kept for ``door_width`` 0): a :class:`PanelDoor` has the same queries and requests
(``state``, ``fraction``, ``when_closed``, ``when_open``, ``open``, ``close``, ``forget``,
``transitions``, ``end_ns``), and adds :meth:`PanelDoor.panel`, the panels' state at an
instant. Times are integer nanoseconds of the caller's clock.

The panels, exactly (:class:`DoorDrive`):

- A ``center`` door has two panels, each travelling half the clear opening ``door_width``; a
  ``side`` door one panel travelling the whole width. A panel's position is its travel from
  closed (m, 0 closed, ``travel`` fully open, never negative); both panels of a center door
  are at the same travel (mirror images).
- A full opening from CLOSED is ``plan_journey(travel, limits)`` placed at 0, a full closing
  from OPEN ``plan_journey(-travel, limits)`` placed at ``travel``
  (:class:`~lift_kinematics.plan.placed.PlacedJourney`): the door's motions are the library's
  journeys bit for bit. ``door_open_time`` and ``door_close_time`` are their durations (the
  same, the journey is symmetric): :meth:`DoorDrive.open_time`.
- A motion whose duration T (s, a float) ends between two nanoseconds ends at the first ns at
  or after it: ``end_ns = start_ns + ceil(T * 1e9)`` from T's exact value. The state changes
  at ``end_ns`` exactly (OPENING at ``end_ns - 1``, OPEN at ``end_ns``); from ``end_ns`` the
  panels are at rest at their end (exactly ``travel`` or 0).
- A reversal (told to close while OPENING, or to open while CLOSING) re-targets from the
  panels' moving state at the request's instant with
  :func:`~lift_kinematics.plan.move.plan_move`: continuous in position, velocity and
  acceleration. The state is the closed form at ``(now_ns - start_ns) / 1e9`` s.

Transitions are kept and forgotten as the timed door's are (see :mod:`.door`).
"""

from dataclasses import dataclass, field
from fractions import Fraction
import math
from typing import Any, NamedTuple, Optional, Union

from lift_kinematics.car.door import (
    CLOSED, Door, DoorRequests, DoorState, NS_PER_S, OPEN, seconds_to_ns)
from lift_kinematics.plan.journey import LiftLimits, plan_journey
from lift_kinematics.plan.motion import CarMotion
from lift_kinematics.plan.move import MotionState, plan_move
from lift_kinematics.plan.placed import PlacedJourney

# The door types: how many panels share the clear opening.
DOOR_TYPES = {'center': 2, 'side': 1}
# The door joints of each type (~/joint_states, ~/joint_trajectory, urdf/lift_car.urdf).
DOOR_JOINTS = {'center': ('lift_car_door_left', 'lift_car_door_right'),
               'side': ('lift_car_door',)}
# Every door type's joints: what a door joint may be named (the door lock, the simulator).
DOOR_JOINT_NAMES = frozenset(name for joints in DOOR_JOINTS.values() for name in joints)
# The door limits' defaults: RMF's simulated lifts give their doors 0.3 m/s and 0.1 m/s^2
# (rmf_building_map_tools' lift door plugins); no standard gives a door jerk, so the jerk is
# the paper's example's ratio: the acceleration builds in a / j = 0.5 s (1 m/s^2 at 2 m/s^3).
DOOR_MAX_VELOCITY = 0.3  # m/s
DOOR_MAX_ACCELERATION = 0.1  # m/s^2
DOOR_MAX_JERK = 0.2  # m/s^3
# How far from closed (m) a panel may be for the door to count as locked (a door lock's
# switch closes within a few mm): the door_lock_tolerance parameter's and check-bag's
# --door-lock-tolerance default.
DOOR_LOCK_TOLERANCE = 0.005
# Widest clear opening accepted, m: a goods lift's door is at most a few metres.
MAX_DOOR_WIDTH = 10.0


def check_door_type(name: str, value: object) -> str:
    """Return ``value`` if it is a door type ('center' or 'side'), else raise ValueError."""
    if value not in DOOR_TYPES:
        raise ValueError(f'{name} must be one of {", ".join(map(repr, DOOR_TYPES))}, got '
                         f'{value!r}')
    return str(value)


def journey_ns(duration: float) -> int:
    """Return a motion's duration (s) as the first whole ns at or after it (exact value)."""
    return math.ceil(Fraction(duration) * NS_PER_S)


class PanelTransition(NamedTuple):
    """A power door's change of state (as :class:`~.door.Transition`), with its panels then."""

    instant_ns: int  # on the caller's clock
    state: DoorState
    panel: MotionState  # each panel: travel from closed (m), m/s, m/s^2


@dataclass(frozen=True)
class DoorDrive:
    """The door's panels and their limits: what every door motion is planned with.

    :ivar width: the clear opening, m (> 0)
    :ivar door_type: 'center' (two panels, each travels width / 2) or 'side' (one panel)
    :ivar limits: the panels' LiftLimits (door_max_velocity, _acceleration, _jerk)
    :raises TypeError, ValueError: for a bad width, type or limits, naming the parameter
    """

    width: float
    door_type: str
    limits: LiftLimits

    def __post_init__(self) -> None:
        """Check the width and the type."""
        width = self.width
        if isinstance(width, bool) or not isinstance(width, (int, float)):
            raise TypeError(f'door_width must be a number of m, got {width!r}')
        if not math.isfinite(width) or not 0.0 < width <= MAX_DOOR_WIDTH:
            raise ValueError(f'door_width must be > 0 and at most {MAX_DOOR_WIDTH:g} m for a '
                             f'door motion, got {width!r}')
        object.__setattr__(self, 'width', float(width))
        check_door_type('door_type', self.door_type)
        if not isinstance(self.limits, LiftLimits) or not self.limits.one_jerk:
            raise TypeError(f'door limits must be one-jerk LiftLimits, got {self.limits!r}')

    @property
    def travel(self) -> float:
        """Each panel's travel from closed to fully open, m."""
        return self.width / DOOR_TYPES[self.door_type]

    @property
    def joints(self) -> tuple[str, ...]:
        """The door joints' names, one per panel."""
        return DOOR_JOINTS[self.door_type]

    def open_time(self) -> float:
        """Return the full opening's (and closing's) duration, s: plan_journey's."""
        return plan_journey(self.travel, self.limits).duration

    def check_times(self, open_time: float, close_time: float, defaults: tuple) -> None:
        """Raise ValueError if given door times contradict the motion's duration.

        The rule: with a width the motion's duration is the door time. ``door_open_time``
        and ``door_close_time`` may stay at their ``defaults`` (open, close; they are then
        not used) or give the motion's duration (the float, or the whole ns it ends at as
        seconds to the ns); any other value is an error.
        """
        duration = self.open_time()
        duration_ns = journey_ns(duration)
        for name, value, default in (('door_open_time', open_time, defaults[0]),
                                     ('door_close_time', close_time, defaults[1])):
            if value not in (default, duration) and seconds_to_ns(value) != duration_ns:
                raise ValueError(
                    f'{name} {value!r} s contradicts door_width {self.width!r} m: the door '
                    f'motion takes {duration_ns / NS_PER_S!r} s ({self.door_type} door, '
                    f'travel {self.travel!r} m at {self.limits.max_velocity!r} m/s, '
                    f'{self.limits.max_acceleration!r} m/s^2, {self.limits.max_jerk!r} '
                    f'm/s^3); leave {name} at its default {default!r} or give that time')


def plan_panels(state: MotionState, end: float, limits: LiftLimits) -> Optional[CarMotion]:
    """Return the panels' motion from ``state`` to rest at travel ``end`` (m), or None.

    From rest, ``plan_journey`` of the travel placed at the panels' position (None at
    ``end`` already); from a moving state, ``plan_move`` (a reversal). check-bag rebuilds
    each door motion with it from the car state said at its start.
    """
    if state.velocity != 0.0 or state.acceleration != 0.0:
        return plan_move(state, end, limits)
    if state.position == end:
        return None
    return PlacedJourney(plan_journey(end - state.position, limits), state.position)


@dataclass(frozen=True)
class PanelDoor(DoorRequests):
    """The door's current motion, its panels planned: immutable, replaced whole by a request.

    ``PanelDoor(drive, start_ns)`` is a door CLOSED from ``start_ns`` (start-up).

    :ivar drive: the :class:`DoorDrive`
    :ivar start_ns: the instant the current motion started (queries before it raise)
    :ivar target: where the motion goes, OPEN or CLOSED (at rest: where the door is)
    :ivar motion: the panel travel's CarMotion from ``start_ns`` (None at rest)
    :ivar transitions: the Transitions not yet forgotten, in order
    :ivar end_ns: the instant the motion ends (``start_ns`` at rest)
    :ivar open_time: the full motion's duration, s (as the timed door's door_open_time)
    :ivar close_time: the same, s
    :ivar opening_ns: the full motion's duration in ns (the first ns at or after it)
    :ivar closing_ns: the same, ns
    """

    drive: DoorDrive
    start_ns: int = 0
    target: DoorState = CLOSED
    motion: Optional[CarMotion] = None
    transitions: tuple['PanelTransition', ...] = ()
    end_ns: int = field(init=False, repr=False)
    open_time: float = field(init=False, repr=False)
    close_time: float = field(init=False, repr=False)
    opening_ns: int = field(init=False, repr=False)
    closing_ns: int = field(init=False, repr=False)

    def __post_init__(self) -> None:
        """Check the instant and target; work out the end."""
        set_ = object.__setattr__
        self._check_motion()
        duration = 0 if self.motion is None else journey_ns(self.motion.duration)
        set_(self, 'end_ns', self.start_ns + duration)
        time = self.drive.open_time()
        set_(self, 'open_time', time)
        set_(self, 'close_time', time)
        set_(self, 'opening_ns', journey_ns(time))
        set_(self, 'closing_ns', journey_ns(time))

    _transition_type = PanelTransition

    def _end_position(self, target: DoorState) -> float:
        """Return the panel travel at ``target``'s end, m."""
        return self.drive.travel if target == OPEN else 0.0

    # ------------------------------------------------------------------ queries
    def panel(self, now_ns: int) -> MotionState:
        """Return each panel's state at ``now_ns``: travel from closed (m), m/s, m/s^2."""
        now_ns = self._check(now_ns)
        if self.motion is None or now_ns >= self.end_ns:
            return MotionState(self._end_position(self.target), 0.0, 0.0)
        return self.motion.state_at((now_ns - self.start_ns) / NS_PER_S)

    def fraction(self, now_ns: int) -> float:
        """Return how far open the door is: 0.0 closed to 1.0 open (exactly at the ends)."""
        if self._check(now_ns) >= self.end_ns:
            return 1.0 if self.target == OPEN else 0.0
        return self.panel(now_ns).position / self.drive.travel

    # ------------------------------------------------------------------ requests
    def _moved(self, now_ns: int, target: DoorState) -> 'PanelDoor':
        """Return the door that goes to ``target`` from the panels' state at ``now_ns``."""
        motion = plan_panels(self.panel(now_ns), self._end_position(target), self.drive.limits)
        return PanelDoor(self.drive, now_ns, target, motion)

    def transition(self, instant_ns: int, state: DoorState) -> Any:
        """Return the PanelTransition into ``state`` at ``instant_ns``, with the panels then."""
        return PanelTransition(instant_ns, state, self.panel(instant_ns))

    def _closed_at(self, now_ns: int) -> 'PanelDoor':
        """Return this door CLOSED at rest from ``now_ns``, no transitions."""
        return PanelDoor(self.drive, now_ns)


AnyDoor = Union[Door, PanelDoor]


def door_panel(door: AnyDoor, now_ns: int) -> MotionState:
    """Return a panel's state at ``now_ns`` (m, m/s, m/s^2); all 0 for a timed door."""
    if not isinstance(door, PanelDoor):
        return MotionState(0.0, 0.0, 0.0)
    return door.panel(now_ns)


def make_door(open_time: float, close_time: float, width: float, door_type: str,
              limits: LiftLimits, time_defaults: tuple) -> AnyDoor:
    """Return the door the parameters give: timed (``width`` 0) or a :class:`PanelDoor`.

    :param time_defaults: the defaults of (door_open_time, door_close_time), s
    :raises TypeError, ValueError: for a bad value or times that contradict the width
    """
    if width == 0.0:
        check_door_type('door_type', door_type)
        return Door(open_time, close_time)
    drive = DoorDrive(width, door_type, limits)
    drive.check_times(open_time, close_time, time_defaults)
    return PanelDoor(drive)
