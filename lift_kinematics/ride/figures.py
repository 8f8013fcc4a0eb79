"""The figures of one run, after ISO 18738-1 as public secondary sources describe it.

From the run's acceleration (m/s^2; gravity removed: :mod:`lift_kinematics.ride.runs`) on the
motion channel (the 10 Hz two-pole Butterworth):

- velocity by integrating it from rest at the start, with rest at both ends (the integral's
  drift over the run, an error of the rest level, taken out linearly), distance likewise;
- the speed-up is the run up to halfway between the instants 95 % of the maximum speed is
  first reached and last left, the slow-down the rest; ``max_acceleration`` and
  ``max_deceleration`` are the largest acceleration along the direction of travel in the
  speed-up and against it in the slow-down, ``a95_*`` the 95th percentile of |a| over the
  part of each where the speed lies between 5 % and 95 % of its maximum (all magnitudes);
- ``max_jerk``: the largest |slope| of a least-squares line over a running 0.5 s of the
  motion channel, within the run; ``jerks``: the same in each of the four jerk phases,
  split in the middle of the speed-up's plateau (where |a| is within 90 % of its peak), at
  the speed-up's end and in the middle of the slow-down's plateau (j1 starts the speed-up,
  j2 ends it, j3 starts the slow-down, j4 ends it);
- ``max_velocity``; ``v95``: the 95th percentile of the speed from 1 s after 95 % of the
  maximum speed is first reached to 1 s before it is last left (None if that is empty);
- ``flight_time`` = stop - start; ``levelling`` the position 0.5 s after the stop (B3) less
  the target (needs a position signal and the target);
- vibration (:mod:`lift_kinematics.ride.vibration`) from B1 (the car 500 mm from the start)
  to B2 (500 mm before the stop): x and y Wd-weighted, z Wk-weighted in its constant- and
  non-constant-acceleration regions.

A figure that cannot be computed is None and ``missing`` says why, each reason beginning with
the figure's name (``max_jerk: ...``, ``j3: ...``); none is invented.

A signal with bridged gaps (``real``: False at the samples put in a gap by a straight line,
:mod:`lift_kinematics.bags.ride_quality`; the filters need uniform samples) has every figure
taken at its real samples only: the extremes, percentiles and vibration half-cycles over the
real samples, the jerk by least squares on the real samples' own times in each 0.5 s window
(:func:`~lift_kinematics.ride.vibration.running_slope`); a window of the run that holds
fewer than :data:`~lift_kinematics.ride.vibration.MIN_REAL_FRACTION` real samples leaves
``max_jerk`` (and its phase's jerk) None: its largest slope is not known.

A run cut by the signal's end (no stop) whose speed-up is whole (``run.speed_up_end``) has
its speed-up's figures (:func:`speed_up_figures`): ``max_acceleration``, ``a95_acceleration``
(the speed band's maximum the speed reached by the speed-up's end: the cruise speed) and
j1, j2; the rest is None.
"""

from lift_kinematics.ride import filters, vibration
from lift_kinematics.ride.filters import lowpass
import numpy as np
from scipy.integrate import cumulative_trapezoid

JERK_WINDOW_S = 0.5  # s
V95_MARGIN_S = 1.0  # s
BOUNDARY_DISTANCE = 0.5  # m: B1 after the start, B2 before the stop
B0_S = B3_S = 0.5  # s before the start (or the doors' closing) and after the stop
SETTLE_S = 2.0  # s of the signal before B0 the filters start on (at rest)
SPEED_BAND = (0.05, 0.95)  # of the maximum speed: the A95 band
# The jerk phases split in the middle of where |a| is within this fraction of its peak.
PLATEAU_FRACTION = 0.9
MOTION_FIGURES = ('max_acceleration', 'a95_acceleration', 'max_deceleration',
                  'a95_deceleration', 'max_jerk', 'max_velocity', 'v95', 'distance',
                  'flight_time', 'levelling')
AXES = ('x', 'y', 'z')


def _percentile(values):
    """Return the 95th percentile of ``values`` (None if empty)."""
    return float(np.percentile(values, 95)) if values.size else None


def _largest_jerk(name, jerk, where, ti, fraction):
    """Return (the largest of ``jerk`` over ``where``, '') or (None, why) for figure ``name``.

    :param jerk: the running slope's magnitude at the run's samples ``ti`` (NaN: not fitted)
    :param fraction: per sample, the fraction of its window's samples that are real
    """
    if not where.any():
        return None, f'{name}: no sample of the run in this jerk phase'
    unknown = np.flatnonzero(where & np.isnan(jerk))
    if not unknown.size:
        return float(np.max(jerk[where])), ''
    k = unknown[0]
    return None, (f'{name}: the {JERK_WINDOW_S:g} s window at {ti[k]:.3f} s holds '
                  f'{fraction[k]:.1%} of its samples, fewer than '
                  f'{vibration.MIN_REAL_FRACTION:.0%}: its slope is not known')


