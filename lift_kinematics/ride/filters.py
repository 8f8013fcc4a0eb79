"""The filters of a ride-quality measurement, designed with scipy.signal (no hand-rolled IIR).

- The motion channel: a two-pole Butterworth low-pass at 10 Hz (``scipy.signal.butter``,
  whose cutoff is pre-warped: -3 dB at 10 Hz at any rate), after ISO 18738-1 as public
  secondary sources describe it (docs/ride_quality.md).
- The vibration weightings Wk (vertical, z) and Wd (horizontal, x and y) of ISO 2631-1
  (Annex A; the same in ISO 8041): the product of the band limits (two-pole Butterworth
  high-pass at f1 = 0.4 Hz, low-pass at f2 = 100 Hz), the acceleration-velocity transition
  (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2) and, for Wk, the upward step
  (1 + s/(Q5 w5) + s^2/w5^2) / (1 + s/(Q6 w6) + s^2/w6^2) (w5/w6)^2: analog prototypes made
  digital by the bilinear transform (``scipy.signal.bilinear``). Its frequency warping puts
  the digital gain at f where the analog one is at (fs / pi) tan(pi f / fs): 1.3 % higher at
  63 Hz sampled at 1 kHz.
- The region filter: a two-pole Butterworth low-pass at 1 Hz (the constant-acceleration
  regions' signal).

Every filter runs forward only (causal, as an analyser's), on a signal at rest at its start.
"""

import math

import numpy as np
from scipy import signal

MOTION_CUTOFF = 10.0  # Hz
REGION_CUTOFF = 1.0  # Hz
# Hz: the lowest sample rates: the motion channel's cutoff well below Nyquist (four samples
# a period at 10 Hz), and the weightings' band (to their 100 Hz band limit) sampled.
MOTION_MIN_RATE = 40.0
VIBRATION_MIN_RATE = 200.0
# ISO 2631-1 Table A.2: the weightings' parameters (Hz and quality factors).
WEIGHTINGS = {
    'Wk': {'f1': 0.4, 'f2': 100.0, 'f3': 12.5, 'f4': 12.5, 'q4': 0.63,
           'f5': 2.37, 'q5': 0.91, 'f6': 3.35, 'q6': 0.91},
    'Wd': {'f1': 0.4, 'f2': 100.0, 'f3': 2.0, 'f4': 2.0, 'q4': 0.63},
}
AXIS_WEIGHTING = {'x': 'Wd', 'y': 'Wd', 'z': 'Wk'}


def analog_weighting(name):
    """Return (b, a): the analog prototype of weighting ``name`` ('Wk' or 'Wd') in s (rad/s)."""
    p = WEIGHTINGS[name]
    w = {key: 2.0 * math.pi * value for key, value in p.items() if key.startswith('f')}
    sqrt2 = math.sqrt(2.0)
    sections = [
        ([1.0, 0.0, 0.0], [1.0, sqrt2 * w['f1'], w['f1'] ** 2]),  # high-pass band limit
        ([w['f2'] ** 2], [1.0, sqrt2 * w['f2'], w['f2'] ** 2]),  # low-pass band limit
        ([1.0 / w['f3'], 1.0], [1.0 / w['f4'] ** 2, 1.0 / (p['q4'] * w['f4']), 1.0]),
    ]
    if 'f5' in p:  # the upward step
        gain = (w['f5'] / w['f6']) ** 2
        sections.append(([gain / w['f5'] ** 2, gain / (p['q5'] * w['f5']), gain],
                         [1.0 / w['f6'] ** 2, 1.0 / (p['q6'] * w['f6']), 1.0]))
    b, a = np.array([1.0]), np.array([1.0])
    for numerator, denominator in sections:
        b, a = np.polymul(b, numerator), np.polymul(a, denominator)
    return b, a


def check_rate(rate, lowest, what):
    """Raise ValueError unless ``rate`` (Hz) is at least ``lowest``, naming ``what`` needs it."""
    if not rate >= lowest:
        raise ValueError(f'a sample rate of {rate:.4g} Hz is too low for {what} (at least '
                         f'{lowest:g} Hz)')


def weighting_filter(name, rate):
    """Return (b, a) of weighting ``name`` made digital at ``rate`` (Hz) by the bilinear map."""
    check_rate(rate, VIBRATION_MIN_RATE, f'the {name} weighting')
    return signal.bilinear(*analog_weighting(name), fs=rate)


def weighted(values, rate, name):
    """Return ``values`` (m/s^2, at rest, 0, at their start) through weighting ``name``."""
    return signal.lfilter(*weighting_filter(name, rate), values)


def lowpass_sos(cutoff, rate):
    """Return the second-order sections of a two-pole Butterworth low-pass at ``cutoff`` Hz."""
    return signal.butter(2, cutoff, btype='low', fs=rate, output='sos')


def lowpass(values, rate, cutoff=MOTION_CUTOFF):
    """Return ``values`` through the two-pole Butterworth at ``cutoff`` (Hz), settled at start.

    The filter starts in the state of a signal that has stood at its first value for ever.
    """
    check_rate(rate, MOTION_MIN_RATE if cutoff == MOTION_CUTOFF else 4.0 * cutoff,
               f'the {cutoff:g} Hz low-pass')
    sos = lowpass_sos(cutoff, rate)
    values = np.asarray(values, dtype=np.float64)
    filtered, _ = signal.sosfilt(sos, values, zi=signal.sosfilt_zi(sos) * values[0])
    return filtered
