"""Rest-to-rest journeys with four jerks and a deceleration limit: the cases, exactly.

The upward template (downward is its mirror) is seven phases, any of them of zero length:

    +j1, 0, -j2, 0 (cruise), -j3, 0, +j4      (phase lengths T1..T7, s)

with |A| <= a (``max_acceleration``) while speeding up, <= b (``max_deceleration``) while
slowing down, and |V| <= v. Both halves are a *speed change* between rest and the peak speed
vp: the speed-up rises with j1, falls with j2, limit a; the slow-down, read backwards in time
from the stop, is a speed-up that rises with j4, falls with j3, limit b. A speed change with
rise jerk ja, fall jerk jb and limit l (docs/four_jerks.md derives it):

- k = (1/ja + 1/jb)/2 (s^3/m): a pulse of peak acceleration ap gains k*ap^2 in its ramps;
- w = l^2 k (m/s): from this peak speed on the pulse has a constant phase (ap = l);
- below w, a *ramp*: ap = sqrt(vp/k), distance c*vp^(3/2) with
  c = k^(-3/2) (1/(6 ja^2) + 1/(2 ja jb) + 1/(3 jb^2));
- from w on, *flat*: distance A vp^2 + B vp + C with A = 1/(2l), B = l/(2jb),
  C = l^3 (1/ja^2 - 1/jb^2)/24, and time vp/l + l k.

The journey's distance D(vp) is the sum of the two halves, increasing in vp, so the peak
speed of distance d is decided by D at the sorted speeds w_lo <= w_hi (capped at v) and at v,
the thresholds, computed once per limit set (:class:`Template`):

- d >= D(v): full speed, a cruise of (d - D(v))/v (condition A);
- D(w_hi) <= d: both halves flat: a quadratic in vp, closed form (condition B);
- D(w_lo) <= d: one half flat, one a ramp: a quartic in s = sqrt(vp), increasing; its root
  bracketed by the case's thresholds, found by Newton steps kept inside the bracket to the
  last float step (condition B);
- below: both ramps: D = (c_up + c_down) s^3, s by a cube root (condition C).

Each case's peak speed is kept inside the case's interval of vp, so a distance at a
threshold or a float step beside it keeps every limit. numpy only; SI, float64.
"""

import math
import sys
from typing import Callable, NamedTuple

import numpy as np

_SMALLEST_DISTANCE = math.ulp(0.0)
_SMALLEST_NORMAL = sys.float_info.min
# Most steps of the mixed case's solver: a step that is not Newton's halves the bracket, and
# 1075 + 53 halvings leave no float strictly inside any bracket of positive floats.
_MAX_STEPS = 1100

CASE_FULL_SPEED = 'full speed'
CASE_BOTH_FLAT = 'both flat'
CASE_MIXED = 'mixed'
CASE_BOTH_RAMPS = 'both ramps'


class SpeedChange(NamedTuple):
    """One half of a journey: a speed change between rest and the peak speed vp.

    The speed-up is (j1, j2, a); the slow-down, read backwards from the stop, is (j4, j3, b).
    """

    rise_jerk: float  # ja, m/s^3: the jerk that raises |A| from 0
    fall_jerk: float  # jb, m/s^3: the jerk that brings |A| back to 0 at vp
    limit: float  # l, the acceleration limit of this half, m/s^2
    k: float  # (1/ja + 1/jb)/2, s^3/m
    root_k: float  # sqrt(k)
    flat_speed: float  # w = l^2 k, m/s: a constant-acceleration phase from this vp on
    ramp: float  # c: distance c*vp^(3/2) below w, m
    quadratic: tuple[float, float, float]  # (A, B, C): distance A vp^2 + B vp + C from w on

    @classmethod
    def of(cls, rise_jerk: float, fall_jerk: float, limit: float) -> 'SpeedChange':
        """Derive the speed change's constants from its jerks (m/s^3) and limit (m/s^2)."""
        x, y = 1.0 / rise_jerk, 1.0 / fall_jerk
        k = 0.5 * (x + y)
        root_k = math.sqrt(k)
        shape = x * x / 6.0 + x * y / 2.0 + y * y / 3.0
        return cls(rise_jerk, fall_jerk, limit, k, root_k, limit * limit * k,
                   shape / (k * root_k),
                   (0.5 / limit, 0.5 * limit * y,
                    limit * limit * limit * (x - y) * (x + y) / 24.0))

    def distance(self, vp: float) -> float:
        """Distance of the speed change to the peak speed ``vp`` (m/s), m."""
        if vp >= self.flat_speed:
            a2, a1, a0 = self.quadratic
            return (a2 * vp + a1) * vp + a0
        return self.ramp * vp * math.sqrt(vp)

    def phases(self, vp: float, s: float) -> tuple[float, float, float, float]:
        """Phase lengths (rise, constant, fall; s) and peak |A| (m/s^2) of the change to ``vp``.

        :param s: sqrt(vp), as the case computed it (a ramp's peak is s/sqrt(k))
        """
        if vp >= self.flat_speed:
            peak = self.limit
            constant = (vp - self.flat_speed) / peak
        else:
            peak = min(s / self.root_k, self.limit)
            constant = 0.0
        return peak / self.rise_jerk, constant, peak / self.fall_jerk, peak


