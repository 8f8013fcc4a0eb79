"""Closed-form, time-optimal, jerk-limited lift motion (Peters, *Ideal Lift Kinematics*).

A journey of distance d under limits v (velocity, m/s), a (acceleration, m/s^2) and
j (jerk, m/s^3) follows the symmetric seven-phase jerk template

    +j, 0, -j, 0, -j, 0, +j      (phase boundaries t1..t7)

with three conditions (the paper's section 3.1):

- ``'A'``: full speed v is reached (a cruise phase t3..t4 exists);
- ``'B'``: full acceleration a is reached but not full speed (no cruise; t1..t6);
- ``'C'``: neither is reached (t1..t4).

The paper assumes a^2 <= v*j. For a^2 > v*j (slow lifts) the time-optimal profile reaches
speed with the acceleration peaking at sqrt(v*j) < a: condition A with no constant-
acceleration phase (t2 = t1, t6 = t5), or condition C for short journeys; B cannot occur.

Evaluation is done phase by phase in local time from the exact state at the phase start,
over the first half of the journey only; the second half is its mirror image
(V(t) = V(T-t), D(t) = d - D(T-t)), so the end state is exactly (d, 0, 0). Each phase and
each mirror image is one polynomial with its own coefficients (``Journey._pieces``): a sorted
grid is evaluated run by run with them as scalars, other times by looking them up per time,
with the same floats as the result.
With four jerks or a deceleration limit of their own (:class:`LiftLimits`' jerk_start ..
max_deceleration set apart from max_jerk and max_acceleration), :func:`plan_journey` returns a
:class:`FourJerkJourney` of the template +j1, 0, -j2, cruise, -j3, 0, +j4, whose cases
:mod:`lift_kinematics.plan.four_jerks` decides and solves (docs/four_jerks.md): the speed-up
evaluated forward from rest, the slow-down backward from rest at d, so it too ends exactly at
(d, 0, 0).
All quantities are SI (REP 103) and float64.
"""

from dataclasses import dataclass, field
import math
import sys
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from lift_kinematics.plan.four_jerks import (CASE_BOTH_FLAT, CASE_BOTH_RAMPS, CASE_FULL_SPEED,
                                             CASE_MIXED, sum_phases, Template)

CONDITION_FULL_SPEED = 'A'
CONDITION_FULL_ACCELERATION = 'B'
CONDITION_NEITHER = 'C'

# Relative slack when cutting a uniform sampling grid at the journey end: a grid point this
# close to the end is replaced by the end itself, so no interval is a rounding sliver.
_GRID_END_SLACK = 1e-9

# Samples evaluated per block in Journey.sample: small enough for the temporaries (five
# arrays of 256 kB) to stay in a 2 MB cache, large enough that the per-block Python overhead
# is small (measured: 8192 gives 0.7 of this rate, 65536 no more).
_CHUNK = 32768

# From this many sorted times on, Journey.sample evaluates each piece of the motion on its
# contiguous run of times with scalar coefficients; below it one look-up per sample is quicker
# (measured: the two break even near 4000 times).
_SORTED_MINIMUM = 4096

# The smallest positive float64 (m): no threshold lies below it, so only d = 0 is short of both.
_SMALLEST_DISTANCE = math.ulp(0.0)
_SMALLEST_NORMAL = sys.float_info.min
_LARGEST = sys.float_info.max

# What Journey._make calls, without its length check: the full path builds a Journey with it.
_new_journey = tuple.__new__

# Which of the seven-phase template's boundaries t1..t7 are a condition's switch times.
_SWITCHES = {
    CONDITION_FULL_SPEED: [0, 1, 2, 3, 4, 5, 6],
    CONDITION_FULL_ACCELERATION: [0, 1, 2, 4, 5, 6],  # no cruise
    CONDITION_NEITHER: [0, 2, 4, 6],  # no constant phases either
}


def _evaluate_piece(t, piece, u, acc, vel, pos):
    """Write A, V, D at times ``t`` (s) on one piece of a journey into ``acc``, ``vel``, ``pos``.

    :param piece: the piece's 12 coefficients (see :meth:`Journey._pieces`) as floats, or as
        rows of per-sample coefficients of the length of ``t``
    :param u: scratch array of the length of ``t``, for the time into the piece (s)
    """
    p, r, q, a0, a1, v0, v1, v2, d0, d1, d2, d3 = piece
    # u = t - t_k, or (T - t) - t_k on a mirrored piece: >= 0 by the choice of the pieces.
    if type(p) is float:  # one piece
        if p > 0.0:
            np.add(t, q, out=u)  # r = 0
        else:
            np.subtract(r, t, out=u)
            u += q
    else:  # the same arithmetic, per sample
        np.multiply(t, p, out=u)
        u += r
        u += q
    np.multiply(u, a1, out=acc)  # Horner, constant term last
    acc += a0
    np.multiply(u, v2, out=vel)
    vel += v1
    vel *= u
    vel += v0
    np.multiply(u, d3, out=pos)
    pos += d2
    pos *= u
    pos += d1
    pos *= u
    pos += d0


def _first_time_below(duration, origin):
    """Return the smallest float t (s) with ``duration - t < origin`` as float64 rounds it.

    Where a mirrored phase begins: the local time T - t of the mirror image drops below
    the phase's start ``origin`` there (a float step or two from T - origin).
    """
    t = duration - origin
    while duration - t < origin:
        t = math.nextafter(t, -math.inf)
    while duration - t >= origin:
        t = math.nextafter(t, math.inf)
    return t


