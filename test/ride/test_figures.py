"""The run's figures on signals with known answers: Peters journeys at 1 kHz, four jerks, sines.

Known answers, computed independently of lift_kinematics.ride:

- the closed form's a, j, v, d and journey time;
- the motion channel's smoothing of a jerk-limited acceleration: after a ramp of slope j
  ends at a plateau, a filter with step response s(t) overshoots by
  j * integral from t* to infinity of (s(t) - 1) dt, t* its step response's first crossing
  of 1; for the two-pole Butterworth at 10 Hz (w = 2 pi 10, sigma = w_d = w / sqrt(2):
  s = 1 - exp(-sigma t) (cos w_d t + sin w_d t)) this integral is evaluated with
  scipy.integrate.quad (support.ride_signals.OVERSHOOT): the maximum acceleration is a + j I,
  A95 lies in [a, a + j I];
- a sine of amplitude A at f through a weighting: peak-to-peak 2 A |W(f)|, W from ISO 2631-1's
  table (test_filters.py has the same values).
"""

import math

from lift_kinematics import LiftLimits, plan_journey
from lift_kinematics.ride.figures import run_figures
from lift_kinematics.ride.runs import find_runs
import numpy as np
import pytest
from support.nodes import report
from support.ride_signals import four_jerk_signal, G, journey_signal, OVERSHOOT

RATE = 1000.0
JOURNEYS = [(30.0, LiftLimits(2.5, 1.0, 1.0)), (-30.0, LiftLimits(2.5, 1.0, 1.0)),
            (8.0, LiftLimits(2.5, 1.0, 2.0)), (12.0, LiftLimits(1.6, 0.8, 1.2))]


def figures_of(t, force, position=None, target=None):
    """Return the only run and its figures in the accelerometer signal ``force``."""
    (run,) = find_runs(t, force[:, 2], RATE, specific_force=True)
    return run, run_figures(t, force, RATE, run, position, target)


@pytest.mark.parametrize('distance, limits', JOURNEYS)
def test_a_peters_journey_at_1_khz(distance, limits, capsys):
    journey = plan_journey(distance, limits)
    t, force, position, start = journey_signal(journey, RATE)
    run, f = figures_of(t, force, position, distance)
    a, j, v = journey.peak_acceleration, limits.max_jerk, journey.peak_velocity
    report(capsys, f'ride, journey {distance:g} m (v={limits.max_velocity:g}, '
           f'a={limits.max_acceleration:g}, j={j:g}): max acceleration '
           f'{f["max_acceleration"]:.6f} (a + j I = {a + j * OVERSHOOT:.6f}), A95 '
           f'{f["a95_acceleration"]:.6f}, max jerk {f["max_jerk"]:.6f}, V95 {f["v95"]}, '
           f'flight time {f["flight_time"]:.6f} s (closed form {journey.duration:.6f}), '
           f'distance {f["distance"]:.5f} m, start off by {(run.start - start) * 1e3:+.4f} ms')
    assert run.direction == ('up' if distance > 0 else 'down')
    assert run.gravity == pytest.approx(G, abs=1e-12)
    for kind in ('acceleration', 'deceleration'):
        assert f[f'max_{kind}'] == pytest.approx(a + j * OVERSHOOT, abs=2e-5)
        assert a - 1e-9 <= f[f'a95_{kind}'] <= a + j * OVERSHOOT
    # The 0.5 s least-squares slope is j where a window lies within a ramp (one of a / j
    # >= 0.5 s plus the filter's settling), up to the filter's overshoot of the slope at the
    # ramp's start (0.12 % at most here); shorter ramps read a little less.
    tolerance = 2e-3 if a / j >= 0.6 else 0.01
    assert f['max_jerk'] == pytest.approx(j, rel=tolerance)
    assert f['jerks'] == pytest.approx([j] * 4, rel=tolerance)
    assert abs(run.start - start) < 1.0 / RATE
    assert f['flight_time'] == pytest.approx(journey.duration, abs=1.0 / RATE)
    assert f['max_velocity'] == pytest.approx(v, rel=1e-3)
    # Cruise long enough (2 s beyond the 95 % instants): V95 is v itself.
    cruise = journey.switch_times[3] - journey.switch_times[2]
    if cruise > 2.0:
        assert f['v95'] == pytest.approx(v, rel=1e-4)
    else:
        assert f['v95'] is None and any('v95' in why for why in f['missing'])
    assert f['distance'] == pytest.approx(abs(distance), rel=1e-3)
    assert f['levelling'] == pytest.approx(0.0, abs=1e-9)


