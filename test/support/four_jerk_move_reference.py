"""Independent checks of four-jerk motions from a state: integration, the jerk rule, brute force.

Nothing here uses the library's planner. :func:`integrate` takes a Motion's phases (its
switch times and the jerk of each phase, read at the phase's middle) and integrates them
from the state, exactly per phase of constant jerk; :func:`check` then measures the end
state against the target, every limit, and the rule of which jerk each phase uses.
:func:`brute_force_time` searches the template's switching parameters on a grid for the
fastest motion ahead of the stopping point (a reference for "time-optimal within the
template").
"""

import math

import numpy as np


def integrate(motion):
    """Phases (T, J, then A, V, D at the start) and the end (A, V, D), integrated from the state.

    Each phase of constant jerk J and length T from (A, V, D): A + J T, V + A T + J T^2/2,
    D + V T + A T^2/2 + J T^3/6, in float64 but with the phases taken from the Motion's
    switch times and jerks only.
    """
    edges = np.concatenate(([0.0], motion.switch_times))
    lengths = np.diff(edges)
    jerks = motion.sample(0.5 * (edges[:-1] + edges[1:])).jerk if lengths.size else []
    a, v, d = motion.state.acceleration, motion.state.velocity, motion.state.position
    phases = []
    for t, j in zip(lengths.tolist(), np.atleast_1d(jerks).tolist()):
        phases.append((t, j, a, v, d))
        d = d + t * (v + t * (0.5 * a + j * t / 6.0))
        v = v + t * (a + 0.5 * j * t)
        a = a + j * t
    return phases, (a, v, d)


def _rule_jerk(a_start, a_end, v_mid, j, limits):
    """Return the jerk (m/s^3) the rule names for a phase of jerk ``j``."""
    sign = math.copysign(1.0, v_mid) if v_mid != 0.0 else math.copysign(1.0, a_start or a_end)
    a_mid = sign * 0.5 * (a_start + a_end)
    jerk = sign * j
    j1, j2, j3, j4 = limits.jerks
    if jerk > 0.0:
        return j1 if a_mid > 0.0 else j4
    return j2 if a_mid > 0.0 else j3


class Report(dict):
    """The measures of :func:`check` (m, m/s, m/s^2, relative)."""


def check(motion, target, limits, accept_a=None):
    """Measure a motion: end state error, limit excess, and phases breaking the jerk rule.

    :param accept_a: an acceleration limit to use while A > 0 in the travel frame in place
        of ``max_acceleration`` (a reversing brake's turn), or None
    :return: a Report: ``end`` (max |D - target|, |V|, |A| at the end), ``v_excess``,
        ``a_excess``, ``b_excess`` (the most by which |V|, A > 0 and -A < 0 pass their limit,
        relative; <= 0 when kept), ``rule`` (count of phases whose |J| is not the rule's,
        to 1e-12), ``crossing`` (phases inside which A or V changes sign beyond rounding)
    """
    phases, (a_end, v_end, d_end) = integrate(motion)
    v, a, b = limits.max_velocity, limits.max_acceleration, limits.deceleration
    if accept_a is not None:
        a = max(a, accept_a)
    report = Report(end=max(abs(d_end - target), abs(v_end), abs(a_end)), v_excess=-1.0,
                    a_excess=-1.0, b_excess=-1.0, rule=0, crossing=0)
    scale = max(v, 1.0)
    for t, j, a0, v0, _ in phases:
        a1 = a0 + j * t
        v1 = v0 + t * (a0 + 0.5 * j * t)
        speeds = [v0, v1]
        if j != 0.0 and 0.0 < -a0 / j < t:
            speeds.append(v0 - 0.5 * a0 * a0 / j)
        report['v_excess'] = max(report['v_excess'], max(map(abs, speeds)) / v - 1.0)
        tolerance = 1e-9 * scale
        if a0 * a1 < 0.0 and min(abs(a0), abs(a1)) > 1e-9:
            report['crossing'] += 1
        if min(speeds) < -tolerance and max(speeds) > tolerance:
            report['crossing'] += 1
        v_mid = v0 + 0.5 * t * (a0 + 0.25 * j * t)
        sign = math.copysign(1.0, v_mid) if abs(v_mid) > tolerance else math.copysign(
            1.0, (a0 + a1) or 1.0)
        for x in (sign * a0, sign * a1):
            if x > 0.0:
                report['a_excess'] = max(report['a_excess'], x / a - 1.0)
            else:
                report['b_excess'] = max(report['b_excess'], -x / b - 1.0)
        if j != 0.0 and t > 0.0:  # (a phase shorter than the time's float step has t = 0)
            named = _rule_jerk(a0, a1, v_mid, j, limits)
            if abs(abs(j) - named) > 1e-12 * named:
                report['rule'] += 1
    return report


def _ramp(a_from, a_to, jerks):
    """Phases (T, J) of the rule taking A from ``a_from`` to ``a_to`` (arrays), split at 0.

    Rising: j4 below 0, j1 above; falling: j2 above 0, j3 below. Four phases, some of length
    0: rising below 0, rising above 0, falling above 0, falling below 0.
    """
    j1, j2, j3, j4 = jerks
    lo, hi = np.minimum(a_from, a_to), np.maximum(a_from, a_to)
    rising = a_to >= a_from
    below = np.clip(np.minimum(hi, 0.0) - lo, 0.0, None)  # the span of A below 0
    above = np.clip(hi - np.maximum(lo, 0.0), 0.0, None)
    zero = np.zeros_like(lo)
    return [(np.where(rising, below / j4, zero), j4 * rising),
            (np.where(rising, above / j1, zero), j1 * rising),
            (np.where(rising, zero, above / j2), -j2 * ~rising),
            (np.where(rising, zero, below / j3), -j3 * ~rising)]