def _jerks(a, rw, inside, ti, rate, parts):
    """Return ([figure or None per part], reasons): the largest |jerk| over each part.

    :param a: the motion channel over the window (its samples real where ``rw``)
    :param parts: [(figure name, boolean mask over the run's samples ``ti``), ...]
    """
    jerk = np.abs(vibration.running_slope(a, rate, JERK_WINDOW_S, rw)[inside])
    fraction = vibration.real_fraction(rw, rate, JERK_WINDOW_S)[inside]
    values, reasons = [], []
    for name, where in parts:
        value, why = _largest_jerk(name, jerk, where, ti, fraction)
        values.append(value)
        reasons += [why] if why else []
    return values, reasons


def run_figures(t, acceleration, rate, run, position=None, target=None, doors_closing=None,
                series=False, real=None):
    """Return the figures of ``run`` as a dict (see the module docstring).

    :param t: sample times (s), uniform at ``rate`` (Hz; bridged samples included)
    :param acceleration: (n, 3) x, y, z (m/s^2): z the specific force if ``run.gravity`` is
        not 0 (it is subtracted), x and y lateral
    :param run: a complete :class:`~lift_kinematics.ride.runs.Run` (start and stop known)
    :param position: the car's position (m) at ``t``, or None (an accelerometer)
    :param target: the floor's position the run ends at (m), or None
    :param doors_closing: when the doors started closing before the run (s), or None
    :param series: also return the signals drawn by a plot under ``'series'``
    :param real: per sample, False where a gap was bridged (None: every sample is real)
    :return: {figure: value or None, 'jerks': [j1..j4], 'vibration': {...}, 'boundaries':
        {B0..B3}, 'missing': [why, ...]}
    """
    missing = []
    real = np.ones(len(t), dtype=bool) if real is None else np.asarray(real, dtype=bool)
    b0 = run.start - B0_S if doors_closing is None else min(run.start, doors_closing) - B0_S
    b3 = run.stop + B3_S
    window = (t >= b0 - SETTLE_S) & (t <= b3)
    tw, xyz = t[window], np.asarray(acceleration, dtype=np.float64)[window]
    rw = real[window]
    a_z = xyz[:, 2] - run.gravity
    a = lowpass(a_z, rate)
    inside = (tw >= run.start) & (tw <= run.stop)
    ti, ai, ri = tw[inside], a[inside], rw[inside]
    v = cumulative_trapezoid(ai, ti, initial=0.0)
    v -= v[-1] * (ti - ti[0]) / (ti[-1] - ti[0])  # at rest at both ends
    speed = run.sign * v
    travelled = cumulative_trapezoid(speed, ti, initial=0.0)
    v_max = float(speed[ri].max())
    fast = np.nonzero(ri & (speed >= SPEED_BAND[1] * v_max))[0]
    first95, last95 = ti[fast[0]], ti[fast[-1]]
    middle = 0.5 * (first95 + last95)
    band = (speed >= SPEED_BAND[0] * v_max) & (speed <= SPEED_BAND[1] * v_max)
    up, down = (ti <= middle) & ri, (ti > middle) & ri
    along = run.sign * ai
    result = {
        'max_acceleration': float(along[up].max()),
        'a95_acceleration': _percentile(np.abs(ai[up & band])),
        'max_deceleration': float(-along[down].min()),
        'a95_deceleration': _percentile(np.abs(ai[down & band])),
        'max_velocity': v_max,
        'distance': float(travelled[-1]),
        'flight_time': float(run.stop - run.start),
    }
    cruise = (ti >= first95 + V95_MARGIN_S) & (ti <= last95 - V95_MARGIN_S) & ri
    result['v95'] = _percentile(speed[cruise])
    if result['v95'] is None:
        missing.append('v95: less than 2 s at 95 % of the maximum speed')
    near_up = ti[up & (along >= PLATEAU_FRACTION * result['max_acceleration'])]
    near_down = ti[down & (-along >= PLATEAU_FRACTION * result['max_deceleration'])]
    splits = [0.5 * (near_up[0] + near_up[-1]), middle, 0.5 * (near_down[0] + near_down[-1])]
    phases = np.searchsorted(splits, ti, side='right')
    jerks, reasons = _jerks(a, rw, inside, ti, rate, [('max_jerk', np.ones(ti.size, bool))]
                            + [(f'j{k + 1}', phases == k) for k in range(4)])
    result['max_jerk'], result['jerks'] = jerks[0], jerks[1:]
    missing += reasons
    result['levelling'] = None
    if position is None or target is None:
        missing.append('levelling: ' + ('no position signal' if position is None
                                        else 'no target floor'))
    else:
        result['levelling'] = float(np.interp(b3, t, position) - target)
    b1 = float(np.interp(BOUNDARY_DISTANCE, travelled, ti))
    b2 = float(np.interp(travelled[-1] - BOUNDARY_DISTANCE, travelled, ti))
    result['boundaries'] = {'B0': b0, 'B1': b1, 'B2': b2, 'B3': b3}
    result['vibration'] = _vibration(tw, xyz, a_z, rate, b1, b2, travelled[-1], missing, rw)
    result['missing'] = missing
    if series:
        result['series'] = {'t': tw, 'raw': a_z, 'filtered': a, 'speed_t': ti,
                            'speed': speed, 'non_constant': vibration.non_constant_regions(
                                a_z, rate, rw)}
    return result


