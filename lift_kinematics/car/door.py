"""The car's door (car and landing door together): CLOSED, OPENING, OPEN, CLOSING.

ROS-free and exact, like :class:`lift_kinematics.car.rules.Segment`: a :class:`Door` is one
immutable value holding the door's current motion (from where, since when, to which end);
``open(now_ns)`` and ``close(now_ns)`` return the door that results, and every query takes the
instant it is asked for. Times are integer nanoseconds of the caller's clock (sim time too).

Timing, exactly:

- ``door_open_time`` and ``door_close_time`` (s, >= 0) become whole nanoseconds by rounding
  to the nearest ns (ties to even) from the float's exact value: the parameter is a decimal of
  seconds and the nearest ns is the time it names. Rounding down or up would turn the float's
  representation error into a 1 ns error (0.3 s is 0.29999999999999998890 as a float: floor
  gives 299999999 ns; 0.1 s is 0.10000000000000000555: ceil gives 100000001 ns).
- A full opening started at ``start_ns`` ends at ``start_ns + opening_ns`` exactly: the door is
  OPENING at ``start_ns + opening_ns - 1`` and OPEN at ``start_ns + opening_ns``; closing
  likewise with ``closing_ns``.
- A door told to close while OPENING, or to open while CLOSING, reverses from where it is: it
  takes the elapsed fraction of the other time. Opening for 1.0 s of a 2.5 s opening leaves it
  0.4 open; with a 3.0 s close time it is CLOSED 0.4 * 3.0 = 1.2 s after the request. The
  position is held exactly (an integer count of 1/scale of fully open, scale the least common
  multiple of the two times in ns), so reversals never accumulate rounding; a motion that ends
  between two nanoseconds ends at the first nanosecond at which the door has reached its end
  (the ceiling), the same rule that gives a full motion its exact end.
- A motion of zero duration (a zero time, or a reversal at the instant a motion started) goes
  straight to its end state at the request instant: there is no OPENING or CLOSING then.
- A request that changes nothing (open while OPENING or OPEN, close while CLOSING or CLOSED)
  returns the same door.

:attr:`Door.transitions` lists every change with its exact instant, in order: a transition at
or before a request's instant has happened and is never changed; a scheduled one after it is
dropped when the request replaces the motion. The caller publishes them and drops what it has
published with :meth:`Door.forget` (several may share one instant: OPEN then CLOSING when the
door is told to close at the instant it becomes open).
"""

from dataclasses import dataclass, field, replace
from enum import StrEnum
from fractions import Fraction
import math
import numbers
from typing import Any, cast, NamedTuple, Optional

from lift_kinematics.plan import defaults
from lift_kinematics.plan.door_times import check_door_time


class DoorState(StrEnum):
    """What the door is doing; the value is what messages and logs say."""

    CLOSED = 'CLOSED'
    OPENING = 'OPENING'
    OPEN = 'OPEN'
    CLOSING = 'CLOSING'


# The states as names of this module too (as socket's AF_INET is AddressFamily.AF_INET).
CLOSED, OPENING, OPEN, CLOSING = DoorState

NS_PER_S = 10**9


class Transition(NamedTuple):
    """One change of the door's state: the state it enters and the exact instant."""

    instant_ns: int  # on the caller's clock
    state: DoorState


def seconds_to_ns(seconds: float) -> int:
    """Return ``seconds`` (a float) as the nearest whole ns, ties to even, from its exact value."""
    return round(Fraction(seconds) * NS_PER_S)


