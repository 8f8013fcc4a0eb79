"""The measured car: what the node knows of the car it drives, and what it judges from it.

ROS-free. With measured joint states on (the node's ``measured_joint_states``), a
:class:`MeasuredCar` holds what is known of the measured car and its rules; told what the car
does, it returns :class:`Verdict` s, which the controller
(:class:`lift_kinematics.car.controller.CarController`) carries out on the car under its lock:

- start-up: nothing is streamed and every motion is refused (:data:`NOT_MEASURED_YET`)
  until the first measurement; the reference then rests exactly at the measured position
  (at the end floor if it is within ``levelling_tolerance`` beyond it). A first measurement
  farther outside the shaft (:func:`outside_shaft`) is a fault said once: the wait goes on,
  nothing is streamed or held, motions are refused with it, until one comes inside;
- stamps: a measurement is judged against the reference at its own stamp (``header.stamp``,
  node clock), the segment the car followed at that instant (:class:`References`), not the
  latest reference;
- tracking: |measured - reference| > ``max_tracking_error`` (m) is a fault, moving or at rest
  (:func:`tracking_fault`);
- measurement timeout: no measurement for more than ``measurement_timeout`` (s of the node
  clock) is a fault, and motions are refused until measurements come again;
- levelling: a goal whose reference arrived succeeds once the measured car is within
  ``levelling_tolerance`` (m) of the floor, and is aborted ``levelling_timeout`` (s) after the
  arrival if it is not (:func:`levelled`);
- stamps out of order: a measurement stamped at or before the previous one, by no more than
  ``measurement_timeout``, is late or a duplicate: dropped (counted in
  :attr:`MeasuredCar.dropped`), the reference untouched;
- a simulator reset: the measured car's time went back by more than ``measurement_timeout``
  (a new timeline), or the node clock went back.

Positions m, velocities m/s, times integer ns of the node clock unless named ``_s``.
"""

from dataclasses import dataclass, field, replace
from enum import StrEnum
import math
from typing import Hashable, NamedTuple, Optional

from lift_kinematics.car.rules import (
    ABORTED, GOAL, JOURNEY, metres, Outcome, RETARGET, Segment, SUCCEEDED)
from lift_kinematics.plan.floors import Floors

# The settings (node parameters of the same names), each > 0.
SETTING_NAMES = ('max_tracking_error', 'levelling_tolerance', 'levelling_timeout',
                 'measurement_timeout')
NOT_MEASURED_YET = ('no measured state of the car has arrived yet (measured_joint_states '
                    'is on); the node waits for its first measurement')
RESET_WAIT = ('the simulator was reset (the node clock went back); the node waits for the '
              'first measurement stamped after the jump')
# The kinds of motion that start the car anew: they clear a fault.
STARTS = (JOURNEY, GOAL, RETARGET)


class Wait(StrEnum):
    """What motions wait for (MeasuredCar.waiting, None when they do not)."""

    START = 'start'  # the first measurement
    RESET = 'reset'  # the first measurement after a reset (the node clock went back)


# The waits as names of this module too (as socket's AF_INET is AddressFamily.AF_INET).
START, RESET = Wait
NS_PER_S = 1_000_000_000


@dataclass
class Settings:
    """The measured car's thresholds (see the module docstring); each > 0."""

    max_tracking_error: float  # m
    levelling_tolerance: float  # m
    levelling_timeout: float  # s
    measurement_timeout: float  # s


class Measurement(NamedTuple):
    """One measured joint state."""

    position: float  # m
    velocity: float  # m/s (NaN if the message had none)
    stamp_ns: int  # header.stamp on the node clock


class Levelling(NamedTuple):
    """A goal whose reference arrived, waiting for the measured car to be level."""

    outcome: Outcome  # the car's SUCCEEDED outcome
    height: float  # the floor's height, m
    since_ns: int  # when the controller saw the reference arrive


class References:
    """The segments the car followed lately, by start instant, to judge a stamp against.

    A segment starts at its ``start_ns``; a measurement stamped at t is matched with the
    last segment started at or before t (the first kept one if t is earlier still).
    Stamps come in order, so segments older than the one a stamp matched are dropped.
    """

    def __init__(self, segment: Segment) -> None:
        """Start with ``segment`` only."""
        self._segments = [segment]

    def reset(self, segment: Segment) -> None:
        """Forget every segment but ``segment`` (a new timeline: a reset)."""
        self._segments = [segment]

    def add(self, segment: Segment) -> bool:
        """Keep ``segment`` if it is not the latest already; return whether it was new."""
        if segment is self._segments[-1]:
            return False
        self._segments.append(segment)
        return True

    def position(self, stamp_ns: int) -> float:
        """Return the reference position at ``stamp_ns`` (m), from the segment of that instant."""
        segments = self._segments
        while len(segments) > 1 and segments[1].start_ns <= stamp_ns:
            segments.pop(0)
        return segments[0].reference(stamp_ns).position


