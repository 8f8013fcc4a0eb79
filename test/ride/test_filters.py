"""The ride-quality filters against published values: ISO 2631-1's Wk and Wd, the Butterworth.

The weighting factors are ISO 2631-1:1997 Table 3's at the nominal one-third-octave
frequencies, as transcribed in public open implementations (the standard is not public; the
transcriptions agree with each other and with the Annex A formulas to the table's three
digits). The table's rounding is 0.5 in its third digit; the bilinear transform's warping
adds (f_s / pi) tan(pi f / f_s) / f - 1 of frequency (0.3 % at 31.5 Hz at 1 kHz).
"""

from lift_kinematics.ride import filters
import numpy as np
import pytest
from scipy import signal
from support.nodes import report

FREQUENCIES = [0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 31.5]  # Hz
TABLE = {'Wk': [0.418, 0.482, 0.531, 0.967, 1.036, 0.768, 0.405],
         'Wd': [0.853, 1.011, 0.890, 0.512, 0.253, 0.125, 0.0632]}


@pytest.mark.parametrize('name', ['Wk', 'Wd'])
def test_the_analog_prototypes_have_iso_2631_1s_gains(name):
    _, response = signal.freqs(*filters.analog_weighting(name),
                               worN=2 * np.pi * np.array(FREQUENCIES))
    np.testing.assert_allclose(np.abs(response), TABLE[name], rtol=0.005)


@pytest.mark.parametrize('rate, tolerance', [(1000.0, 0.01), (500.0, 0.02)])
@pytest.mark.parametrize('name', ['Wk', 'Wd'])
def test_the_digital_weightings_have_iso_2631_1s_gains(name, rate, tolerance, capsys):
    _, response = signal.freqz(*filters.weighting_filter(name, rate), worN=FREQUENCIES,
                               fs=rate)
    gains = np.abs(response)
    report(capsys, f'{name} at {rate:g} Hz: ' + ', '.join(
        f'{f:g} Hz {g:.4f} (ISO {w})' for f, g, w in zip(FREQUENCIES, gains, TABLE[name])))
    np.testing.assert_allclose(gains, TABLE[name], rtol=tolerance)


@pytest.mark.parametrize('rate', [100.0, 500.0, 1000.0])
def test_the_motion_channel_is_3_db_down_at_10_hz(rate):
    sos = filters.lowpass_sos(filters.MOTION_CUTOFF, rate)
    _, response = signal.sosfreqz(sos, worN=[0.0, 10.0, 40.0], fs=rate)
    gain_db = 20 * np.log10(np.abs(response))
    assert gain_db[0] == pytest.approx(0.0, abs=1e-9)
    assert gain_db[1] == pytest.approx(-10 * np.log10(2), abs=1e-6)  # -3.01 dB
    # Two poles: 12 dB per octave; 1 / sqrt(1 + (f / fc)^4) for the analog at 40 Hz.
    if rate == 1000.0:  # (the bilinear warping lowers it 0.35 dB at 500 Hz)
        assert gain_db[2] == pytest.approx(-10 * np.log10(1 + 4 ** 4), abs=0.2)


def test_too_low_a_rate_is_refused_naming_the_filter():
    with pytest.raises(ValueError, match='too low for the Wk weighting'):
        filters.weighting_filter('Wk', 100.0)
    with pytest.raises(ValueError, match='too low for the 10 Hz low-pass'):
        filters.lowpass(np.zeros(10), 30.0)
