"""The measured car: what the node knows of the car it drives, and what it judges from it.

ROS-free. With measured joint states on (the node's ``measured_joint_states``), the
controller (:class:`lift_kinematics.car.controller.CarController`) keeps a
:class:`MeasuredCar` and, under its lock, applies its rules to the car:

- start-up: nothing is streamed and every motion is refused (:data:`NOT_MEASURED_YET`)
  until the first measurement; the reference then rests exactly at the measured position;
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
- a simulator reset: the measured car's time went back (a stamp before the one before it).

Positions m, velocities m/s, times integer ns of the node clock unless named ``_s``.
"""

from dataclasses import dataclass, field
from enum import StrEnum
import math
from typing import Hashable, NamedTuple, Optional

from lift_kinematics.car.rules import (
    ABORTED, GOAL, JOURNEY, Outcome, RETARGET, Segment, SUCCEEDED)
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
    ``tolerance`` m of the floor; ABORTED, saying how far off the latest measurement is,
    once ``timeout_s`` has passed since the arrival (the exact value included) and none did.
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
    return outcome._replace(
        status=ABORTED, journey_time=journey_time,
        message=f'not level at floor {outcome.floor!r}: the measured car is '
                f'{error * 1e3:+.2f} mm off (at {position:.6g} m; levelling_tolerance '
                f'{tolerance * 1e3:g} mm) {timeout_s:g} s after the reference arrived')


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


@dataclass
class MeasuredCar:
    """What the controller knows of the measured car; its rules are the controller's.

    :ivar settings: the :class:`Settings`
    :ivar latest: the latest :class:`Measurement` taken, None before the first
    :ivar received_ns: when the latest measurement was taken (node clock)
    :ivar waiting: START, RESET or None (see the module docstring)
    :ivar stale: measurements stopped (a timeout fault) and have not come again
    :ivar fault: the fault text said in the car state, '' when none
    :ivar judged_until_ns: measurements stamped at or before this are not judged (they
        were taken before the latest re-home at the measured car)
    :ivar rehome_at_rest: a tracking fault stopped the car: re-home when it rests
    :ivar clock_back_due: the measured car's time went back first; the node clock's
        jump that follows needs no further wait
    :ivar levelling: token -> :class:`Levelling` of goals waiting to be level
    """

    settings: Settings
    latest: Optional[Measurement] = None
    received_ns: int = 0
    waiting: Optional[Wait] = START
    stale: bool = False
    fault: str = ''
    judged_until_ns: int = 0
    rehome_at_rest: bool = False
    clock_back_due: bool = False
    levelling: dict[Hashable, Levelling] = field(default_factory=dict)
    references: Optional[References] = None

    def refusal(self, now_ns: int) -> str:
        """Return why no motion may start now ('' if one may)."""
        if self.waiting == START:
            return NOT_MEASURED_YET
        if self.waiting == RESET:
            return RESET_WAIT
        if self.stale:
            return (f'no measured state for {(now_ns - self.received_ns) * 1e-9:.3f} s '
                    f'(measurement_timeout {self.settings.measurement_timeout:g} s); the node '
                    'waits for measurements')
        return ''

    def timed_out(self, now_ns: int) -> str:
        """Return the fault text if the latest measurement is too old at ``now_ns``, else ''."""
        if self.waiting == START or self.stale:
            return ''
        silence_ns = now_ns - self.received_ns
        timeout_s = self.settings.measurement_timeout
        if silence_ns <= round(timeout_s * NS_PER_S):
            return ''
        return (f'no measured state for {silence_ns * 1e-9:.3f} s (more than '
                f'measurement_timeout {timeout_s:g} s)')

    def segment_changed(self, segment: Segment) -> None:
        """Keep the car's new ``segment``; a motion that starts the car clears the fault."""
        if self.references is None:
            self.references = References(segment)
        elif self.references.add(segment) and segment.kind in STARTS:
            self.fault = ''
            self.rehome_at_rest = False


def clamp(floors: Floors, position: float) -> float:
    """Return ``position`` (m) moved inside the shaft of ``floors`` if it is outside."""
    low, high = floors.bounds
    return min(max(position, low), high) if math.isfinite(position) else position