def _require_finite(name, value):
    """Return ``value`` as a float, or raise ValueError naming ``name`` if it is not finite."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f'{name} must be a real number, got {value!r}')
    try:
        value = float(value)
    except OverflowError:  # an int beyond float64
        raise ValueError(f'{name} must be finite, got an integer too large for float64') from None
    if not math.isfinite(value):
        raise ValueError(f'{name} must be finite, got {value!r}')
    return value


def _require_positive(name, value):
    """Return ``value`` as a float, or raise ValueError unless it is finite and > 0."""
    value = _require_finite(name, value)
    if value <= 0.0:
        raise ValueError(f'{name} must be > 0, got {value!r}')
    return value


# LiftLimits' four jerks j1..j4 in the template's order (the drive manuals' names: Acc ini
# jerk, Acc end jerk, Dec ini jerk, Dec end jerk), each the single jerk when unset.
FOUR_JERK_FIELDS = ('jerk_start', 'jerk_end_accel', 'jerk_start_decel', 'jerk_stop')


@dataclass(frozen=True, slots=True)
class LiftLimits:
    """Motion limits of a lift car: the paper's v, a and j, and optionally four jerks and b.

    ``LiftLimits(v, a, j)`` is Peters' car: one jerk, one acceleration limit. Any of the
    optional fields set apart from the single value makes the rest-to-rest journey the
    four-jerk template +j1, 0, -j2, cruise, -j3, 0, +j4 (docs/four_jerks.md). A field set
    equal to the value it replaces is stored as None: the same limits, to the bit.

    :param max_velocity: v, rated speed in m/s (finite, > 0)
    :param max_acceleration: a, acceleration limit in m/s^2 (finite, > 0); also the
        deceleration limit unless ``max_deceleration`` is set
    :param max_jerk: j, jerk limit in m/s^3 (finite, > 0); each of the four jerks unset
    :param jerk_start: j1, the jerk that raises the acceleration from rest (m/s^3; "Acc ini
        jerk"), None for ``max_jerk``
    :param jerk_end_accel: j2, the jerk that brings the acceleration back to 0 at the peak
        speed (m/s^3; "Acc end jerk"), None for ``max_jerk``
    :param jerk_start_decel: j3, the jerk that raises the deceleration at the start of
        braking (m/s^3; "Dec ini jerk"), None for ``max_jerk``
    :param jerk_stop: j4, the jerk that brings the deceleration to 0 at the stop, the final
        approach (m/s^3; "Dec end jerk"), None for ``max_jerk``
    :param max_deceleration: b, the deceleration limit in m/s^2, None for ``max_acceleration``
    :raises ValueError: naming the field and the value when a limit is not finite and > 0
    """

    max_velocity: float
    max_acceleration: float
    max_jerk: float
    jerk_start: float | None = None
    jerk_end_accel: float | None = None
    jerk_start_decel: float | None = None
    jerk_stop: float | None = None
    max_deceleration: float | None = None
    # The speed-up to full speed and the condition thresholds, derived once per limit set.
    speed_up_jerk_time: float = field(init=False, repr=False, compare=False)
    speed_up_constant_time: float = field(init=False, repr=False, compare=False)
    speed_up_peak_acceleration: float = field(init=False, repr=False, compare=False)
    full_speed_distance: float = field(init=False, repr=False, compare=False)
    full_acceleration_distance: float = field(init=False, repr=False, compare=False)
    full_speed_time: float = field(init=False, repr=False, compare=False)
    # v*(2 T1 + T2), m: full_speed_distance unless that is raised to the smallest float.
    _speed_change_distance: float = field(init=False, repr=False, compare=False)
    # What plan_journey's quick path reads in one go: (full_speed_distance, the longest
    # quick distance, _speed_change_distance, max_velocity, CONDITION_FULL_SPEED,
    # speed_up_jerk_time, speed_up_constant_time, speed_up_peak_acceleration). _quick_plan.c
    # reads it by position: change both together.
    _quick_full_speed: tuple | None = field(init=False, repr=False, compare=False)
    # The four-jerk template and its thresholds; None for one jerk and one acceleration.
    _template: Template | None = field(init=False, repr=False, compare=False)
    # What plan_journey's four-jerk quick path reads (None for one jerk): (D(v), the longest
    # quick distance, D(v), max_velocity, CONDITION_FULL_SPEED, T1, T2, T3, T5, T6, T7 at full
    # speed, peak acceleration, peak deceleration, CASE_FULL_SPEED; the template's
    # both_flat_from, both_ramps_below, low_speed, high_speed; its halves up and down, each
    # rise and fall jerk, limit, root_k, flat_speed, ramp, quadratic; 1.0 if the mixed
    # case's flat half is up, else 0.0; the conditions B and C; the cases both flat, mixed,
    # both ramps). _quick_plan.c reads it by position: change both together.
    _quick_four_jerks: tuple | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        """Validate the limits, store them as floats and derive the condition thresholds.

        The thresholds are the only place a condition is decided: a journey of |d| m is
        A if |d| >= full_speed_distance, else B if |d| >= full_acceleration_distance, else C.
        By construction 0 < full_acceleration_distance <= full_speed_distance, and for a slow
        lift (a^2 > v*j) the two are the same float, so B cannot occur there.
        """
        for name in ('max_velocity', 'max_acceleration', 'max_jerk'):
            object.__setattr__(self, name, _require_positive(name, getattr(self, name)))
        v, a, j = self.max_velocity, self.max_acceleration, self.max_jerk
        for name in (*FOUR_JERK_FIELDS, 'max_deceleration'):
            value = getattr(self, name)
            if value is not None:
                value = _require_positive(name, value)
                object.__setattr__(self, name, None if value == (
                    a if name == 'max_deceleration' else j) else value)
        if not self.one_jerk:
            self._derive_four_jerks()
            return
        object.__setattr__(self, '_template', None)
        object.__setattr__(self, '_quick_four_jerks', None)
        slow = a * a > v * j
        if slow:  # speed v is reached with the acceleration peaking at sqrt(v*j) < a
            t_jerk, t_const, a_peak = math.sqrt(v / j), 0.0, math.sqrt(v * j)
        else:  # the paper's case: acceleration a is reached on the way to v
            t_jerk, t_const, a_peak = a / j, max(v / a - a / j, 0.0), a
        derived = {
            'speed_up_jerk_time': t_jerk,  # T1, s
            'speed_up_constant_time': t_const,  # T2, s
            'speed_up_peak_acceleration': a_peak,  # m/s^2
            # A from d = v*(2*T1 + T2) = (a^2 v + v^2 j)/(j a); B from d = 2 j T1^3 = 2a^3/j^2.
            'full_speed_distance': v * (2.0 * t_jerk + t_const),
            'full_acceleration_distance': 2.0 * j * t_jerk * t_jerk * t_jerk,
            # Journey time of full_speed_distance, summed as Journey.duration sums it, s.
            'full_speed_time': 4.0 * t_jerk + 2.0 * t_const,
        }
        if t_jerk == 0.0:  # a/j or sqrt(v/j) below float64: the speed-up would be a jump
            raise ValueError(f'limits v={v!r}, a={a!r}, j={j!r} are too far apart for '
                             'float64 (speed_up_jerk_time underflows to 0)')
        for name, value in derived.items():
            if not math.isfinite(value):
                raise ValueError(f'limits v={v!r}, a={a!r}, j={j!r} are too far apart for '
                                 f'float64 ({name} overflows)')
        # One pair of thresholds that cannot cross. The two formulas meet at a^2 = v*j and,
        # for a slow lift, are both 2 v sqrt(v/j): computed apart they can differ by a float
        # step either way, and a B between them would break the speed limit. Both are at
        # least the smallest float, so only d = 0 is below them (condition C, no time).
        full_speed = max(derived['full_speed_distance'], _SMALLEST_DISTANCE)
        full_acceleration = (full_speed if slow else
                             max(min(derived['full_acceleration_distance'], full_speed),
                                 _SMALLEST_DISTANCE))
        derived.update(full_speed_distance=full_speed,
                       full_acceleration_distance=full_acceleration,
                       _speed_change_distance=derived['full_speed_distance'])
        for name, value in derived.items():
            object.__setattr__(self, name, value)
        object.__setattr__(self, '_quick_full_speed', (
            full_speed, _longest_quick_distance(v, derived['full_speed_time']),
            derived['_speed_change_distance'], v, CONDITION_FULL_SPEED, t_jerk, t_const,
            a_peak))

    def _derive_four_jerks(self) -> None:
        """Derive the four-jerk template and the fields it gives (__post_init__'s other half).

        full_speed_distance is D(v) and full_acceleration_distance the distance from which
        a constant-acceleration or -deceleration phase exists (the lowest threshold); the
        speed_up_* fields are the speed-up's T1, T2 and peak acceleration at full speed, and
        full_speed_time the template's time without cruise.
        """
        v = self.max_velocity
        template = Template.of(v, self.max_acceleration, self.deceleration, self.jerks)
        t1, t2 = template.full_speed_phases[:2]
        derived = {
            'speed_up_jerk_time': t1,
            'speed_up_constant_time': t2,
            'speed_up_peak_acceleration': template.full_speed_peaks[0],
            'full_speed_distance': template.full_speed_distance,
            'full_acceleration_distance': template.both_ramps_below,
            'full_speed_time': template.full_speed_time,
            '_speed_change_distance': template.full_speed_distance,
        }
        named = ', '.join(f'{name}={value!r}' for name, value in zip(
            ('v', 'a', 'b', 'j1', 'j2', 'j3', 'j4'), (v, self.max_acceleration,
                                                      self.deceleration, *self.jerks)))
        values = [*derived.values(), template.both_flat_from, *template.full_speed_phases,
                  template.up.ramp, template.down.ramp]
        if not all(map(math.isfinite, values)):
            raise ValueError(f'limits {named} are too far apart for float64 (a threshold '
                             'overflows)')
        rises_and_falls = [template.full_speed_phases[i] for i in (0, 2, 4, 6)]
        if min(rises_and_falls) == 0.0:
            raise ValueError(f'limits {named} are too far apart for float64 (a jerk phase '
                             'underflows to 0)')
        for name, value in derived.items():
            object.__setattr__(self, name, value)
        object.__setattr__(self, '_quick_full_speed', None)
        object.__setattr__(self, '_template', template)
        t1, t2, t3, _, t5, t6, t7 = template.full_speed_phases
        full = template.full_speed_distance
        halves = [(*half[:3], half.root_k, half.flat_speed, half.ramp, *half.quadratic)
                  for half in (template.up, template.down)]
        object.__setattr__(self, '_quick_four_jerks', (
            full, _longest_quick_distance(v, template.full_speed_time), full, v,
            CONDITION_FULL_SPEED, t1, t2, t3, t5, t6, t7, *template.full_speed_peaks,
            CASE_FULL_SPEED, template.both_flat_from, template.both_ramps_below,
            template.low_speed, template.high_speed, *halves[0], *halves[1],
            1.0 if template.flat_first is template.up else 0.0, CONDITION_FULL_ACCELERATION,
            CONDITION_NEITHER, CASE_BOTH_FLAT, CASE_MIXED, CASE_BOTH_RAMPS))

    @property
    def one_jerk(self) -> bool:
        """True for Peters' car: the four jerks and the deceleration limit all unset."""
        return (self.jerk_start is None and self.jerk_end_accel is None
                and self.jerk_start_decel is None and self.jerk_stop is None
                and self.max_deceleration is None)

    @property
    def jerks(self) -> tuple[float, float, float, float]:
        """j1, j2, j3, j4 in m/s^3, each ``max_jerk`` where unset."""
        j = self.max_jerk
        return (j if self.jerk_start is None else self.jerk_start,
                j if self.jerk_end_accel is None else self.jerk_end_accel,
                j if self.jerk_start_decel is None else self.jerk_start_decel,
                j if self.jerk_stop is None else self.jerk_stop)

    @property
    def deceleration(self) -> float:
        """b, the deceleration limit in m/s^2: ``max_deceleration``, or ``max_acceleration``."""
        return self.max_acceleration if self.max_deceleration is None else self.max_deceleration


class Sample(NamedTuple):
    """Kinematic state at one or more times; float64 arrays of the same shape, signed."""

    time: np.ndarray  # s since the journey start
    jerk: np.ndarray  # J(t), m/s^3
    acceleration: np.ndarray  # A(t), m/s^2
    velocity: np.ndarray  # V(t), m/s
    position: np.ndarray  # D(t), distance travelled from the start, m


class Journey(NamedTuple):
    """One planned, time-optimal journey: an immutable record. Build it with :func:`plan_journey`.

    :ivar distance: d, signed travel in m (up positive; negative is a downward journey)
    :ivar limits: the :class:`LiftLimits` the journey respects
    :ivar condition: ``'A'``, ``'B'`` or ``'C'`` (module docstring)
    :ivar jerk_time: T1, length of each jerk phase, s
    :ivar constant_acceleration_time: T2, length of each constant-acceleration phase, s
    :ivar cruise_time: T4, length of the constant-speed phase, s
    :ivar peak_acceleration: largest |A(t)|, m/s^2
    :ivar peak_velocity: largest |V(t)|, m/s
    """

    distance: float
    limits: LiftLimits
    condition: str
    jerk_time: float
    constant_acceleration_time: float
    cruise_time: float
    peak_acceleration: float
    peak_velocity: float

    @property
    def duration(self) -> float:
        """Journey time T in s (the last switch time)."""
        return 4.0 * self.jerk_time + 2.0 * self.constant_acceleration_time + self.cruise_time

    @property
    def direction(self) -> int:
        """+1 for an upward journey, -1 for a downward one, 0 for a zero-length one."""
        return (self.distance > 0.0) - (self.distance < 0.0)

    def _boundaries(self):
        """t1..t7 in s of the seven-phase template, zero-length phases included (a list).

        B has no cruise (t4 = t3) and C no constant phases either (t2 = t1, t4 = t3,
        t6 = t5); the running sum is the same one the condition's own t1..tn give.
        """
        t_jerk, t_const = self.jerk_time, self.constant_acceleration_time
        return _running_boundaries((t_jerk, t_const, t_jerk, self.cruise_time, t_jerk, t_const),
                                   self.duration)

    @property
    def switch_times(self) -> np.ndarray:
        """Phase boundary times t1..tn in s as a read-only array; the last is the duration."""
        times = np.array(self._boundaries())[_SWITCHES[self.condition]]
        times.flags.writeable = False
        return times

    def sample(self, time: ArrayLike) -> Sample:
        """Evaluate J, A, V and D at ``time`` (s since the start; scalar or array).

        Before t = 0 the car is at rest at 0, from t = duration on at rest at ``distance``.
        Jerk is right-continuous: at a phase boundary it takes the next phase's value.

        :raises ValueError: if any time is not finite
        """
        return _sample(self._pieces(), time)

    def _pieces(self):
        """Return the journey's phases and pieces as the tables :meth:`sample` evaluates.

        Jerk is taken per phase: from 0, t1, ..., t7 (s) on it is 0, +j, 0, -j, 0, -j, 0, +j,
        0 (signed for the direction). A, V and D are taken per piece, of which there are ten:
        rest at 0 before t = 0; the first half's phases +j, 0, -j and the cruise up to T/2,
        each in the local time u = t - t_k from the exact state at its start t_k; their
        mirror images in reverse order (V(t) = V(T - t), D(t) = d - D(T - t)), in
        u = (T - t) - t_k, each where t_k <= T - t (as rounded) < t_(k+1); rest at exactly d
        from T on.

        :return: the phase boundaries (9, s) and jerks (9, m/s^3); the pieces' start times
            (10, s; the first is -inf) and a (12, 10) float64 table with a column per piece:
            u = (p*t + r) + q (p, r, q), then A, V and D as polynomials in u, constant
            term first (a0 a1, v0 v1 v2, d0 d1 d2 d3), signed for the direction
        """
        j, a_peak, v_peak = self.limits.max_jerk, self.peak_acceleration, self.peak_velocity
        t_jerk, t_const = self.jerk_time, self.constant_acceleration_time
        duration, distance = self.duration, self.distance
        sign = float(self.direction)
        boundaries = self._boundaries()
        t1, t2, t3 = boundaries[:3]
        # A, V, D of the upward journey at the start of +j, 0, -j and the cruise.
        v1 = 0.5 * a_peak * t_jerk
        d1 = a_peak * t_jerk * t_jerk / 6.0
        v2 = v1 + a_peak * t_const
        d2 = d1 + (v1 + 0.5 * a_peak * t_const) * t_const
        d3 = 0.5 * v_peak * t3  # the speed-up's V(t) is point-symmetric about (t3/2, vp/2)
        sj, sa = sign * j, sign * a_peak
        # Start time, and signed J, A, V, D at the start, of +j, 0, -j and the cruise.
        phases = ((0.0, sj, 0.0, 0.0, 0.0), (t1, 0.0, sa, sign * v1, sign * d1),
                  (t2, -sj, sa, sign * v2, sign * d2), (t3, 0.0, 0.0, sign * v_peak, sign * d3))
        columns = [(1.0, 0.0, 0.0) + (0.0,) * 9]  # rest at 0: u = t, all zero
        for origin, jk, ak, vk, dk in phases:
            columns.append((1.0, 0.0, -origin, ak, jk, vk, ak, 0.5 * jk,
                            dk, vk, 0.5 * ak, jk / 6.0))
        for origin, jk, ak, vk, dk in reversed(phases):  # mirrored: A and D - d flip sign
            columns.append((-1.0, duration, -origin, -ak, -jk, vk, ak, 0.5 * jk,
                            distance - dk, -vk, -0.5 * ak, -jk / 6.0))
        columns.append((1.0, 0.0, 0.0) + (0.0,) * 5 + (distance, 0.0, 0.0, 0.0))  # rest at d
        pieces = np.array(columns).T + 0.0  # x + 0.0: no -0.0, so none at rest
        starts = [-math.inf, 0.0, t1, t2, t3, math.nextafter(0.5 * duration, math.inf),
                  *(_first_time_below(duration, origin) for origin in (t3, t2, t1)), duration]
        starts = np.minimum(np.maximum.accumulate(starts), duration)  # never decreasing
        jerks = np.array([0.0, sj, 0.0, -sj, 0.0, -sj, 0.0, sj, 0.0]) + 0.0
        return np.array([0.0, *boundaries]), jerks, starts, pieces

    def sample_count(self, period: float) -> int:
        """Count the samples :meth:`sample_uniform` returns for ``period`` (s), allocating nothing.

        :raises ValueError: if ``period`` is not finite and > 0, or the count is not finite
        """
        return _sample_count(self.duration, period)

    def sample_uniform(self, period: float, max_samples: int | None = None) -> Sample:
        """Sample at t = 0, p, 2p, ... and at exactly t = duration; times strictly increase.

        :param period: p, sampling period in s (finite, > 0)
        :param max_samples: if given, refuse (ValueError) to return more samples than this
        """
        return _sample_uniform(self, period, max_samples)


class FourJerkJourney(NamedTuple):
    """A journey of the four-jerk template, time-optimal within it: build it with plan_journey.

    The template +j1, 0, -j2, cruise, -j3, 0, +j4 (downward its mirror), of phase lengths
    T1..T7 (:mod:`lift_kinematics.plan.four_jerks`). It has the attributes and methods of a
    :class:`Journey` but T1..T7 in place of Journey's symmetric jerk_time,
    constant_acceleration_time and cruise_time.

    :ivar distance: d, signed travel in m (up positive)
    :ivar limits: the :class:`LiftLimits` the journey respects (four-jerk)
    :ivar condition: ``'A'`` (cruise), ``'B'`` (no cruise; a constant-acceleration or
        -deceleration phase) or ``'C'`` (neither)
    :ivar phase_times: (T1, ..., T7), s; T4 is the cruise
    :ivar peak_acceleration: largest |A| while speeding up, m/s^2 (<= a)
    :ivar peak_deceleration: largest |A| while slowing down, m/s^2 (<= b)
    :ivar peak_velocity: vp, largest |V(t)|, m/s
    :ivar case: the four-jerk case (``four_jerks.CASE_*``): which halves have a constant phase
    """

    distance: float
    limits: LiftLimits
    condition: str
    phase_times: tuple[float, float, float, float, float, float, float]
    peak_acceleration: float
    peak_deceleration: float
    peak_velocity: float
    case: str

    @property
    def duration(self) -> float:
        """Journey time T in s: T1 + ... + T7 in this order."""
        return sum_phases(self.phase_times)

    @property
    def direction(self) -> int:
        """+1 for an upward journey, -1 for a downward one, 0 for a zero-length one."""
        return (self.distance > 0.0) - (self.distance < 0.0)

    def _boundaries(self):
        """t1..t7 in s, zero-length phases included: running sums clipped to the duration."""
        return _running_boundaries(self.phase_times[:6], self.duration)

    @property
    def switch_times(self) -> np.ndarray:
        """The ends (s) of the phases of non-zero length, as a read-only array."""
        times = np.array([t for t, length in zip(self._boundaries(), self.phase_times)
                          if length > 0.0])
        times.flags.writeable = False
        return times

    def sample(self, time: ArrayLike) -> Sample:
        """Evaluate J, A, V and D at ``time`` (s since the start; scalar or array).

        As :meth:`Journey.sample`: at rest before 0 and from the duration on, jerk
        right-continuous.

        :raises ValueError: if any time is not finite
        """
        return _sample(self._pieces(), time)

    def _pieces(self):
        """Return the phases and pieces :func:`_sample` evaluates (as :meth:`Journey._pieces`).

        Nine pieces: rest at 0; +j1, 0, -j2 and the cruise forward from rest, each in
        u = t - t_k from the exact state at its start; the slow-down's -j3, 0, +j4 as the
        speed-up (+j4, 0, -j3, limit b) of the time to go T - t from rest at d, each in
        u = (T - t) - tau_k (V(t) = V'(T - t), D(t) = d - D'(T - t)), so the end is exactly
        (d, 0, 0); rest at d from T on.
        """
        j1, j2, j3, j4 = self.limits.jerks
        t_1, t_2, t_3, _, t_5, t_6, t_7 = self.phase_times
        duration, distance, v_peak = self.duration, self.distance, self.peak_velocity
        sign = float(self.direction)
        boundaries = self._boundaries()
        t1, t2, t3 = boundaries[:3]
        up = _speed_up_states(j1, j2, self.peak_acceleration, t_1, t_2, t_3)
        down = _speed_up_states(j4, j3, self.peak_deceleration, t_7, t_6, t_5)
        phases = ((0.0, *up[0]), (t1, *up[1]), (t2, *up[2]), (t3, 0.0, 0.0, v_peak, up[3]))
        tau1 = t_7
        tau2 = tau1 + t_6
        backward = ((0.0, *down[0]), (tau1, *down[1]), (tau2, *down[2]))
        columns = [(1.0, 0.0, 0.0) + (0.0,) * 9]  # rest at 0
        for origin, jk, ak, vk, dk in phases:
            jk, ak, vk, dk = sign * jk, sign * ak, sign * vk, sign * dk
            columns.append((1.0, 0.0, -origin, ak, jk, vk, ak, 0.5 * jk,
                            dk, vk, 0.5 * ak, jk / 6.0))
        for origin, jk, ak, vk, dk in reversed(backward):  # A and D - d flip sign
            jk, ak, vk, dk = sign * jk, sign * ak, sign * vk, sign * dk
            columns.append((-1.0, duration, -origin, -ak, -jk, vk, ak, 0.5 * jk,
                            distance - dk, -vk, -0.5 * ak, -jk / 6.0))
        columns.append((1.0, 0.0, 0.0) + (0.0,) * 5 + (distance, 0.0, 0.0, 0.0))  # rest at d
        pieces = np.array(columns).T + 0.0  # x + 0.0: no -0.0
        starts = [-math.inf, 0.0, t1, t2, t3,
                  *(_first_time_below(duration, origin) for origin in (tau2 + t_5, tau2, tau1)),
                  duration]
        starts = np.minimum(np.maximum.accumulate(starts), duration)  # never decreasing
        sj1, sj2, sj3, sj4 = (sign * jerk for jerk in (j1, j2, j3, j4))
        jerks = np.array([0.0, sj1, 0.0, -sj2, 0.0, -sj3, 0.0, sj4, 0.0]) + 0.0
        return np.array([0.0, *boundaries]), jerks, starts, pieces

    def sample_count(self, period: float) -> int:
        """Count the samples :meth:`sample_uniform` returns for ``period`` (s), allocating nothing.

        :raises ValueError: if ``period`` is not finite and > 0, or the count is not finite
        """
        return _sample_count(self.duration, period)

    def sample_uniform(self, period: float, max_samples: int | None = None) -> Sample:
        """Sample at t = 0, p, 2p, ... and at exactly t = duration; times strictly increase.

        :param period: p, sampling period in s (finite, > 0)
        :param max_samples: if given, refuse (ValueError) to return more samples than this
        """
        return _sample_uniform(self, period, max_samples)


# A journey from rest to rest as plan_journey returns it: Peters' one-jerk Journey, or the
# FourJerkJourney of limits with four jerks or a deceleration limit of their own.
RestJourney = Journey | FourJerkJourney


def _speed_up_states(rise_jerk, fall_jerk, peak, t_rise, t_const, t_fall):
    """J, A, V, D from rest at the start of each phase of a speed-up, and D at its end.

    :param rise_jerk: the jerk of the first phase (m/s^3); ``fall_jerk`` that of the third
    :param peak: the acceleration of the constant phase, m/s^2
    :param t_rise: the phase lengths in s (``t_const`` and ``t_fall`` too)
    :return: ((J, A, V, D) at 0, at t_rise, at t_rise + t_const) and D at the end (m)
    """
    v1 = 0.5 * peak * t_rise
    d1 = peak * t_rise * t_rise / 6.0
    v2 = v1 + peak * t_const
    d2 = d1 + (v1 + 0.5 * peak * t_const) * t_const
    d3 = d2 + (v2 + (0.5 * peak - fall_jerk * t_fall / 6.0) * t_fall) * t_fall
    return ((rise_jerk, 0.0, 0.0, 0.0), (0.0, peak, v1, d1), (-fall_jerk, peak, v2, d2), d3)


def _running_boundaries(lengths, duration):
    """t1..t7 in s: the running sums of the first six phase ``lengths``, then ``duration``.

    The running sum can round past the duration when one phase dwarfs the others (a cruise
    2^53 times a jerk phase): clipped, so the boundaries never decrease.
    """
    times, total = [], 0.0
    for length in lengths:
        total += length
        times.append(min(total, duration))
    times.append(duration)
    return times


def _sample_count(duration, period):
    """:meth:`Journey.sample_count` of a journey of ``duration`` s."""
    period = _require_positive('sample_period', period)
    ratio = duration / period
    if not math.isfinite(ratio):
        raise ValueError(f'sample_period {period!r} s gives too many samples')
    whole = math.floor(ratio)
    if whole > 0 and ratio - whole <= _GRID_END_SLACK * ratio:
        whole -= 1  # grid point within rounding of the end: the end replaces it
    return whole + 1 + (duration > 0.0)


def _sample_uniform(journey, period, max_samples):
    """:meth:`Journey.sample_uniform` of ``journey`` (any journey type)."""
    count = journey.sample_count(period)
    if max_samples is not None and (isinstance(max_samples, bool)
                                    or not isinstance(max_samples, (int, np.integer))):
        raise TypeError(f'max_samples must be a whole number, got {max_samples!r}')
    if max_samples is not None and count > max_samples:
        raise ValueError(f'{count} samples at sample_period {period!r} s exceed the cap '
                         f'of {max_samples} (journey time {journey.duration:.6g} s)')
    times = np.arange(count, dtype=np.float64) * float(period)
    times[-1] = journey.duration
    return journey.sample(times)


def _sample_times(time):
    """``time`` (s) as a float64 array, or ValueError('sample times must be finite')."""
    try:
        return np.asarray(time, dtype=np.float64)
    except OverflowError:  # an int beyond float64
        raise ValueError('sample times must be finite') from None


def _sample_compiled(pieces, time):
    """:func:`_sample_python` by the compiled ``_quick_plan.sample``: the same floats."""
    times = _sample_times(time)
    boundaries, jerks, starts, table = pieces
    values = np.empty((4, times.size))  # J, A, V, D
    _compiled_sample(np.ascontiguousarray(times.reshape(-1)), boundaries, jerks, starts,
                     np.ascontiguousarray(table.T), values)
    return Sample(times, *(row.reshape(times.shape) for row in values))


def _sample_python(pieces, time):
    """Evaluate J, A, V and D at ``time`` (s) on a journey's ``pieces`` (``_pieces()``).

    The reference of the compiled ``_quick_plan.sample`` (test/plan/test_sample_compiled.py).

    :raises ValueError: if any time is not finite
    """
    times = _sample_times(time)
    t = times.reshape(-1)
    if not math.isfinite(t.sum()) and not np.all(np.isfinite(t)):
        raise ValueError('sample times must be finite')
    boundaries, jerks, starts, pieces = pieces
    values = np.empty((4, t.size))  # J, A, V, D
    scratch = np.empty(min(t.size, _CHUNK))  # u, the time into the piece
    if t.size >= _SORTED_MINIMUM and not np.any(t[1:] < t[:-1]):
        # Sorted times (every uniform grid): a contiguous run of times per phase and per
        # piece, evaluated with scalar coefficients and no per-sample look-up.
        edges = [0, *np.searchsorted(t, boundaries, side='left').tolist(), t.size]
        for jerk, lo, hi in zip(jerks.tolist(), edges[:-1], edges[1:]):
            values[0, lo:hi] = jerk
        edges = [0, *np.searchsorted(t, starts[1:], side='left').tolist(), t.size]
        for piece, lo, hi in zip(pieces.T.tolist(), edges[:-1], edges[1:]):
            for start in range(lo, hi, _CHUNK):  # chunks keep the temporaries in cache
                stop = min(start + _CHUNK, hi)
                _evaluate_piece(t[start:stop], piece, scratch[:stop - start],
                                *values[1:, start:stop])
    else:
        for start in range(0, t.size, _CHUNK):
            chunk = t[start:start + _CHUNK]
            rows = values[:, start:start + _CHUNK]
            jerks.take(np.searchsorted(boundaries, chunk, side='right'), out=rows[0])
            which = np.searchsorted(starts, chunk, side='right') - 1
            _evaluate_piece(chunk, pieces.take(which, axis=1), scratch[:chunk.size],
                            *rows[1:])
    return Sample(times, *(row.reshape(times.shape) for row in values))


def _longest_quick_distance(max_velocity, full_speed_time):
    """Return the longest distance (m) whose condition-A journey time surely fits float64.

    Up to it, T4 = (d - v*(2 T1 + T2))/v stays below a quarter of the largest float,
    and so does 4 T1 + 2 T2 (else it is 0: no journey takes the quick path), so their sum
    is finite. Longer journeys take plan_journey's full path, which checks the sum.
    """
    quarter = 0.25 * _LARGEST
    if full_speed_time > quarter:
        return 0.0
    return min(max_velocity * quarter * (1.0 - 1e-15), _LARGEST)


def plan_journey(distance: float, limits: LiftLimits) -> RestJourney:
    """Plan the time-optimal journey of ``distance`` m (signed, up positive) under ``limits``.

    :param distance: d in m; negative is a downward journey (the mirror image), 0 a journey
        of zero length and duration
    :param limits: a :class:`LiftLimits`
    :return: a :class:`Journey`, or for four-jerk limits (``not limits.one_jerk``) a
        :class:`FourJerkJourney`
    :raises ValueError: if ``distance`` is not a finite number, or the journey time would
        overflow float64
    :raises TypeError: if ``limits`` is not a LiftLimits
    """
    # The quick path (issue 8 asks for a plan as quick as a ruckig calculate) takes a float
    # distance of condition A, most journeys in traffic studies and control loops; anything
    # else, errors included, takes the full path.
    # The same for four jerks, in the same call.
    journey: RestJourney | None = _rest_journey(Journey, FourJerkJourney, distance, limits)
    if journey is None:
        journey = _plan_any(distance, limits)
    return journey


def _rest_journey_python(journey_type: type[Journey], four_jerk_type: type[FourJerkJourney],
                         distance: object, limits: object) -> RestJourney | None:
    """Return plan_journey's quick-path journey of ``distance`` m, or None.

    :func:`_full_speed_journey_python`'s ``journey_type``, or where that is None,
    :func:`_four_jerk_journey_python`'s ``four_jerk_type``. The reference of the compiled
    ``_quick_plan.rest_journey`` (plan_journey's one call into the compiled quick paths).
    """
    journey: RestJourney | None = _full_speed_journey_python(journey_type, distance, limits)
    if journey is None:
        journey = _four_jerk_journey_python(four_jerk_type, distance, limits)
    return journey


def _full_speed_journey_python(journey_type: type[Journey], distance: object,
                               limits: object) -> Journey | None:
    """Return plan_journey's condition-A ``journey_type`` of ``distance`` m, or None.

    None when ``distance`` is not a float, ``limits`` has no ``_quick_full_speed``, or
    |distance| is outside the quick range (below full speed, overlong, not finite). This is
    the reference of the compiled ``_quick_plan.full_speed_journey``, which does the same
    float operations in the same order (and is what plan_journey calls when it is built).
    """
    if type(distance) is not float:
        return None
    quick = getattr(limits, '_quick_full_speed', None)
    if type(quick) is not tuple or len(quick) != 8:
        return None
    full_speed, longest, speed_change, v, condition, t_jerk, t_const, a_peak = quick
    d = distance
    if not full_speed <= d <= longest:  # not upward on the quick path: downward?
        d = 0.0 - distance
        if not full_speed <= d <= longest:
            return None
    return tuple.__new__(journey_type, (distance, limits, condition, t_jerk, t_const,
                                        (d - speed_change) / v, a_peak, v))


def _four_jerk_journey_python(journey_type: type[FourJerkJourney], distance: object,
                              limits: object) -> FourJerkJourney | None:
    """Return plan_journey's four-jerk ``journey_type`` of ``distance`` m, or None.

    The reference of the compiled ``_quick_plan.four_jerk_journey``: at full speed, as
    :func:`_full_speed_journey_python` does for one jerk, from ``limits._quick_four_jerks``
    (T4 as the full path's); below it, the full path's :meth:`Template.phases`, which the
    compiled one follows float operation by float operation. None when ``distance`` is not a
    float, ``limits`` has no four-jerk quick tuple, or |distance| is NaN or beyond the quick
    range.
    """
    if type(distance) is not float:
        return None
    quick = getattr(limits, '_quick_four_jerks', None)
    template = getattr(limits, '_template', None)
    if type(quick) is not tuple or len(quick) != 42 or template is None:
        return None
    (full_speed, longest, speed_change, v, condition, t1, t2, t3, t5, t6, t7,
     peak_acceleration, peak_deceleration, case) = quick[:14]
    d = abs(distance)
    if full_speed <= d <= longest:
        return tuple.__new__(journey_type, (distance, limits, condition,
                                            (t1, t2, t3, (d - speed_change) / v, t5, t6, t7),
                                            peak_acceleration, peak_deceleration, v, case))
    if not d < full_speed:
        return None
    case, phases, peak_acceleration, peak_deceleration, peak_velocity = template.phases(d)
    condition = CONDITION_NEITHER if case == CASE_BOTH_RAMPS else CONDITION_FULL_ACCELERATION
    return tuple.__new__(journey_type, (distance, limits, condition, phases,
                                        peak_acceleration, peak_deceleration, peak_velocity,
                                        case))


_plan_journey_python = plan_journey
try:  # the compiled quick path, which setup.py builds; without it, the same in Python
    from lift_kinematics.plan._quick_plan import bind_plan_journey as _bind_plan_journey
    from lift_kinematics.plan._quick_plan import plan_journey as _compiled_plan_journey
    from lift_kinematics.plan._quick_plan import rest_journey as _rest_journey
    from lift_kinematics.plan._quick_plan import sample as _compiled_sample
    _sample = _sample_compiled
    # plan_journey compiled: the quick paths without a Python frame, else a call of the
    # Python plan_journey above (the reference, kept as _plan_journey_python; its docstring
    # is the documentation, and its errors are plan_journey's, messages included).
    _bind_plan_journey(Journey, FourJerkJourney, _plan_journey_python)
    plan_journey = _compiled_plan_journey
except ImportError:  # a source tree used without a build
    _rest_journey = _rest_journey_python
    _sample = _sample_python


def _plan_any(distance, limits):
    """Plan any journey as plan_journey does, or raise its errors; no quick path."""
    distance = _require_finite('distance', distance)
    if not isinstance(limits, LiftLimits):
        raise TypeError(f'limits must be a LiftLimits, got {type(limits).__name__}')
    d = abs(distance)
    if limits._template is not None:
        return _plan_four_jerks(distance, d, limits._template, limits)
    # The condition and the phase lengths are computed as in journey_durations.
    if d >= limits.full_speed_distance:  # A
        t_cruise = (d - limits._speed_change_distance) / limits.max_velocity
        if limits.full_speed_time + t_cruise <= _LARGEST:  # the duration, as Journey sums it
            return _new_journey(Journey, (
                distance, limits, CONDITION_FULL_SPEED, limits.speed_up_jerk_time,
                limits.speed_up_constant_time, t_cruise, limits.speed_up_peak_acceleration,
                limits.max_velocity))
    elif d >= limits.full_acceleration_distance:  # B
        t_jerk, a = limits.speed_up_jerk_time, limits.max_acceleration
        t_const = _full_acceleration_constant_time(d, t_jerk, a, math.sqrt)
        if t_const < 0.0:  # rounding at the B/C boundary
            t_const = 0.0
        if 4.0 * t_jerk + 2.0 * t_const <= _LARGEST:
            return _new_journey(Journey, (distance, limits, CONDITION_FULL_ACCELERATION, t_jerk,
                                          t_const, 0.0, a, a * (t_jerk + t_const)))
    else:  # C: d = 2 j T1^3
        j = limits.max_jerk
        ratio = 0.5 * d / j
        # Below the normal range (d < ~1e-300 m) 0.5*d/j loses its digits or becomes 0 (a
        # journey of no time that ends short of d): take the cube roots apart instead.
        if ratio >= _SMALLEST_NORMAL:
            t_jerk = math.cbrt(ratio)
        else:
            t_jerk = math.cbrt(d) / math.cbrt(2.0 * j)
        if 4.0 * t_jerk <= _LARGEST:
            return _new_journey(Journey, (distance, limits, CONDITION_NEITHER, t_jerk, 0.0, 0.0,
                                          j * t_jerk, j * t_jerk * t_jerk))
    raise ValueError(f'journey of {distance!r} m at these limits takes longer than float64 '
                     'can hold')


def _plan_four_jerks(distance, d, template, limits):
    """Plan the FourJerkJourney of ``distance`` (|distance| = ``d``, m) at four-jerk ``limits``."""
    case, phases, peak_acceleration, peak_deceleration, peak_velocity = template.phases(d)
    if sum_phases(phases) <= _LARGEST:
        condition = (CONDITION_FULL_SPEED if case == CASE_FULL_SPEED else
                     CONDITION_NEITHER if case == CASE_BOTH_RAMPS else
                     CONDITION_FULL_ACCELERATION)
        return _new_journey(FourJerkJourney, (distance, limits, condition, phases,
                                              peak_acceleration, peak_deceleration,
                                              peak_velocity, case))
    raise ValueError(f'journey of {distance!r} m at these limits takes longer than float64 '
                     'can hold')


def _full_acceleration_constant_time(d, t_jerk, a, sqrt):
    """Condition B's T2 in s for distance(s) ``d`` in m (float or array; ``sqrt`` to match).

    The positive root of T2^2 + 3*T1*T2 + 2*T1^2 - d/a = 0, in the form that does not cancel
    near the B/C boundary (d = 2a^3/j^2, where T2 -> 0); below 0 by rounding there.
    """
    return (2.0 * (d / a - 2.0 * t_jerk * t_jerk)
            / (3.0 * t_jerk + sqrt(t_jerk * t_jerk + 4.0 * d / a)))


def journey_durations(distances: np.ndarray, limits: LiftLimits) -> np.ndarray:
    """Journey time T in s of each distance in ``distances`` (float64 array of m >= 0).

    Vectorised :func:`plan_journey`: the same thresholds decide the condition, the same
    formulas give T1, T2 and T4, and T = 4*T1 + 2*T2 + T4 as :attr:`Journey.duration` sums
    it, so the two agree to the float step (the cube root of condition C is numpy's here,
    the math module's there: they differ by up to 3 float steps). Four-jerk limits:
    :meth:`lift_kinematics.plan.four_jerks.Template.durations`, the same way.
    """
    if limits._template is not None:
        return limits._template.durations(distances)
    t_jerk = limits.speed_up_jerk_time
    # Condition A everywhere first, then the shorter journeys only: cbrt costs ten times a
    # division, so run it on few.
    time = distances - limits._speed_change_distance
    time /= limits.max_velocity
    time += limits.full_speed_time
    short = distances < limits.full_speed_distance
    if short.any():
        d_short = distances[short]
        time_short = np.empty_like(d_short)
        full_acc = d_short >= limits.full_acceleration_distance  # never for a slow lift
        t_const = np.maximum(_full_acceleration_constant_time(
            d_short[full_acc], t_jerk, limits.max_acceleration, np.sqrt), 0.0)
        time_short[full_acc] = 4.0 * t_jerk + 2.0 * t_const
        neither = ~full_acc
        d_neither = d_short[neither]
        ratio = 0.5 * d_neither / limits.max_jerk
        t_neither = np.cbrt(ratio)
        tiny = ratio < _SMALLEST_NORMAL  # as in plan_journey
        if tiny.any():
            t_neither[tiny] = np.cbrt(d_neither[tiny]) / np.cbrt(2.0 * limits.max_jerk)
        time_short[neither] = 4.0 * t_neither
        time[short] = time_short
    return time
