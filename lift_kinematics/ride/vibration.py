"""Vibration figures: peak-to-peak values between zero crossings of a weighted signal.

After ISO 18738-1 as public secondary sources describe it (docs/ride_quality.md): the
weighted signal (Wk for z, Wd for x and y: :mod:`lift_kinematics.ride.filters`) is cut into
half-cycles at its zero crossings; each peak-to-peak value spans two consecutive half-cycles
(crossings 1-3, 2-4, ...: |peak of one| + |peak of the next|); the figures are their maximum
and A95, the 95th percentile. Only whole half-cycles inside a region count.

The z signal is split into constant-acceleration and non-constant-acceleration regions (one
public description: the 1 Hz low-pass of the acceleration, its least-squares slope over a
running 1 s, non-constant where that exceeds 0.3 m/s^3, widened by 0.5 s either side).
"""

from lift_kinematics.ride.filters import lowpass, REGION_CUTOFF
import numpy as np
from scipy import signal

REGION_WINDOW_S = 1.0  # s: the slope's window
REGION_THRESHOLD = 0.3  # m/s^3
REGION_PADDING_S = 0.5  # s
# A least-squares window across a bridged gap is fitted if this fraction of its samples is real.
MIN_REAL_FRACTION = 0.75


def running_slope(values, rate, window_s, real=None):
    """Return the least-squares slope of ``values`` over a running ``window_s`` (units/s).

    The window is centred on each sample (an odd number of samples spanning ``window_s``);
    the first and last half-windows get NaN. With ``real`` (boolean, per sample: False where
    a gap in the signal was bridged), the line is fitted to the real samples of each window
    at their own times, and a window holding fewer than :data:`MIN_REAL_FRACTION` of its
    samples real gets NaN.
    """
    half = int(round(window_s * rate / 2))
    slope = np.full(len(values), np.nan)
    if len(values) <= 2 * half:
        return slope
    if real is None or np.all(real):
        weights = signal.savgol_coeffs(2 * half + 1, 1, deriv=1, delta=1.0 / rate, use='conv')
        slope[half:len(values) - half] = np.convolve(values, weights, mode='valid')
        return slope
    w = np.asarray(real, dtype=np.float64)
    u = np.arange(-half, half + 1, dtype=np.float64)  # samples from the window's centre

    def window_sums(x, kernel):
        return np.correlate(x, kernel, mode='valid')
    s0, s1, s2 = (window_sums(w, u ** k) for k in range(3))
    wx = w * np.where(real, values, 0.0)
    sx, sux = window_sums(wx, np.ones_like(u)), window_sums(wx, u)
    with np.errstate(invalid='ignore', divide='ignore'):
        fitted = (s0 * sux - s1 * sx) / (s0 * s2 - s1 ** 2) * rate
    fitted[s0 < MIN_REAL_FRACTION * (2 * half + 1)] = np.nan
    slope[half:len(values) - half] = fitted
    return slope


def real_fraction(real, rate, window_s):
    """Return, per sample, the fraction of real samples in the ``window_s`` centred on it."""
    half = int(round(window_s * rate / 2))
    return np.convolve(np.asarray(real, dtype=np.float64), np.ones(2 * half + 1),
                       mode='same') / (2 * half + 1)


def non_constant_regions(a, rate, real=None):
    """Return where the acceleration ``a`` (m/s^2) is not constant (boolean, per sample).

    ``real``: as :func:`running_slope` takes it (a window it cannot fit: not constant).
    """
    slope = running_slope(lowpass(a, rate, REGION_CUTOFF), rate, REGION_WINDOW_S, real)
    changing = ~(np.abs(slope) <= REGION_THRESHOLD)  # NaN at the ends: not constant
    pad = int(round(REGION_PADDING_S * rate))
    return np.convolve(changing, np.ones(2 * pad + 1), mode='same') > 0


def peak_to_peak(values, mask):
    """Return the peak-to-peak values (array) of ``values`` over the runs of ``mask``."""
    found = []
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    for lo, hi in zip(np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]):
        x = values[lo:hi]
        positive = x >= 0.0
        crossings = np.nonzero(positive[1:] != positive[:-1])[0] + 1
        if len(crossings) < 3:
            continue
        peaks = np.maximum.reduceat(np.abs(x), crossings)[:-1]  # whole half-cycles
        found.append(peaks[:-1] + peaks[1:])
    return np.concatenate(found) if found else np.array([])


def figures(values, mask):
    """Return {'max_peak_to_peak', 'a95_peak_to_peak'} (m/s^2) over ``mask``, None if none.

    A signal that is exactly 0 over the region has no crossing and no vibration: 0, 0.
    """
    pp = peak_to_peak(values, mask)
    if pp.size:
        return {'max_peak_to_peak': float(pp.max()),
                'a95_peak_to_peak': float(np.percentile(pp, 95))}
    if mask.any() and not np.any(values[mask]):
        return {'max_peak_to_peak': 0.0, 'a95_peak_to_peak': 0.0}
    return None