def test_four_jerks_each_is_found_in_its_phase():
    jerks = (0.5, 2.0, 2.0, 0.5)  # gentle j1 and j4
    a = 0.8
    v = a * (a / jerks[0] + a / jerks[1]) / 2 + a
    t, force, _, start, duration = four_jerk_signal(jerks, a, v, RATE)
    run, f = figures_of(t, force)
    # j1 and j4 last a / j = 1.6 s: read to the filter's overshoot; j2 and j3 0.4 s, shorter
    # than the 0.5 s window: the slope reads lower (the window holds the corners too).
    assert f['jerks'][0] == pytest.approx(jerks[0], rel=2e-3)
    assert f['jerks'][3] == pytest.approx(jerks[3], rel=2e-3)
    assert 0.9 * jerks[1] < f['jerks'][1] < jerks[1]
    assert 0.9 * jerks[2] < f['jerks'][2] < jerks[2]
    assert f['max_jerk'] == max(f['jerks'])
    assert f['flight_time'] == pytest.approx(duration, abs=1.0 / RATE)
    assert f['max_velocity'] == pytest.approx(v, rel=1e-3)


# Four distinct jerks and b apart from a (m/s^3, m/s^2; j1..j4 = 0.6, 1.2, 1.0, 0.8): every
# ramp 0.6 s or longer (a / j1 1.67 s, a / j2 0.83 s, b / j3 0.8 s, b / j4 1 s), so a 0.5 s
# window lies within each.
FOUR_JERKS = LiftLimits(2.5, 1.0, 1.2, jerk_start=0.6, jerk_end_accel=1.2, jerk_start_decel=1.0,
                        jerk_stop=0.8, max_deceleration=0.8)


@pytest.mark.parametrize('distance', [30.0, -30.0])
def test_a_four_jerk_journey_from_the_closed_form_at_1_khz(distance, capsys):
    """A FourJerkJourney sampled at 1 kHz: each phase's jerk its own, to the stated 0.2 %.

    The tolerance is the filter's overshoot of a ramp's slope at its start (0.12 % at most)
    with margin, as for one jerk; the maximum acceleration is a + j1 I (the plateau entered by
    j1) and the maximum deceleration b + j3 I.
    """
    limits = FOUR_JERKS
    journey = plan_journey(distance, limits)
    assert journey.case == 'full speed'
    jerks = [0.6, 1.2, 1.0, 0.8]  # j1..j4, FOUR_JERKS's (j2 is max_jerk, stored as None)
    t, force, position, start = journey_signal(journey, RATE)
    run, f = figures_of(t, force, position, distance)
    report(capsys, f'ride, four-jerk journey {distance:g} m (j1..j4 {jerks}, a 1, b 0.8): '
           f'j1..j4 {[round(j, 6) for j in f["jerks"]]}, max jerk {f["max_jerk"]:.6f}, '
           f'max acceleration {f["max_acceleration"]:.6f}, max deceleration '
           f'{f["max_deceleration"]:.6f}, flight time {f["flight_time"]:.6f} s (closed form '
           f'{journey.duration:.6f})')
    assert run.direction == ('up' if distance > 0 else 'down')
    for found, jerk in zip(f['jerks'], jerks):
        assert found == pytest.approx(jerk, rel=2e-3)
    assert f['max_jerk'] == pytest.approx(max(jerks), rel=2e-3)
    assert f['max_acceleration'] == pytest.approx(1.0 + jerks[0] * OVERSHOOT, abs=2e-5)
    assert f['max_deceleration'] == pytest.approx(0.8 + jerks[2] * OVERSHOOT, abs=2e-5)
    assert 1.0 - 1e-9 <= f['a95_acceleration'] <= 1.0 + jerks[0] * OVERSHOOT
    assert 0.8 - 1e-9 <= f['a95_deceleration'] <= 0.8 + jerks[2] * OVERSHOOT
    assert abs(run.start - start) < 1.0 / RATE
    assert f['flight_time'] == pytest.approx(journey.duration, abs=1.0 / RATE)
    assert f['v95'] == pytest.approx(2.5, rel=1e-4)
    assert f['distance'] == pytest.approx(abs(distance), rel=1e-3)
    assert f['levelling'] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize('axis, weighting, frequency, gain', [
    (0, 'Wd', 2.0, 0.890), (1, 'Wd', 1.0, 1.011), (2, 'Wk', 8.0, 1.036),
    (2, 'Wk', 4.0, 0.967)])