def tracking_fault(measurement: Measurement, reference: float, max_error: float) -> str:
    """Return the fault text if the measured car is more than ``max_error`` m off, else ''.

    :param measurement: a :class:`Measurement`
    :param reference: the reference position at the measurement's stamp (m)
    """
    error = measurement.position - reference
    if abs(error) <= max_error:
        return ''
    return (f'tracking error {error * 1e3:+.1f} mm (more than max_tracking_error '
            f'{max_error * 1e3:g} mm): the measured car at {measurement.position:.6g} m, '
            f'{measurement.velocity:.3g} m/s, the reference at {reference:.6g} m, at t = '
            f'{measurement.stamp_ns * 1e-9:.3f} s')


def levelled(levelling: Levelling, measurement: Measurement, now_ns: int, tolerance: float,
             timeout_s: float) -> Optional[Outcome]:
    """Return a goal's final Outcome once it is decided at ``now_ns``, else None.

    SUCCEEDED when a measurement stamped since the reference arrived puts the car within
    ``tolerance`` m of the floor; ABORTED, saying how far off the latest measurement is (and,
    if it was stamped before the arrival, by how much: a measured car whose stamps lag the
    node clock), once ``timeout_s`` has passed since the arrival (the exact value included)
    and none did.
    """
    outcome, height, since_ns = levelling
    position = measurement.position
    error = position - height
    waited_s = (now_ns - since_ns) * 1e-9
    journey_time = outcome.journey_time + waited_s
    if abs(error) <= tolerance and measurement.stamp_ns >= since_ns:
        return outcome._replace(
            message=f'{outcome.message}, level: the measured car {error * 1e3:+.2f} mm from '
                    f'it', journey_time=journey_time)
    if now_ns - since_ns < round(timeout_s * NS_PER_S):
        return None
    early_ns = since_ns - measurement.stamp_ns
    early = f', stamped {early_ns * 1e-9:.3f} s before the arrival' if early_ns > 0 else ''
    return outcome._replace(
        status=ABORTED, journey_time=journey_time,
        message=f'not level at floor {outcome.floor!r}: the measured car is '
                f'{error * 1e3:+.2f} mm off (at {position:.6g} m{early}; levelling_tolerance '
                f'{tolerance * 1e3:g} mm) {timeout_s:g} s after the reference arrived')


def outside_shaft(floors: Floors, position: float, tolerance: float) -> str:
    """Return why the measured car at ``position`` (m) is outside the shaft, else ''.

    Outside: more than ``tolerance`` (levelling_tolerance, m) above the top floor or below
    the lowest (judged as ``position > top + tolerance``); with no floors, never.
    """
    if not floors:
        return ''
    (bottom, top), names = floors.bounds, floors.names
    if position > top + tolerance:
        where = f'{position - top:.6g} m above the top floor {names[-1]!r} at {top!r} m'
    elif position < bottom - tolerance:
        where = f'{bottom - position:.6g} m below the lowest floor {names[0]!r} at {bottom!r} m'
    else:
        return ''
    return (f'the measured car is at {metres(position)}, outside the shaft ({where}; '
            f'levelling_tolerance {tolerance * 1e3:g} mm): the node serves nothing and '
            'commands no motion; bring the car into the shaft (by inspection or manual '
            'drive): the first measurement inside it homes the reference there')


def at_once(floors: Floors, floor: str, position: float, reference: float,
            tolerance: float) -> Optional[Outcome]:
    """Return the SUCCEEDED Outcome of a goal to ``floor`` the measured car is level at, or None.

    :param position: the measured car (m)
    :param reference: the reference, at rest (m)
    """
    try:
        height = floors.height(floor)
    except ValueError:
        return None  # the car refuses it, saying why
    error = position - height
    if abs(error) > tolerance:
        return None
    return Outcome(SUCCEEDED, f'the car is at floor {floor!r}, level: the measured car '
                   f'{error * 1e3:+.2f} mm from it', floor, reference, 0.0)


class Rehome(NamedTuple):
    """Rest the reference at the measured car: the controller keeps it inside the shaft."""

    position: float  # the latest measured position, m
    reason: str  # why: the message of the goal aborted, and the log's
    first: bool = False  # the first measurement (the start-up home: no trajectory holds it)


