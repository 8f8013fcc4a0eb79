"""The limits file's parsing: numbers in SI or mg, and what is no number (YAML booleans).

Known answers: 1 mg = 9.80665e-3 m/s^2 (the standard gravity, ISO 80000-3); the values the
YAML text gives.
"""

from lift_kinematics.ride.report import parse_limits
import pytest
import yaml


def limits_of(text):
    """Return parse_limits of the YAML ``text``."""
    return parse_limits(yaml.safe_load(text), 'limits.yaml')


def test_numbers_in_si_and_in_mg():
    source, limits = limits_of('source: a test\nlimits:\n  max_jerk: 2\n'
                               '  vibration.z.max_peak_to_peak: 15 mg\n')
    assert source == 'a test'
    assert limits == {'max_jerk': 2.0,
                      'vibration.z.max_peak_to_peak': pytest.approx(15 * 9.80665e-3, abs=1e-15)}


@pytest.mark.parametrize('value', ['true', 'false', 'yes', 'on', 'True'])
def test_a_yaml_boolean_is_no_limit(value):
    with pytest.raises(ValueError, match=r'limits.yaml: max_jerk: (True|False) \(a YAML '
                                         r'boolean\) is not a number'):
        limits_of(f'limits:\n  max_jerk: {value}\n')


@pytest.mark.parametrize('value', ['.inf', '.nan', 'fast', '"2 m/s"', '[1, 2]'])
def test_what_is_no_finite_number_is_named(value):
    with pytest.raises(ValueError, match='limits.yaml: max_jerk: .* not a'):
        limits_of(f'limits:\n  max_jerk: {value}\n')