def _instant(name: str, value: object) -> int:
    """Return ``value`` as an int instant in ns, or raise TypeError for a non-integer."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f'{name} must be a whole number of ns, got {value!r} '
                        f'({type(value).__name__})')
    return int(value)


def _ceil_div(numerator: int, denominator: int) -> int:
    """Return ceil(numerator / denominator) for ints, denominator > 0."""
    return -(-numerator // denominator)


class DoorRequests:
    """What every door kind answers and takes.

    From its ``start_ns``, ``end_ns``, ``target`` and ``transitions`` (dataclass fields) and
    its ``_moved`` and ``_closed_at`` (the doors a request and a reset give).
    """

    start_ns: int
    end_ns: int
    target: DoorState
    transitions: tuple[Any, ...]
    _transition_type: Any = Transition  # the kind's transitions: a NamedTuple of its own

    def _moved(self, now_ns: int, target: DoorState) -> Any:
        """Return the door going to ``target`` from this one's state at ``now_ns``."""
        raise NotImplementedError

    def _check_motion(self) -> None:
        """Check ``start_ns`` and ``target``; make ``transitions`` the kind's Transitions.

        For a dataclass's ``__post_init__``: the fields are set in place.
        """
        set_ = object.__setattr__
        set_(self, 'start_ns', _instant('start_ns', self.start_ns))
        if self.target not in (OPEN, CLOSED):
            raise ValueError(f'target must be {OPEN.value!r} or {CLOSED.value!r}, got '
                             f'{self.target!r}')
        set_(self, 'target', DoorState(self.target))
        set_(self, 'transitions', tuple(self._transition_type(*t) for t in self.transitions))

    def _check(self, now_ns: int) -> int:
        """Return ``now_ns`` as an int, or raise if it is not one or before the motion."""
        now_ns = _instant('now_ns', now_ns)
        if now_ns < self.start_ns:
            raise ValueError(f'now_ns {now_ns} is before the door\'s last change at '
                             f'{self.start_ns} ns (the clock went back?)')
        return now_ns

    def state(self, now_ns: int) -> DoorState:
        """Return CLOSED, OPENING, OPEN or CLOSING at ``now_ns`` (the end instant is the end)."""
        now_ns = self._check(now_ns)
        if now_ns >= self.end_ns:
            return self.target
        return OPENING if self.target == OPEN else CLOSING

    def when_closed(self) -> Optional[int]:
        """Return the instant (ns) from which the door is CLOSED, or None if it opens or is open.

        A closing door: the instant it will be CLOSED; a closed one: the instant it became so
        (or start-up). A goal that waits for the door starts its motion at
        ``max(now_ns, door.close(now_ns).when_closed())``.
        """
        return self.end_ns if self.target == CLOSED else None

    def when_open(self) -> Optional[int]:
        """Return the instant (ns) from which the door is OPEN, or None if it shuts or is shut."""
        return self.end_ns if self.target == OPEN else None

    # ------------------------------------------------------------------ requests
    def open(self, now_ns: int) -> Any:
        """Request opening at ``now_ns``: return the resulting door (a reversal if it closes)."""
        return self._request(now_ns, OPEN)

    def close(self, now_ns: int) -> Any:
        """Request closing at ``now_ns``: return the resulting door (a reversal if it opens)."""
        return self._request(now_ns, CLOSED)

    def _request(self, now_ns: int, target: DoorState) -> Any:
        """Return the door that goes to ``target`` from where this one is at ``now_ns``."""
        now_ns = self._check(now_ns)
        if target == self.target:
            return self
        happened = tuple(t for t in self.transitions if t.instant_ns <= now_ns)
        door = self._moved(now_ns, target)
        moving = () if door.end_ns == now_ns else \
            (door.transition(now_ns, OPENING if target == OPEN else CLOSING),)
        return replace(cast(Any, door), transitions=happened + moving + (
            door.transition(door.end_ns, target),))

    def _closed_at(self, now_ns: int) -> Any:
        """Return this door CLOSED at rest from ``now_ns``, no transitions."""
        raise NotImplementedError

    def closed_at(self, now_ns: int, said: bool) -> Any:
        """Return this door CLOSED from ``now_ns`` (a reset); ``said``: with a transition."""
        door = self._closed_at(now_ns)
        return replace(cast(Any, door), transitions=(door.transition(now_ns, CLOSED),)
                       if said else ())

    def transition(self, instant_ns: int, state: DoorState) -> Transition:
        """Return the Transition into ``state`` at ``instant_ns`` (a power door's: its panels)."""
        return Transition(instant_ns, state)

    def forget(self, until_ns: int) -> Any:
        """Return this door without the transitions at or before ``until_ns`` (published)."""
        until_ns = _instant('until_ns', until_ns)
        return replace(cast(Any, self), transitions=tuple(t for t in self.transitions
                                                          if t.instant_ns > until_ns))


