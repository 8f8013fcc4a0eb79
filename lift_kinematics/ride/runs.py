"""The runs of a lift in a vertical acceleration signal: rest, speed-up, slow-down, rest.

A run is a pulse of acceleration followed by one of the opposite sign after which the car is
at rest again (the speed, the pulses' integral, back near 0: taken up to
:data:`REST_AFTER_S` after the second pulse, or where the next pulse begins if that is sooner,
since a car may leave again the instant it stopped); an up run's first pulse is up (z up
positive). Pulses are where the motion channel (:func:`~lift_kinematics.ride.filters.lowpass`
at 10 Hz) leaves rest by more than :data:`PULSE_FRACTION` of the signal's largest
acceleration, for at least :data:`MIN_PULSE_S`.

Its start is the instant the acceleration leaves its rest level, its stop the instant it
re-enters it: the line fitted (least squares) to the motion channel where it climbs from 20 %
to 60 % of the pulse's peak (the first pulse's rising edge, the last pulse's falling one),
extended to the rest level; less the motion filter's lag behind a ramp, sqrt(2) / (2 pi
10 Hz) = 22.5 ms (a two-pole Butterworth's). A jerk-limited start leaves rest along a ramp,
so this finds its start to a fraction of a sample, where a threshold on the speed or the
acceleration would find it late by the time the ramp takes to reach the threshold.

An accelerometer gives the specific force (gravity included): its rest level is gravity,
taken per run as the mean of the samples over the rest before it (:data:`REST_S`, ending
:data:`REST_GAP_S` before the start and beginning no sooner than :data:`REST_GAP_S` after
the previous run's stop; at least :data:`MIN_REST_S`, else not taken); the pulses are found
about the signal's median.
"""

from dataclasses import dataclass, replace
import math
from typing import Optional

from lift_kinematics.ride.filters import lowpass, MOTION_CUTOFF
import numpy as np

PULSE_FRACTION = 0.25  # of the largest |acceleration| of the signal
MIN_PULSE_S = 0.1  # s: shorter excursions (a ringing car's half-cycles) are no pulse
MIN_ACCELERATION = 0.05  # m/s^2: a signal whose largest |acceleration| is below holds no run
EDGE = (0.2, 0.6)  # the part of an edge the line is fitted to, as fractions of its peak
RAMP_LAG = math.sqrt(2.0) / (2.0 * math.pi * MOTION_CUTOFF)  # s: the motion filter's
REST_S, REST_GAP_S = 1.0, 0.1  # s: the rest gravity is taken from, and its gap to the start
MIN_REST_S = 0.25  # s: the least rest before a run that gravity may be taken from
# The speed at the end of a pulse pair, as a fraction of its peak, below which it is at rest,
# taken REST_AFTER_S after the slow-down pulse (or where the next pulse begins, if sooner).
REST_SPEED_FRACTION = 0.1
REST_AFTER_S = 1.0  # s


@dataclass(frozen=True)
class Run:
    """One run found in a signal (times in s of the signal's clock).

    ``start`` is None for a run cut by the signal's beginning, ``stop`` for one cut by its
    end; ``gravity`` is the rest level subtracted (m/s^2; 0 for a kinematic signal), None
    where no rest before the run was long enough to take it from.
    """

    direction: str  # 'up' or 'down'
    start: Optional[float]
    stop: Optional[float]
    gravity: Optional[float]
    first_peak: float  # s: the first pulse's peak (the speed-up's)
    last_peak: float  # s: the last pulse's peak (the slow-down's)
    # s: a run cut by the signal's end: where its speed-up ended (the acceleration back at
    # its rest level, found as the start is), None if the signal ends before that, or for
    # a complete run
    speed_up_end: Optional[float] = None

    @property
    def sign(self):
        """+1 for an up run, -1 for a down run."""
        return 1.0 if self.direction == 'up' else -1.0


def _pulses(a, rate):
    """Return the pulses of ``a`` as (first index, end index, sign), in time order."""
    peak = np.max(np.abs(a))
    if not peak >= MIN_ACCELERATION:
        return []
    sign = np.where(a > PULSE_FRACTION * peak, 1, np.where(a < -PULSE_FRACTION * peak, -1, 0))
    edges = np.nonzero(np.diff(sign))[0] + 1
    bounds = np.concatenate(([0], edges, [len(a)]))
    return [(int(lo), int(hi), int(sign[lo])) for lo, hi in zip(bounds[:-1], bounds[1:])
            if sign[lo] and hi - lo >= MIN_PULSE_S * rate]