@dataclass(frozen=True)
class Verdict:
    """What the controller does to the car for the measured car, in this order.

    :ivar fault: a fault to say (in the car state too, until the next motion), '' if none
    :ivar aborted: token -> the ABORTED :class:`Outcome` of goals that waited to be level
    :ivar stop: abort the goal the car serves with ``fault`` and stop the car (it moves)
    :ivar rehome: rest the reference at the measured car (a :class:`Rehome`), or None
    :ivar open_door: open the door of the goal waiting at its floor: the car is level
    """

    fault: str = ''
    aborted: dict[Hashable, Outcome] = field(default_factory=dict)
    stop: bool = False
    rehome: Optional[Rehome] = None
    open_door: bool = False


class MeasuredCar:
    """The measured car: what is known of it and its rules (see the module docstring).

    Not thread-safe: the controller calls it under its lock, telling it what the car does
    (its segment, whether it moves), and applies the :class:`Verdict` s it returns.

    :param settings: the :class:`Settings` (the controller sets their values)
    """

    def __init__(self, settings: Settings) -> None:
        """Wait for the first measurement."""
        self.settings = settings
        self._latest: Optional[Measurement] = None
        self._received_ns = 0  # when the latest measurement was taken (node clock)
        self._waiting: Optional[Wait] = START
        self._outside = ''  # why the car is outside the shaft while START waits, '' if not
        self._stale = False  # measurements stopped (a timeout fault) and have not come again
        self._fault = ''  # said in the car state, '' when none
        # Measurements stamped at or before this are not judged (they were taken before the
        # latest re-home at the measured car).
        self._judged_until_ns = 0
        self._rehome_at_rest = False  # a tracking fault stopped the car: re-home when it rests
        self._dropped = 0  # measurements dropped: late or duplicates
        self._levelling: dict[Hashable, Levelling] = {}  # goals waiting to be level
        self._references: Optional[References] = None  # from the first segment told

    @property
    def latest(self) -> Optional[Measurement]:
        """The latest :class:`Measurement` taken, None before the first."""
        return self._latest

    @property
    def dropped(self) -> int:
        """How many measurements were dropped as late or duplicates (see :meth:`take`)."""
        return self._dropped

    @property
    def position(self) -> float:
        """Where the latest measurement put the car (m), NaN before the first."""
        return math.nan if self._latest is None else self._latest.position

    @property
    def waiting(self) -> Optional[Wait]:
        """What motions wait for, START or RESET; None when they do not."""
        return self._waiting

    @property
    def fault(self) -> str:
        """The fault said in the car state until the next motion, '' when none."""
        return self._fault

    def refusal(self, now_ns: int) -> str:
        """Return why no motion may start now ('' if one may)."""
        if self._waiting is START:
            return self._outside or NOT_MEASURED_YET
        if self._waiting is RESET:
            return RESET_WAIT
        if self._stale:
            return (f'no measured state for {(now_ns - self._received_ns) * 1e-9:.3f} s '
                    f'(measurement_timeout {self.settings.measurement_timeout:g} s); the node '
                    'waits for measurements')
        return ''

    def timed_out(self, now_ns: int) -> str:
        """Return the fault text if the latest measurement is too old at ``now_ns``, else ''."""
        if self._waiting is START or self._stale:
            return ''
        silence_ns = now_ns - self._received_ns
        timeout_s = self.settings.measurement_timeout
        if silence_ns <= round(timeout_s * NS_PER_S):
            return ''
        return (f'no measured state for {silence_ns * 1e-9:.3f} s (more than '
                f'measurement_timeout {timeout_s:g} s)')

    def segment_changed(self, segment: Segment) -> None:
        """Keep the car's new ``segment``; a motion that starts the car clears the fault."""
        if self._references is None:
            self._references = References(segment)
        elif self._references.add(segment) and segment.kind in STARTS:
            self._fault = ''
            self._rehome_at_rest = False

    # ------------------------------------------------------------------ events
    def take(self, measurement: Measurement, now_ns: int,
             segment: Segment) -> Optional[Verdict]:
        """Take ``measurement`` at ``now_ns``, the car following ``segment``.

        Return the verdict on the first measurement (the reference rests there) or on a
        reset (the goals end, the reference re-homes at it): while motions wait for one
        (:data:`RESET`), a stamp before the previous one, or one the node clock has reached
        (at or before ``now_ns``: a new simulator's car may have run past the old one's
        time before the node heard it, while one in flight from before the jump is stamped
        more than ``measurement_timeout`` after the clock's new now); else, one more than
        ``measurement_timeout`` before the previous. A stamp at or before the previous one by
        no more than that is late (or a duplicate): dropped and counted, and None is
        returned. None for any other: judge it (:meth:`rested`, :meth:`tracking`) when
        :attr:`waiting` is None.
        """
        previous = self._latest
        back_ns = 0 if previous is None else previous.stamp_ns - measurement.stamp_ns
        if self._waiting is None and 0 <= back_ns <= self._reset_ns():
            self._dropped += 1
            return None
        self._latest = measurement
        self._received_ns, self._stale = now_ns, False
        if self._waiting is START:
            return self._rehome('', now_ns, first=True)
        reached = self._waiting is RESET and measurement.stamp_ns <= now_ns
        if previous is None or (back_ns <= 0 and not reached):
            return None
        aborted: dict[Hashable, Outcome] = {}
        if self._waiting is not RESET:  # the node clock has not gone back yet
            reason = (f"the measured car's time went back from {previous.stamp_ns * 1e-9:.3f} "
                      f's to {measurement.stamp_ns * 1e-9:.3f} s (simulator reset?)')
            aborted = self.end_levelling(reason, now_ns)
            self._rehome_at_rest = False
        else:
            reason = 'after a simulator reset'
        self._reset(segment)
        return replace(self._rehome(reason, now_ns), aborted=aborted)

    def outside(self, text: str) -> bool:
        """Take a first measurement outside the shaft (``text`` says why); return if new.

        Motions stay refused, with ``text``, until a measurement inside the shaft.
        """
        new, self._outside = not self._outside, text
        return new

    def clock_went_back(self, now_ns: int, segment: Segment) -> Verdict:
        """Take the node clock going back (the car re-homed on ``segment``): wait for the jump.

        The goals waiting to be level end; unless the latest measurement is already on the
        new timeline (stamped no more than ``measurement_timeout`` after ``now_ns``: the
        measured car's time went back first), motions wait for the first measurement after
        the jump (:data:`RESET_WAIT`).
        """
        aborted = self.end_levelling('the clock went back (simulator reset?)', now_ns)
        self._reset(segment)
        self._rehome_at_rest = False
        self._received_ns = now_ns  # the timeout counts from the jump
        latest = self._latest
        if latest is not None and latest.stamp_ns - now_ns <= self._reset_ns():
            self._judged_until_ns = now_ns  # the measured car's time went back first
        elif self._waiting is not START:
            self._waiting = RESET
        return Verdict(aborted=aborted)

    def rested(self, moving: bool, now_ns: int) -> Optional[Verdict]:
        """Return the re-home once a tracking fault's stop has come to rest (not ``moving``)."""
        if not self._rehome_at_rest or moving:
            return None
        self._rehome_at_rest = False
        return self._rehome(self._fault, now_ns)

    def tracking(self, moving: bool, now_ns: int) -> Optional[Verdict]:
        """Judge the latest measurement against the reference at its stamp: a fault, or None.

        Not one stamped before the latest re-home, nor while a fault's stop comes to rest.
        """
        latest, references = self._latest, self._references
        if latest is None or references is None or self._rehome_at_rest \
                or latest.stamp_ns <= self._judged_until_ns:
            return None
        fault = tracking_fault(latest, references.position(latest.stamp_ns),
                               self.settings.max_tracking_error)
        return self._faulted(fault, moving, now_ns, rehome=True) if fault else None

    def timeout(self, moving: bool, now_ns: int) -> Optional[Verdict]:
        """Return the fault of a measurement timeout at ``now_ns``, or None."""
        fault = self.timed_out(now_ns)
        if not fault:
            return None
        self._stale = True
        return self._faulted(fault, moving, now_ns, rehome=False)

    def level_door(self, floor: str, height: float, since_ns: int,
                   now_ns: int) -> Optional[Verdict]:
        """Judge a goal's door waiting at ``floor`` (``height`` m) since ``since_ns``.

        As a goal's arrival is judged (:func:`levelled`): the door opens once a measurement
        stamped since then is within levelling_tolerance; if none is by levelling_timeout,
        the goal is aborted, the door stays closed and the reference re-homes at the
        measured car. None while undecided.
        """
        if self._latest is None:
            return None
        decided = levelled(Levelling(Outcome(SUCCEEDED, '', floor, 0.0, 0.0), height, since_ns),
                           self._latest, now_ns, self.settings.levelling_tolerance,
                           self.settings.levelling_timeout)
        if decided is None:
            return None
        if decided.status is SUCCEEDED:
            return Verdict(open_door=True)
        return self._rehome(f'{decided.message}: the door stays closed', now_ns)

    def goal_end(self, token: Hashable, outcome: Optional[Outcome], floors: Floors,
                 moving: bool, now_ns: int) -> tuple[Optional[Outcome], Optional[Verdict]]:
        """Return goal ``token``'s final Outcome (None until decided) and a verdict, or None.

        ``outcome`` is the car's, once it ended: a SUCCEEDED one waits for the measured car
        to be level (:func:`levelled`); an ABORTED levelling re-homes the reference at the
        measured car if the car is at rest (not ``moving``).
        """
        if outcome is not None and outcome.status is SUCCEEDED:
            self._levelling[token] = Levelling(outcome, floors.height(outcome.floor), now_ns)
            outcome = None
        entry = self._levelling.get(token)
        if entry is None or self._latest is None:
            return outcome, None
        outcome = levelled(entry, self._latest, now_ns, self.settings.levelling_tolerance,
                           self.settings.levelling_timeout)
        if outcome is None:
            return None, None
        del self._levelling[token]
        if outcome.status is ABORTED and not moving:
            return outcome, self._rehome(outcome.message, now_ns)
        return outcome, None

    def end_levelling(self, message: str, now_ns: int) -> dict[Hashable, Outcome]:
        """End the goals waiting to be level: return their ABORTED outcomes by token."""
        aborted = {token: entry.outcome._replace(
            status=ABORTED, message=message,
            journey_time=entry.outcome.journey_time + (now_ns - entry.since_ns) * 1e-9)
            for token, entry in self._levelling.items()}
        self._levelling.clear()
        return aborted

    # ------------------------------------------------------------------ questions
    def level_at_once(self, floors: Floors, floor: str, reference: float) -> Optional[Outcome]:
        """Return the SUCCEEDED Outcome of a goal to ``floor`` the car is level at, or None.

        :param reference: the reference, at rest (m)
        """
        if self._latest is None:
            return None
        return at_once(floors, floor, self._latest.position, reference,
                       self.settings.levelling_tolerance)

    def not_level(self, floor: str, height: float) -> str:
        """Return why the door may not open at ``floor`` (``height`` m), or '' if level."""
        if self._latest is None:
            return ''
        position = self._latest.position
        error = position - height
        tolerance = self.settings.levelling_tolerance
        if abs(error) <= tolerance:
            return ''
        return (f'the measured car is {error * 1e3:+.2f} mm from floor {floor!r} (at '
                f'{position:.6g} m; levelling_tolerance {tolerance * 1e3:g} mm): the '
                'door opens only with the car level')

    # ------------------------------------------------------------------ internals
    def _reset_ns(self) -> int:
        """Return how far back a stamp may be and still be late, not a reset (ns).

        ``measurement_timeout``: a measurement older than that would be a timeout anyway.
        """
        return round(self.settings.measurement_timeout * NS_PER_S)

    def _reset(self, segment: Segment) -> None:
        """Judge stamps from ``segment`` on only (a new timeline)."""
        if self._references is None:
            self._references = References(segment)
        else:
            self._references.reset(segment)

    def _faulted(self, text: str, moving: bool, now_ns: int, rehome: bool) -> Verdict:
        """Return the verdict on a fault: said, the goals ended, the car stopped or re-homed.

        A moving car is stopped (re-homed once at rest if ``rehome``); one at rest is
        re-homed at once if ``rehome``.
        """
        self._fault = text
        aborted = self.end_levelling(text, now_ns)
        if moving:
            self._rehome_at_rest = rehome
            return Verdict(fault=text, aborted=aborted, stop=True)
        if rehome:
            return replace(self._rehome(text, now_ns), fault=text, aborted=aborted)
        return Verdict(fault=text, aborted=aborted)

    def _rehome(self, reason: str, now_ns: int, first: bool = False) -> Verdict:
        """Return the re-home at the latest measurement; stamps until now are not judged."""
        assert self._latest is not None  # every re-home follows a measurement
        self._waiting, self._judged_until_ns = None, now_ns
        return Verdict(rehome=Rehome(self._latest.position, reason, first))


def clamp(floors: Floors, position: float) -> float:
    """Return ``position`` (m) moved inside the shaft of ``floors`` if it is outside."""
    low, high = floors.bounds
    return min(max(position, low), high) if math.isfinite(position) else position