@dataclass(frozen=True)
class Door(DoorRequests):
    """The door's current motion: immutable, replaced whole by a request.

    ``Door(open_time, close_time, start_ns)`` is a door CLOSED from ``start_ns`` (start-up).

    :ivar open_time: door_open_time, s from fully closed to fully open (>= 0)
    :ivar close_time: door_close_time, s from fully open to fully closed (>= 0)
    :ivar start_ns: the instant the current motion started (the last request that changed
        something, or start-up); queries before it raise ValueError
    :ivar target: where the motion goes, OPEN or CLOSED (at rest: where the door is)
    :ivar start_position: how far open the door was at ``start_ns``, in 1/scale of fully open
    :ivar transitions: the :class:`Transition` s not yet forgotten, in order, the scheduled
        end included
    :ivar opening_ns: open_time in whole ns (nearest)
    :ivar closing_ns: close_time in whole ns (nearest)
    :ivar scale: the position that is fully open (the least common multiple of the non-zero
        times in ns, so a position moves by whole numbers each ns)
    :ivar end_ns: the instant the current motion ends (``start_ns`` for a zero-time one)
    :raises TypeError, ValueError: for a bad time, instant, target or position
    """

    open_time: float = defaults.DOOR_OPEN_TIME
    close_time: float = defaults.DOOR_CLOSE_TIME
    start_ns: int = 0
    target: DoorState = CLOSED
    start_position: int = 0
    transitions: tuple[Transition, ...] = ()
    opening_ns: int = field(init=False, repr=False)
    closing_ns: int = field(init=False, repr=False)
    scale: int = field(init=False, repr=False)
    end_ns: int = field(init=False, repr=False)

    def __post_init__(self) -> None:
        """Check the inputs; work out the times in ns, the scale and the motion's end."""
        set_ = object.__setattr__
        set_(self, 'open_time', check_door_time('door_open_time', self.open_time))
        set_(self, 'close_time', check_door_time('door_close_time', self.close_time))
        self._check_motion()
        opening_ns, closing_ns = seconds_to_ns(self.open_time), seconds_to_ns(self.close_time)
        scale = math.lcm(*(t for t in (opening_ns, closing_ns) if t))
        position = _instant('start_position', self.start_position)
        if not 0 <= position <= scale:
            raise ValueError(f'start_position must be 0 to {scale}, got {position!r}')
        set_(self, 'opening_ns', opening_ns)
        set_(self, 'closing_ns', closing_ns)
        set_(self, 'scale', scale)
        rate = self._rate()
        left = scale - position if self.target == OPEN else position
        set_(self, 'end_ns', self.start_ns + (_ceil_div(left, rate) if rate else 0))

    def _rate(self) -> int:
        """Return the position's change per ns in the motion's direction (0: instantaneous)."""
        duration = self.opening_ns if self.target == OPEN else self.closing_ns
        return self.scale // duration if duration else 0

    def _position(self, now_ns: int) -> int:
        """Return how far open the door is at ``now_ns``, in 1/scale of fully open."""
        if now_ns >= self.end_ns:
            return self.scale if self.target == OPEN else 0
        step = (now_ns - self.start_ns) * self._rate()
        return self.start_position + step if self.target == OPEN else \
            self.start_position - step

    # ------------------------------------------------------------------ queries
    def fraction(self, now_ns: int) -> float:
        """Return how far open the door is at ``now_ns``: 0.0 closed to 1.0 open (for markers).

        0.0 exactly when CLOSED and 1.0 exactly when OPEN; while OPENING or CLOSING, the exact
        position rounded to a float (strictly between 0 and 1 after the motion's first ns).
        """
        return self._position(self._check(now_ns)) / self.scale

    def _moved(self, now_ns: int, target: DoorState) -> 'Door':
        """Return the door that goes to ``target`` from where this one is at ``now_ns``."""
        return Door(self.open_time, self.close_time, now_ns, target, self._position(now_ns))

    def _closed_at(self, now_ns: int) -> 'Door':
        """Return this door CLOSED at rest from ``now_ns``, no transitions."""
        return Door(self.open_time, self.close_time, now_ns)