class Template(NamedTuple):
    """The four-jerk template of one limit set: its halves and its thresholds, derived once.

    The thresholds (m) never decrease: ``both_ramps_below`` <= ``both_flat_from`` <=
    ``full_speed_distance``, and each is at least the smallest float.
    """

    max_velocity: float  # v, m/s
    up: SpeedChange  # (j1, j2, a)
    down: SpeedChange  # (j4, j3, b), read backwards from the stop
    flat_first: SpeedChange  # the half with the lower w: flat in the mixed case
    ramp_last: SpeedChange  # the other half: a ramp in the mixed case
    low_speed: float  # min(w_lo, v), m/s
    high_speed: float  # min(w_hi, v), m/s
    both_ramps_below: float  # D(min(w_lo, v)), m: below it both halves are ramps
    both_flat_from: float  # D(min(w_hi, v)), m: from it both halves are flat
    full_speed_distance: float  # D(v), m: from it the car cruises at v
    full_speed_phases: tuple[float, ...]  # T1, T2, T3, 0, T5, T6, T7 at vp = v, s
    full_speed_peaks: tuple[float, float]  # peak acceleration and deceleration at v, m/s^2
    full_speed_time: float  # T1 + T2 + T3 + T5 + T6 + T7 at vp = v, s

    @classmethod
    def of(cls, v: float, a: float, b: float, jerks: tuple[float, float, float, float]
           ) -> 'Template':
        """Derive the template of v (m/s), a, b (m/s^2) and j1..j4 (m/s^3)."""
        j1, j2, j3, j4 = jerks
        up, down = SpeedChange.of(j1, j2, a), SpeedChange.of(j4, j3, b)
        flat_first, ramp_last = (up, down) if up.flat_speed <= down.flat_speed else (down, up)
        low, high = min(flat_first.flat_speed, v), min(ramp_last.flat_speed, v)
        full = up.distance(v) + down.distance(v)
        # At w a half's two forms meet; each threshold is the form of the case above it.
        both_ramps = (up.ramp + down.ramp) * low * math.sqrt(low)
        both_flat = flat_first.distance(high) + ramp_last.distance(high)
        full = max(full, _SMALLEST_DISTANCE)
        both_flat = max(min(both_flat, full), _SMALLEST_DISTANCE)
        both_ramps = max(min(both_ramps, both_flat), _SMALLEST_DISTANCE)
        s = math.sqrt(v)
        t1, t2, t3, peak_up = up.phases(v, s)
        t7, t6, t5, peak_down = down.phases(v, s)
        phases = (t1, t2, t3, 0.0, t5, t6, t7)
        return cls(v, up, down, flat_first, ramp_last, low, high, both_ramps, both_flat, full,
                   phases, (peak_up, peak_down), sum_phases(phases))

    def case(self, d: float) -> str:
        """Return the case of a journey of |d| = ``d`` m (the module docstring's list)."""
        if d >= self.full_speed_distance:
            return CASE_FULL_SPEED
        if d >= self.both_flat_from:
            return CASE_BOTH_FLAT
        if d >= self.both_ramps_below:
            return CASE_MIXED
        return CASE_BOTH_RAMPS

    def peak_speed(self, d: float, case: str) -> tuple[float, float]:
        """Return the peak speed vp (m/s) and sqrt(vp) of ``d`` m >= 0 in ``case`` (no cruise).

        Kept inside the case's interval of vp, so the case's halves keep their form.
        """
        if case == CASE_BOTH_FLAT:
            (a2, a1, a0), (b2, b1, b0) = self.up.quadratic, self.down.quadratic
            vp = _quadratic_root(a2 + b2, a1 + b1, d - (a0 + b0), math.sqrt)
            vp = min(max(vp, self.high_speed), self.max_velocity)
            return vp, math.sqrt(vp)
        if case == CASE_MIXED:
            s = _mixed_root(d, self.flat_first, self.ramp_last, math.sqrt(self.low_speed),
                            math.sqrt(self.high_speed))
            # s*s of the bracket's ends can round past them: keep vp in the case.
            return min(max(s * s, self.low_speed), self.high_speed), s
        ratio = d / (self.up.ramp + self.down.ramp)
        # Below the normal range the ratio loses its digits: take the cube roots apart.
        s = (math.cbrt(ratio) if ratio >= _SMALLEST_NORMAL
             else math.cbrt(d) / math.cbrt(self.up.ramp + self.down.ramp))
        s = min(s, math.sqrt(self.low_speed))
        return min(s * s, self.low_speed), s

    def phases(self, d: float) -> tuple[str, tuple[float, ...], float, float, float]:
        """Case, T1..T7 (s), peak acceleration, deceleration (m/s^2) and speed of |d| = ``d``."""
        case = self.case(d)
        if case == CASE_FULL_SPEED:
            t1, t2, t3, _, t5, t6, t7 = self.full_speed_phases
            return (case, (t1, t2, t3, (d - self.full_speed_distance) / self.max_velocity,
                           t5, t6, t7), *self.full_speed_peaks, self.max_velocity)
        vp, s = self.peak_speed(d, case)
        t1, t2, t3, peak_up = self.up.phases(vp, s)
        t7, t6, t5, peak_down = self.down.phases(vp, s)
        return case, (t1, t2, t3, 0.0, t5, t6, t7), peak_up, peak_down, vp

    def durations(self, d: np.ndarray) -> np.ndarray:
        """Journey time T (s) of each |d| in ``d`` (float64 array, m >= 0), vectorised.

        The same cases, formulas and sums as :meth:`phases` and the journey's duration; the
        mixed root by the same bracketed Newton steps, all elements at once.
        """
        time = d - self.full_speed_distance
        time /= self.max_velocity
        time += self.full_speed_time
        short = d < self.full_speed_distance
        if not short.any():
            return time
        ds = d[short]
        vp = np.empty_like(ds)
        s = np.empty_like(ds)
        flat = ds >= self.both_flat_from
        mixed = ~flat & (ds >= self.both_ramps_below)
        ramps = ~flat & ~mixed
        if flat.any():
            (a2, a1, a0), (b2, b1, b0) = self.up.quadratic, self.down.quadratic
            root = _quadratic_root(a2 + b2, a1 + b1, ds[flat] - (a0 + b0), np.sqrt)
            vp[flat] = np.minimum(np.maximum(root, self.high_speed), self.max_velocity)
            s[flat] = np.sqrt(vp[flat])
        if mixed.any():
            s[mixed] = _mixed_roots(ds[mixed], self.flat_first, self.ramp_last,
                                    math.sqrt(self.low_speed), math.sqrt(self.high_speed))
            vp[mixed] = np.minimum(np.maximum(s[mixed] * s[mixed], self.low_speed),
                                   self.high_speed)
        if ramps.any():
            c = self.up.ramp + self.down.ramp
            dr = ds[ramps]
            ratio = dr / c
            root = np.cbrt(ratio)
            tiny = ratio < _SMALLEST_NORMAL
            if tiny.any():
                root[tiny] = np.cbrt(dr[tiny]) / np.cbrt(c)
            s[ramps] = np.minimum(root, math.sqrt(self.low_speed))
            vp[ramps] = np.minimum(s[ramps] * s[ramps], self.low_speed)
        t1, t2, t3 = _phases_array(self.up, vp, s)
        t7, t6, t5 = _phases_array(self.down, vp, s)
        time[short] = sum_phases((t1, t2, t3, 0.0, t5, t6, t7))
        return time