def _vibration(t, xyz, a_z, rate, b1, b2, distance, missing, real):
    """Return the vibration figures over B1..B2 (None where they cannot be computed).

    Only half-cycles of real samples count (``real``: False where a gap was bridged).
    """
    empty = {axis: None for axis in AXES} | {'z_non_constant': None}
    if rate < filters.VIBRATION_MIN_RATE:
        missing.append(f'vibration: the signal\'s {rate:.4g} Hz is below the weightings\' '
                       f'{filters.VIBRATION_MIN_RATE:g} Hz')
        return empty
    if distance <= 2 * BOUNDARY_DISTANCE:
        missing.append(f'vibration: a run of {distance:.3g} m has no B1..B2 (1 m at least)')
        return empty
    between = (t >= b1) & (t <= b2) & real
    rest = (t < t[0] + 1.0) & real  # the settling time before B0: the lateral axes' rest level
    weighted = {axis: filters.weighted(xyz[:, i] - np.mean(xyz[rest, i]), rate,
                                       filters.AXIS_WEIGHTING[axis])
                for i, axis in enumerate(AXES[:2])}
    weighted['z'] = filters.weighted(a_z, rate, 'Wk')
    changing = vibration.non_constant_regions(a_z, rate, real)
    result = {axis: vibration.figures(weighted[axis], between) for axis in AXES[:2]}
    result['z'] = vibration.figures(weighted['z'], between & ~changing)
    result['z_non_constant'] = vibration.figures(weighted['z'], between & changing)
    for name, value in result.items():
        if value is None:
            missing.append(f'vibration {name}: no whole cycle in its region')
    return result


def speed_up_figures(t, acceleration, rate, run, real=None):
    """Return the figures of the whole speed-up of ``run``, a run cut by the signal's end.

    ``max_acceleration``, ``a95_acceleration`` and ``jerks`` j1, j2 as :func:`run_figures`
    takes them, over the run's start to ``run.speed_up_end``: the velocity integrated from
    rest at the start (no rest at the end to take a drift out by), the speed band's maximum
    the speed at the speed-up's end. Every other figure is None, and ``missing`` says so.
    ``real`` as :func:`run_figures` takes it.
    """
    real = np.ones(len(t), dtype=bool) if real is None else np.asarray(real, dtype=bool)
    b0 = run.start - B0_S
    # Half a jerk window on past the speed-up's end, for the windows up to it.
    window = (t >= b0 - SETTLE_S) & (t <= run.speed_up_end + JERK_WINDOW_S / 2)
    tw, rw = t[window], real[window]
    a = lowpass(np.asarray(acceleration, dtype=np.float64)[window, 2] - run.gravity, rate)
    inside = (tw >= run.start) & (tw <= run.speed_up_end)
    ti, ai, ri = tw[inside], a[inside], rw[inside]
    speed = run.sign * cumulative_trapezoid(ai, ti, initial=0.0)
    v_max = float(speed[ri].max())
    band = (speed >= SPEED_BAND[0] * v_max) & (speed <= SPEED_BAND[1] * v_max) & ri
    along = np.where(ri, run.sign * ai, -np.inf)
    result = {name: None for name in MOTION_FIGURES}
    result['max_acceleration'] = float(along.max())
    result['a95_acceleration'] = _percentile(np.abs(ai[band]))
    near = ti[along >= PLATEAU_FRACTION * result['max_acceleration']]
    split = 0.5 * (near[0] + near[-1])
    jerks, reasons = _jerks(a, rw, inside, ti, rate, [('j1', ti <= split), ('j2', ti > split)])
    result['jerks'] = jerks + [None, None]
    result['vibration'] = None
    result['boundaries'] = {'B0': b0, 'B1': None, 'B2': None, 'B3': None}
    result['missing'] = ['the run is cut by the end of the recording: its speed-up\'s '
                         'figures only (no slow-down, no stop: no deceleration, j3, j4, '
                         'maximum jerk, speed, V95, distance, flight time, levelling or '
                         'vibration)'] + reasons
    return result