def _edge_instant(t, a, sign, lo, hi, rising):
    """Return where the line fitted to the edge of the pulse ``a[lo:hi]`` meets 0 (s).

    ``rising``: the edge before the pulse's peak (searched back from it), else after it.
    None if the edge is not in the signal (the pulse touches its end).
    """
    s = sign * a
    peak = lo + int(np.argmax(s[lo:hi]))
    low, high = EDGE[0] * s[peak], EDGE[1] * s[peak]
    if rising:
        below = np.nonzero(s[:peak] < low)[0]
        if not below.size:
            return None
        first = below[-1] + 1
        edge = np.arange(first, peak)
    else:
        below = np.nonzero(s[peak:] < low)[0]
        if not below.size:
            return None
        edge = np.arange(peak, peak + below[0])
    edge = edge[(s[edge] >= low) & (s[edge] <= high)]
    if edge.size < 2:
        return None
    slope, intercept = np.polyfit(t[edge], s[edge], 1)
    return -intercept / slope - RAMP_LAG


def find_runs(t, z, rate, specific_force):
    """Return the :class:`Run` s in the vertical signal ``z`` (m/s^2) sampled at ``t`` (s).

    :param rate: the sample rate (Hz); ``t`` uniform at it
    :param specific_force: ``z`` is an accelerometer's (gravity included), else a kinematic
        acceleration (rest level 0)
    """
    t = np.asarray(t, dtype=np.float64)
    z = np.asarray(z, dtype=np.float64)
    level = float(np.median(z)) if specific_force else 0.0
    a = lowpass(z - level, rate)
    pulses = _pulses(a, rate)
    runs, k, rest_from = [], 0, None
    dt = 1.0 / rate
    while k < len(pulses):
        lo, hi, sign = pulses[k]
        paired = k + 1 < len(pulses) and pulses[k + 1][2] == -sign
        if paired:
            lo2, hi2, _ = pulses[k + 1]
            # The speed after the slow-down: up to REST_AFTER_S on, but never into the next
            # pulse (the next run's speed-up, where the car leaves again at once).
            end = min(len(a), hi2 + int(REST_AFTER_S * rate),
                      pulses[k + 2][0] if k + 2 < len(pulses) else len(a))
            speed = np.cumsum(a[lo:end]) * dt
            paired = abs(speed[-1]) <= REST_SPEED_FRACTION * np.max(np.abs(speed))
            if not paired and hi2 + int(REST_AFTER_S * rate) > len(a):
                # The signal ends in the slow-down or before the car is seen at rest: a run
                # cut by the end (its direction the speed-up's).
                runs.append(_cut_run(t, a, z, level, specific_force, sign, lo, hi, rest_from))
                break
        if not paired:  # a speed-up the signal ends in, else a motion that is not a run
            if k == len(pulses) - 1:
                runs.append(_cut_run(t, a, z, level, specific_force, sign, lo, hi, rest_from))
            rest_from = t[hi - 1]
            k += 1
            continue
        start = _edge_instant(t, a, sign, lo, hi, True)
        stop = _edge_instant(t, a, -sign, lo2, hi2, False)
        runs.append(_run(t, z, level, specific_force, sign, start, stop,
                         t[lo + np.argmax(sign * a[lo:hi])],
                         t[lo2 + np.argmax(-sign * a[lo2:hi2])], rest_from))
        rest_from = stop if stop is not None else t[hi2 - 1]
        k += 2
    return runs


def _cut_run(t, a, z, level, specific_force, sign, lo, hi, rest_from):
    """Return the Run of the pulse ``a[lo:hi]``, a speed-up the signal's end cuts short of rest.

    Its ``speed_up_end`` is where that pulse's falling edge meets the rest level, if the
    signal holds the edge and goes on past it.
    """
    start = _edge_instant(t, a, sign, lo, hi, True)
    end = _edge_instant(t, a, sign, lo, hi, False) if hi < len(a) else None
    run = _run(t, z, level, specific_force, sign, start, None,
               t[lo + np.argmax(sign * a[lo:hi])], t[-1], rest_from)
    if end is not None and end < t[-1]:
        run = replace(run, speed_up_end=float(end))
    return run


def _run(t, z, level, specific_force, sign, start, stop, first_peak, last_peak, rest_from):
    """Return a Run, with gravity from the rest before ``start`` (or None).

    The rest is at most :data:`REST_S` long, ends :data:`REST_GAP_S` before ``start`` and
    begins :data:`REST_GAP_S` after ``rest_from`` (the previous motion's end, s; None: the
    signal's beginning), so a run that follows another at once has no rest to take it from.
    """
    gravity = 0.0
    if specific_force:
        gravity = None
        if start is not None:
            first = start - REST_GAP_S - REST_S
            if rest_from is not None:
                first = max(first, rest_from + REST_GAP_S)
            rest = (t >= first) & (t <= start - REST_GAP_S)
            if rest.sum() >= MIN_REST_S * (len(t) - 1) / (t[-1] - t[0]):
                gravity = float(np.mean(z[rest]))
    return Run('up' if sign > 0 else 'down', start, stop, gravity, float(first_peak),
               float(last_peak))