def sum_phases(phases):
    """T1 + ... + T7 in this order (s; floats or arrays): the journey's duration."""
    t1, t2, t3, t4, t5, t6, t7 = phases
    return t1 + t2 + t3 + t4 + t5 + t6 + t7


def _phases_array(change, vp, s):
    """:meth:`SpeedChange.phases` over arrays: rise, constant and fall lengths, s."""
    flat = vp >= change.flat_speed
    peak = np.where(flat, change.limit, np.minimum(s / change.root_k, change.limit))
    constant = np.where(flat, (vp - change.flat_speed) / change.limit, 0.0)
    return peak / change.rise_jerk, constant, peak / change.fall_jerk


def _quadratic_root(a2, a1, c, sqrt: Callable):
    """Return the positive root vp of a2 vp^2 + a1 vp - c = 0 (c > 0), without canceling."""
    return 2.0 * c / (a1 + sqrt(a1 * a1 + 4.0 * a2 * c))


def _mixed_residual(s, d, flat, ramp):
    """D(s^2) - d (m) and its derivative in s for the mixed case (floats or arrays)."""
    a2, a1, a0 = flat.quadratic
    c = ramp.ramp
    s2 = s * s
    return (((a2 * s2 + a1) * s2 + a0 + c * s2 * s) - d,
            (4.0 * a2 * s2 + 2.0 * a1) * s + 3.0 * c * s2)