def test_a_sine_added_is_recovered_as_its_weighted_peak_to_peak(axis, weighting, frequency,
                                                                gain, capsys):
    journey = plan_journey(30.0, LiftLimits(2.5, 1.0, 1.0))
    t, force, _, _ = journey_signal(journey, RATE)
    amplitude = 0.1  # m/s^2 (about 10 mg)
    force[:, axis] += amplitude * np.sin(2 * math.pi * frequency * t)
    _, f = figures_of(t, force)
    name = 'xyz'[axis]
    got = f['vibration'][name]
    expected = 2 * amplitude * gain
    report(capsys, f'ride, sine of {amplitude} m/s^2 at {frequency:g} Hz on {name}: max '
           f'{got["max_peak_to_peak"]:.5f}, A95 {got["a95_peak_to_peak"]:.5f} m/s^2, '
           f'2 A |{weighting}| = {expected:.5f}')
    # Lateral: the sine alone (table rounding, bilinear warping): 1 %. Vertical: the journey's
    # own weighted acceleration adds to it in the constant-acceleration region (Wk's 0.4 Hz
    # band limit rings after each jerk phase, changing by up to 0.04 m/s^2 over a cycle at
    # 4 Hz): A95 to 2 %, the maximum to 6 %.
    if axis < 2:
        assert got['a95_peak_to_peak'] == pytest.approx(expected, rel=0.01)
        assert got['max_peak_to_peak'] == pytest.approx(expected, rel=0.01)
    else:
        assert got['a95_peak_to_peak'] == pytest.approx(expected, rel=0.02)
        assert expected <= got['max_peak_to_peak'] <= 1.06 * expected


def test_a_bridged_gap_leaves_the_jerk_of_its_windows_unknown_and_says_so():
    """Samples lost in the speed-up, bridged by a straight line (``real`` False there).

    30 m at j = 1 (1 s ramps), 1 kHz: a window (501 samples) is fitted on its real samples'
    times if 75 % of them are real. A 0.05 s gap leaves every window 90 % real: the jerk is
    found as without it. A 0.2 s gap in the first ramp leaves the windows centred from 125
    samples before it with 375 of 501 real (74.9 %): max_jerk and j1 are None with that
    reason, the other phases' jerks are found.
    """
    limits = LiftLimits(2.5, 1.0, 1.0)
    journey = plan_journey(30.0, limits)
    t, force, position, start = journey_signal(journey, RATE)
    g0 = int(round((start + 0.3) * RATE))  # 0.3 s into the first ramp
    for length, known in ((50, True), (200, False)):
        real = np.ones(t.size, dtype=bool)
        real[g0:g0 + length] = False
        bridged = force.copy()
        ends = bridged[[g0 - 1, g0 + length]]
        bridged[g0:g0 + length] = ends[0] + np.outer(np.arange(1, length + 1) / (length + 1),
                                                     ends[1] - ends[0])
        (run,) = find_runs(t, bridged[:, 2], RATE, specific_force=True)
        f = run_figures(t, bridged, RATE, run, position, 30.0, real=real)
        assert f['jerks'][1:] == pytest.approx([1.0] * 3, rel=2e-3)
        assert f['max_acceleration'] == pytest.approx(1.0 + OVERSHOOT, abs=2e-5)
        if known:
            assert f['max_jerk'] == pytest.approx(1.0, rel=2e-3)
            assert f['jerks'][0] == pytest.approx(1.0, rel=2e-3)
            assert not [why for why in f['missing'] if why.startswith(('max_jerk', 'j1'))]
            continue
        at = t[g0 - 125]
        assert f['max_jerk'] is None and f['jerks'][0] is None
        assert [why for why in f['missing'] if why.startswith(('max_jerk', 'j'))] == [
            f'{name}: the 0.5 s window at {at:.3f} s holds 74.9% of its samples, fewer than '
            '75%: its slope is not known' for name in ('max_jerk', 'j1')]
