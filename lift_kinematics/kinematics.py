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
(V(t) = V(T-t), D(t) = d - D(T-t)), so the end state is exactly (d, 0, 0).
All quantities are SI (REP 103) and float64.
"""

from dataclasses import dataclass, field
import math
import sys
from typing import NamedTuple

import numpy as np

CONDITION_FULL_SPEED = 'A'
CONDITION_FULL_ACCELERATION = 'B'
CONDITION_NEITHER = 'C'

# Relative slack when cutting a uniform sampling grid at the journey end: a grid point this
# close to the end is replaced by the end itself, so no interval is a rounding sliver.
_GRID_END_SLACK = 1e-9

# Samples evaluated per block in Journey.sample: small enough for the temporaries to stay in
# cache, large enough that the per-block Python overhead is negligible.
_CHUNK = 8192

# The smallest positive float64 (m): no threshold lies below it, so only d = 0 is short of both.
_SMALLEST_DISTANCE = math.ulp(0.0)

# The paper's phases per condition: (length: T1 jerk, T2 constant acceleration, T4 cruise;
# sign of the jerk). A: t1..t7; B: no cruise, t1..t6; C: no constant phases either, t1..t4.
_PHASES = {
    CONDITION_FULL_SPEED: (('T1', 1), ('T2', 0), ('T1', -1), ('T4', 0), ('T1', -1), ('T2', 0),
                           ('T1', 1)),
    CONDITION_FULL_ACCELERATION: (('T1', 1), ('T2', 0), ('T1', -1), ('T1', -1), ('T2', 0),
                                  ('T1', 1)),
    CONDITION_NEITHER: (('T1', 1), ('T1', -1), ('T1', -1), ('T1', 1)),
}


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


def _count_at_or_before(boundaries, t):
    """For each time in ``t``, how many of the sorted ``boundaries`` are <= it.

    Equal to ``np.searchsorted(boundaries, t, side='right')``; for sorted times (every
    uniform grid) it splits the array once instead of searching per element, 5x faster.
    """
    if t.size < 2 or np.any(t[1:] < t[:-1]):
        return np.searchsorted(boundaries, t, side='right')
    splits = np.searchsorted(t, boundaries, side='left')
    return np.repeat(np.arange(boundaries.size + 1), np.diff(splits, prepend=0, append=t.size))


@dataclass(frozen=True, slots=True)
class LiftLimits:
    """Motion limits of a lift car: the paper's v, a and j.

    :param max_velocity: v, rated speed in m/s (finite, > 0)
    :param max_acceleration: a, acceleration and deceleration limit in m/s^2 (finite, > 0)
    :param max_jerk: j, jerk limit in m/s^3 (finite, > 0)
    :raises ValueError: naming the field and the value when a limit is not finite and > 0
    """

    max_velocity: float
    max_acceleration: float
    max_jerk: float
    # The speed-up to full speed and the condition thresholds, derived once per limit set.
    speed_up_jerk_time: float = field(init=False, repr=False, compare=False)
    speed_up_constant_time: float = field(init=False, repr=False, compare=False)
    speed_up_peak_acceleration: float = field(init=False, repr=False, compare=False)
    full_speed_distance: float = field(init=False, repr=False, compare=False)
    full_acceleration_distance: float = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        """Validate the limits, store them as floats and derive the condition thresholds.

        The thresholds are the only place a condition is decided: a journey of |d| m is
        A if |d| >= full_speed_distance, else B if |d| >= full_acceleration_distance, else C.
        By construction 0 < full_acceleration_distance <= full_speed_distance, and for a slow
        lift (a^2 > v*j) the two are the same float, so B cannot occur there.
        """
        for name in ('max_velocity', 'max_acceleration', 'max_jerk'):
            object.__setattr__(self, name, _require_positive(name, getattr(self, name)))
        v, a, j = self.max_velocity, self.max_acceleration, self.max_jerk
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
                       full_acceleration_distance=full_acceleration)
        for name, value in derived.items():
            object.__setattr__(self, name, value)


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
    def duration(self):
        """Journey time T in s (the last switch time)."""
        return 4.0 * self.jerk_time + 2.0 * self.constant_acceleration_time + self.cruise_time

    @property
    def direction(self):
        """+1 for an upward journey, -1 for a downward one, 0 for a zero-length one."""
        return (self.distance > 0.0) - (self.distance < 0.0)

    def _phases(self):
        """Length (s) and jerk (m/s^3) of each of the paper's phases for this condition.

        :return: two tuples, for t1..t7 (A), t1..t6 (B) or t1..t4 (C)
        """
        lengths = {'T1': self.jerk_time, 'T2': self.constant_acceleration_time,
                   'T4': self.cruise_time}
        j = self.limits.max_jerk
        phases = _PHASES[self.condition]
        return (tuple(lengths[name] for name, _ in phases),
                tuple(sign * j for _, sign in phases))

    @property
    def switch_times(self):
        """Phase boundary times t1..tn in s as a read-only array; the last is the duration."""
        times = np.cumsum(self._phases()[0])
        # The running sum can round past the duration when one phase dwarfs the others
        # (a cruise 2^53 times a jerk phase): clip, so the boundaries never decrease.
        np.minimum(times, self.duration, out=times)
        times[-1] = self.duration
        times.flags.writeable = False
        return times

    def sample(self, time):
        """Evaluate J, A, V and D at ``time`` (s since the start; scalar or array).

        Before t = 0 the car is at rest at 0, from t = duration on at rest at ``distance``.
        Jerk is right-continuous: at a phase boundary it takes the next phase's value.

        :raises ValueError: if any time is not finite
        """
        try:
            times = np.asarray(time, dtype=np.float64)
        except OverflowError:  # an int beyond float64
            raise ValueError('sample times must be finite') from None
        t = times.reshape(-1)
        if not math.isfinite(t.sum()) and not np.all(np.isfinite(t)):
            raise ValueError('sample times must be finite')
        phases = self._first_half_phases()
        boundaries = np.concatenate(([0.0], self.switch_times))
        jerk_by_phase = np.array((0.0,) + self._phases()[1] + (0.0,))
        values = np.empty((4, t.size))  # J, A, V, D
        for start in range(0, t.size, _CHUNK):  # chunks keep the temporaries in cache
            chunk = slice(start, start + _CHUNK)
            values[0, chunk] = jerk_by_phase.take(_count_at_or_before(boundaries, t[chunk]))
            self._evaluate_motion(t[chunk], phases, *values[1:, chunk])
        if self.direction < 0:
            np.subtract(0.0, values, out=values)  # 0.0 - x: no -0.0 at rest
        return Sample(times, *(row.reshape(times.shape) for row in values))

    def _evaluate_motion(self, t, phases, acc, vel, pos):
        """Write A, V, D of the upward journey at times ``t`` into ``acc``, ``vel``, ``pos``."""
        duration = self.duration
        second_half = t > 0.5 * duration
        # Local time of the mirrored first half: min(t, T - t), clipped to the rest at 0.
        local = np.subtract(duration, t)
        np.minimum(local, t, out=local)
        np.maximum(local, 0.0, out=local)
        origins, jerks, accelerations, velocities, positions = phases
        phase = np.searchsorted(origins[1:], local, side='right')
        u = np.subtract(local, origins.take(phase), out=local)  # time into the phase, s
        ak, vk = accelerations.take(phase), velocities.take(phase)
        # Taylor polynomials from the phase start, written in terms of the new A(t) to save
        # passes: V = vk + u*(ak + A)/2, D = dk + u*(vk + u*(2*ak + A)/6).
        np.multiply(jerks.take(phase), u, out=acc)
        acc += ak
        np.add(acc, ak, out=vel)
        vel *= u
        vel *= 0.5
        vel += vk
        np.add(ak, ak, out=pos)
        pos += acc
        pos *= u
        pos *= 1.0 / 6.0
        pos += vk
        pos *= u
        pos += positions.take(phase)
        np.subtract(0.0, acc, out=acc, where=second_half)  # 0.0 - x: no -0.0 at rest
        np.subtract(abs(self.distance), pos, out=pos, where=second_half)

    def _first_half_phases(self):
        """Start time (s) and J, A, V, D at the start of phases +j, 0, -j and the cruise.

        Each is a float64 array of four entries, in units of s, m/s^3, m/s^2, m/s and m,
        for the first half of an upward journey.
        """
        j, a_peak, v_peak = self.limits.max_jerk, self.peak_acceleration, self.peak_velocity
        t_jerk, t_const = self.jerk_time, self.constant_acceleration_time
        t2 = t_jerk + t_const
        t3 = t2 + t_jerk
        v1 = 0.5 * a_peak * t_jerk
        d1 = a_peak * t_jerk * t_jerk / 6.0
        v2 = v1 + a_peak * t_const
        d2 = d1 + (v1 + 0.5 * a_peak * t_const) * t_const
        d3 = 0.5 * v_peak * t3  # the speed-up's V(t) is point-symmetric about (t3/2, vp/2)
        return (np.array([0.0, t_jerk, t2, t3]), np.array([j, 0.0, -j, 0.0]),
                np.array([0.0, a_peak, a_peak, 0.0]), np.array([0.0, v1, v2, v_peak]),
                np.array([0.0, d1, d2, d3]))

    def sample_count(self, period):
        """Count the samples :meth:`sample_uniform` returns for ``period`` (s), allocating nothing.

        :raises ValueError: if ``period`` is not finite and > 0, or the count is not finite
        """
        period = _require_positive('sample_period', period)
        ratio = self.duration / period
        if not math.isfinite(ratio):
            raise ValueError(f'sample_period {period!r} s gives too many samples')
        whole = math.floor(ratio)
        if whole > 0 and ratio - whole <= _GRID_END_SLACK * ratio:
            whole -= 1  # grid point within rounding of the end: the end replaces it
        return whole + 1 + (self.duration > 0.0)

    def sample_uniform(self, period, max_samples=None):
        """Sample at t = 0, p, 2p, ... and at exactly t = duration; times strictly increase.

        :param period: p, sampling period in s (finite, > 0)
        :param max_samples: if given, refuse (ValueError) to return more samples than this
        """
        count = self.sample_count(period)
        if max_samples is not None and (isinstance(max_samples, bool)
                                        or not isinstance(max_samples, (int, np.integer))):
            raise TypeError(f'max_samples must be a whole number, got {max_samples!r}')
        if max_samples is not None and count > max_samples:
            raise ValueError(f'{count} samples at sample_period {period!r} s exceed the cap '
                             f'of {max_samples} (journey time {self.duration:.6g} s)')
        times = np.arange(count, dtype=np.float64) * float(period)
        times[-1] = self.duration
        return self.sample(times)


def plan_journey(distance, limits):
    """Plan the time-optimal journey of ``distance`` m (signed, up positive) under ``limits``.

    :param distance: d in m; negative is a downward journey (the mirror image), 0 a journey
        of zero length and duration
    :param limits: a :class:`LiftLimits`
    :raises ValueError: if ``distance`` is not a finite number, or the journey time would
        overflow float64
    :raises TypeError: if ``limits`` is not a LiftLimits
    """
    if type(distance) is not float or not math.isfinite(distance):
        distance = _require_finite('distance', distance)
    if type(limits) is not LiftLimits:
        raise TypeError(f'limits must be a LiftLimits, got {type(limits).__name__}')
    # Inline on purpose: this runs once per journey in traffic studies and control loops.
    # The condition and the phase lengths are computed as in journey_durations.
    d = abs(distance)
    t_jerk = limits.speed_up_jerk_time  # T1, s
    if d >= limits.full_speed_distance:
        condition, v_peak = CONDITION_FULL_SPEED, limits.max_velocity
        t_const, a_peak = limits.speed_up_constant_time, limits.speed_up_peak_acceleration
        t_cruise = (d - limits.full_speed_distance) / v_peak
    elif d >= limits.full_acceleration_distance:
        condition, a_peak, t_cruise = CONDITION_FULL_ACCELERATION, limits.max_acceleration, 0.0
        t_const = max(_full_acceleration_constant_time(d, t_jerk, a_peak, math.sqrt), 0.0)
        v_peak = a_peak * (t_jerk + t_const)
    else:  # d = 2 j T1^3
        condition, t_const, t_cruise, j = CONDITION_NEITHER, 0.0, 0.0, limits.max_jerk
        ratio = 0.5 * d / j
        # Below the normal range (d < ~1e-300 m) 0.5*d/j loses its digits or becomes 0 (a
        # journey of no time that ends short of d): take the cube roots apart instead.
        if ratio >= sys.float_info.min:
            t_jerk = math.cbrt(ratio)
        else:
            t_jerk = math.cbrt(d) / math.cbrt(2.0 * j)
        a_peak, v_peak = j * t_jerk, j * t_jerk * t_jerk
    if not math.isfinite(4.0 * t_jerk + 2.0 * t_const + t_cruise):
        raise ValueError(f'journey of {distance!r} m at these limits takes longer than float64 '
                         'can hold')
    # tuple.__new__ is what Journey._make calls, without its length check.
    return tuple.__new__(Journey, (distance, limits, condition, t_jerk, t_const, t_cruise,
                                   a_peak, v_peak))


def _full_acceleration_constant_time(d, t_jerk, a, sqrt):
    """Condition B's T2 in s for distance(s) ``d`` in m (float or array; ``sqrt`` to match).

    The positive root of T2^2 + 3*T1*T2 + 2*T1^2 - d/a = 0, in the form that does not cancel
    near the B/C boundary (d = 2a^3/j^2, where T2 -> 0); below 0 by rounding there.
    """
    return (2.0 * (d / a - 2.0 * t_jerk * t_jerk)
            / (3.0 * t_jerk + sqrt(t_jerk * t_jerk + 4.0 * d / a)))


def journey_durations(distances, limits):
    """Journey time T in s of each distance in ``distances`` (float64 array of m >= 0).

    Vectorised :func:`plan_journey`: the same thresholds decide the condition, the same
    formulas give T1, T2 and T4, and T = 4*T1 + 2*T2 + T4 as :attr:`Journey.duration` sums
    it, so the two agree to the float step (the cube root of condition C is numpy's here,
    the math module's there: they differ by up to 3 float steps).
    """
    t_jerk = limits.speed_up_jerk_time
    # Condition A everywhere first, then the shorter journeys only: cbrt costs ten times a
    # division, so run it on few.
    time = distances - limits.full_speed_distance
    time /= limits.max_velocity
    time += 4.0 * t_jerk + 2.0 * limits.speed_up_constant_time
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
        tiny = ratio < sys.float_info.min  # as in plan_journey
        if tiny.any():
            t_neither[tiny] = np.cbrt(d_neither[tiny]) / np.cbrt(2.0 * limits.max_jerk)
        time_short[neither] = 4.0 * t_neither
        time[short] = time_short
    return time