def _mixed_root(d, flat, ramp, lo, hi):
    """Return s = sqrt(vp) in [lo, hi] of the mixed case's journey of ``d`` m (Newton, bracketed).

    D(s^2) is increasing and convex, and its value at ``lo`` and ``hi`` (the case's
    thresholds, s) are below and above d. The steps start above the root: at ``hi`` or at
    the root of both halves as ramps, (d/(c_up + c_down))^(1/3), if lower (a flat half goes
    further than a ramp to the same vp), from where Newton's steps fall to the root without
    passing it (but by rounding); each is Newton's unless it leaves the bracket, then a
    bisection; the bracket shrinks to the root, and the steps stop at Newton's fixed point
    or when no float is left strictly inside the bracket.
    """
    s = min(max(math.cbrt(d / (flat.ramp + ramp.ramp)), lo), hi)
    for _ in range(_MAX_STEPS):
        f, slope = _mixed_residual(s, d, flat, ramp)
        if f == 0.0:
            return s
        if f > 0.0:
            hi = s
        else:
            lo = s
        step = s - f / slope
        if step == s:  # Newton's fixed point: within a float step of the root
            return s
        if not lo < step < hi:
            step = 0.5 * (lo + hi)
            if not lo < step < hi:  # lo and hi adjacent floats: the nearer one
                f_lo = abs(_mixed_residual(lo, d, flat, ramp)[0])
                return lo if f_lo <= abs(_mixed_residual(hi, d, flat, ramp)[0]) else hi
        s = step
    return s


def _mixed_roots(d, flat, ramp, lo, hi):
    """:func:`_mixed_root` of each distance in ``d`` (float64 array, m), all at once."""
    s = np.minimum(np.maximum(np.cbrt(d / (flat.ramp + ramp.ramp)), lo), hi)
    lo = np.full_like(d, lo)
    hi = np.full_like(d, hi)
    active = np.ones(d.shape, dtype=bool)
    for _ in range(_MAX_STEPS):
        f, slope = _mixed_residual(s, d, flat, ramp)
        zero = f == 0.0
        hi = np.where(f > 0.0, s, hi)
        lo = np.where(f < 0.0, s, lo)
        with np.errstate(divide='ignore', invalid='ignore'):
            step = s - f / slope
        fixed = step == s
        outside = ~fixed & ~((lo < step) & (step < hi))
        step = np.where(outside, 0.5 * (lo + hi), step)
        adjacent = outside & ~((lo < step) & (step < hi))
        if adjacent.any():
            f_lo = np.abs(_mixed_residual(lo, d, flat, ramp)[0])
            f_hi = np.abs(_mixed_residual(hi, d, flat, ramp)[0])
            step = np.where(adjacent, np.where(f_lo <= f_hi, lo, hi), step)
        done = zero | adjacent | fixed
        s = np.where(active & ~zero, step, s)
        active &= ~done
        if not active.any():
            break
    return s