def _run(phases, a, v, d):
    """Integrate (T, J) phases (arrays) from (a, v, d); the smallest V met, and the end."""
    v_min = v.copy()
    for t, j in phases:
        with np.errstate(divide='ignore', invalid='ignore'):
            vertex = np.where(j != 0.0, -a / np.where(j != 0.0, j, 1.0), -1.0)
        inside = (vertex > 0.0) & (vertex < t)
        v_vertex = np.where(inside, v + vertex * (a + 0.5 * j * vertex), v)
        d = d + t * (v + t * (0.5 * a + j * t / 6.0))
        v = v + t * (a + 0.5 * j * t)
        a = a + j * t
        v_min = np.minimum(v_min, np.minimum(v, v_vertex))
    return a, v, d, v_min


def _template(v0, a0, a1, h1, a2, limits):
    """Return the template ahead from (v0, a0) without cruise, over arrays.

    (time s, distance m, V at A = 0, V min, h2): h2 makes the end velocity 0 (NaN where it
    cannot).
    """
    jerks = limits.jerks
    zero = np.zeros_like(a1)
    first = _ramp(a0 + zero, a1, jerks) + [(h1, 0.0 * zero)]
    a, v, d, v_min = _run(first, a0 + zero, v0 + zero, zero)
    fall_pos = _ramp(a, np.where(a > 0.0, 0.0, a), jerks)
    a, v, d, m = _run(fall_pos, a, v, d)  # A > 0 brought to 0: V at the crossing
    v_min, vp = np.minimum(v_min, m), v
    rest = _ramp(a, -a2, jerks)
    a, v, d, m = _run(rest, a, v, d)
    v_min = np.minimum(v_min, m)
    last = a2 / jerks[3]
    v_last = 0.5 * a2 * last  # V lost in the final +j4 phase
    h2 = (v - v_last) / a2
    d = d + h2 * (v - 0.5 * a2 * h2)
    v = v - a2 * h2
    d = d + last * (v - a2 * last / 2.0 + jerks[3] * last * last / 6.0)
    time = sum(t for t, _ in first) + sum(t for t, _ in fall_pos) + sum(t for t, _ in rest)
    time = time + h2 + last
    return time, d, vp, v_min, np.where(h2 >= -1e-12, np.maximum(h2, 0.0), np.nan)


def brute_force_time(v0, a0, distance, limits, grid=35):
    """Fastest time (s) found on a grid of the template ahead of the stopping point, or inf.

    Travel frame (v0 >= 0). The grid: the peak acceleration a1 (from min(a0, 0) to a), its
    hold h1 and the peak deceleration a2 (up to b); the hold at -a2 ends at rest, and a cruise
    at the speed where A crosses 0 downward (when a1 > 0) takes the rest of ``distance``; a
    member with a1 <= 0 must reach ``distance`` by its hold h1 at a1 (found by bisection).
    Kept: |V| <= v, V >= 0 throughout, A within a and b, the cruise >= 0.
    """
    v, a, b = limits.max_velocity, limits.max_acceleration, limits.deceleration
    best = math.inf
    a1 = np.linspace(max(a0, 0.0), a, grid)
    gain = max(v - v0, 0.0) / max(a, 1e-12)
    h1 = np.linspace(0.0, gain, grid)
    a2 = np.linspace(b / grid, b, grid)
    A1, H1, A2 = (x.ravel() for x in np.meshgrid(a1, h1, a2, indexing='ij'))
    time, d, vp, v_min, h2 = _template(v0, a0, A1, H1, A2, limits)
    cruise = (distance - d) / np.where(vp > 0.0, vp, np.nan)
    ok = (np.isfinite(h2) & (vp <= v * (1 + 1e-12)) & (v_min >= -1e-12) & (cruise >= 0.0))
    if ok.any():
        best = float(np.min((time + cruise)[ok]))
    if a0 < 0.0:  # easing the braking: a1 in [a0, 0], h1 by bisection on the distance
        A1, A2 = (x.ravel() for x in np.meshgrid(np.linspace(a0, 0.0, 2 * grid),
                                                 np.linspace(b / grid, b, 2 * grid),
                                                 indexing='ij'))
        lo, hi = np.zeros_like(A1), np.full_like(A1, 2.0 * (v0 + 1.0) / max(-a0, 1e-9) + 10.0)
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            _, d, _, v_min, h2 = _template(v0, a0, A1, mid, A2, limits)
            short = (d < distance) & np.isfinite(h2) & (v_min >= 0.0)
            lo, hi = np.where(short, mid, lo), np.where(short, hi, mid)
        time, d, _, v_min, h2 = _template(v0, a0, A1, lo, A2, limits)
        ok = (np.isfinite(h2) & (v_min >= -1e-12) & (np.abs(d - distance) <= 1e-9 * (
            1.0 + abs(distance))) & (-A1 <= b) & (A2 >= -A1))
        if ok.any():
            best = min(best, float(np.min(time[ok])))
    return best
