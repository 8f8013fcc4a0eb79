"""``lift-kinematics ride-quality`` on bags of a real car's kind: an accelerometer topic alone.

The bags are written here with rosbags (sensor_msgs/Imu at known rates) from closed-form
journeys (test/support/ride_signals.py): an up run and a down run; then bad input: a topic
the bag lacks, a run cut by the bag's end, a rate too low for the filters, NaN samples.
"""

import json

from lift_kinematics import cli, LiftLimits, plan_journey
import numpy as np
import pytest
from rosbags.rosbag2 import Writer
from rosbags.typesys import get_typestore, Stores
from support.ride_signals import G, journey_signal, OVERSHOOT

TOPIC = '/car/imu'
LIMITS = LiftLimits(2.5, 1.0, 1.0)
LIMITS_20_M = plan_journey(20.0, LIMITS)  # the journey of up_and_down
STORE = get_typestore(Stores.ROS2_JAZZY)


def write_imu_bag(path, t, force, topic=TOPIC):
    """Write ``force`` ((n, 3) m/s^2) at ``t`` (s) as sensor_msgs/Imu on ``topic``."""
    Imu = STORE.types['sensor_msgs/msg/Imu']
    Header = STORE.types['std_msgs/msg/Header']
    Time = STORE.types['builtin_interfaces/msg/Time']
    Vector3 = STORE.types['geometry_msgs/msg/Vector3']
    Quaternion = STORE.types['geometry_msgs/msg/Quaternion']
    covariance = np.zeros(9)
    with Writer(path, version=Writer.VERSION_LATEST) as writer:
        connection = writer.add_connection(topic, Imu.__msgtype__, typestore=STORE)
        for stamp, (x, y, z) in zip(np.round(t * 1e9).astype(np.int64), force):
            sec, nanosec = divmod(int(stamp) + 1_000_000_000, 1_000_000_000)
            message = Imu(Header(Time(sec, nanosec), 'car'), Quaternion(0, 0, 0, 1), covariance,
                          Vector3(0, 0, 0), covariance, Vector3(x, y, z), covariance)
            writer.write(connection, int(stamp) + 1_000_000_000,
                         STORE.serialize_cdr(message, Imu.__msgtype__))


def up_and_down(rate=500.0):
    """Return (t, force) of a 20 m run up, then down, at ``rate`` (Hz)."""
    journey = plan_journey(20.0, LIMITS)
    t, up, _, _ = journey_signal(journey, rate)
    _, down, _, _ = journey_signal(plan_journey(-20.0, LIMITS), rate)
    force = np.concatenate((up, down))
    return np.arange(len(force)) / rate, force, journey


def run_cli(*arguments, capsys):
    """Run the command line; return (status, stdout, stderr)."""
    status = cli.main(list(arguments))
    out, err = capsys.readouterr()
    return status, out, err


def test_an_accelerometer_alone_gives_both_runs(tmp_path, capsys):
    t, force, journey = up_and_down()
    write_imu_bag(tmp_path / 'bag', t, force)
    status, out, _ = run_cli('ride-quality', str(tmp_path / 'bag'), '--imu', TOPIC, '--json',
                             '--plot', str(tmp_path / 'ride.png'), capsys=capsys)
    assert status == 0, out
    runs = json.loads(out)['runs']
    assert [run['direction'] for run in runs] == ['up', 'down']
    for run in runs:
        assert run['source'] == 'imu'
        for key in ('max_acceleration', 'a95_acceleration', 'max_deceleration',
                    'a95_deceleration'):
            assert run[key] == pytest.approx(1.0, abs=0.002)
        assert run['max_jerk'] == pytest.approx(1.0, rel=2e-3)
        assert run['max_velocity'] == pytest.approx(2.5, rel=1e-3)
        assert run['v95'] == pytest.approx(2.5, rel=1e-3)
        assert run['distance'] == pytest.approx(20.0, rel=1e-3)
        assert run['flight_time'] == pytest.approx(journey.duration, abs=1 / 500)
        assert run['levelling'] is None  # an accelerometer does not measure position
        # No lateral motion: 0; z: the closed form's own in its constant region, or null.
        for axis in 'xy':
            assert run['vibration'][axis] == {'max_peak_to_peak': 0.0, 'a95_peak_to_peak': 0.0}
        assert 'z' in run['vibration']
    assert (tmp_path / 'ride.png').stat().st_size > 10_000


def test_limits_fail_the_run_whose_figure_exceeds_them(tmp_path, capsys):
    t, force, _ = up_and_down()
    write_imu_bag(tmp_path / 'bag', t, force)
    limits = tmp_path / 'limits.yaml'
    limits.write_text('source: a test\nlimits:\n  max_jerk: 0.9\n'
                      '  vibration.z.max_peak_to_peak: 15 mg\n')
    status, out, _ = run_cli('ride-quality', str(tmp_path / 'bag'), '--imu', TOPIC,
                             '--limits', str(limits), capsys=capsys)
    assert status == 1
    assert out.count('max_jerk = ') == 2 and '2 figure(s) over their limit' in out
    limits.write_text('limits:\n  max_jerk: 1.1\n')
    assert run_cli('ride-quality', str(tmp_path / 'bag'), '--imu', TOPIC, '--limits',
                   str(limits), capsys=capsys)[0] == 0
    limits.write_text('limits:\n  max_jrek: 1.1\n')
    with pytest.raises(SystemExit) as exited:
        cli.main(['ride-quality', str(tmp_path / 'bag'), '--imu', TOPIC, '--limits',
                  str(limits)])
    assert exited.value.code == 2 and "unknown figure 'max_jrek'" in capsys.readouterr().err


def test_a_topic_the_bag_lacks_is_named(tmp_path, capsys):
    t, force, _ = up_and_down()
    write_imu_bag(tmp_path / 'bag', t, force)
    status, out, _ = run_cli('ride-quality', str(tmp_path / 'bag'), '--imu', '/other/imu',
                             capsys=capsys)
    assert status == 1
    assert f'--imu /other/imu: the bag has no such topic (its sensor_msgs/msg/Imu topics: ' \
           f'{TOPIC})' in out


@pytest.mark.parametrize('cut_s', [3.0 + LIMITS_20_M.duration / 2, 3.0 + 1.0],
                         ids=['in the cruise', 'in the slow-down'])
def test_a_run_cut_by_the_end_has_its_speed_up_figures_only(cut_s, tmp_path, capsys):
    """The bag ends before the down run's stop: its whole speed-up's figures, nothing else.

    Known answers: the speed-up's maximum acceleration a + j I (I the 10 Hz Butterworth's
    overshoot after a ramp, support.ride_signals.OVERSHOOT), A95 between a and that, and
    j1, j2 = j (1 s ramps, longer than the 0.5 s window); the down run's direction is its
    speed-up's even when the bag ends in its slow-down.
    """
    t, force, journey = up_and_down()
    cut = len(t) - int(cut_s * 500)
    write_imu_bag(tmp_path / 'bag', t[:cut], force[:cut])
    status, out, _ = run_cli('ride-quality', str(tmp_path / 'bag'), '--imu', TOPIC, '--json',
                             capsys=capsys)
    runs = json.loads(out)['runs']
    assert [run['direction'] for run in runs] == ['up', 'down']
    assert runs[0]['max_jerk'] == pytest.approx(1.0, rel=2e-3)
    down = runs[1]
    a, j = journey.peak_acceleration, LIMITS.max_jerk
    assert down['stop'] is None
    assert down['max_acceleration'] == pytest.approx(a + j * OVERSHOOT, abs=2e-5)
    assert a - 1e-9 <= down['a95_acceleration'] <= a + j * OVERSHOOT
    assert down['jerks'][:2] == pytest.approx([j, j], rel=2e-3)
    assert down['jerks'][2:] == [None, None]
    for name in ('max_deceleration', 'a95_deceleration', 'max_jerk', 'max_velocity', 'v95',
                 'distance', 'flight_time', 'levelling'):
        assert down[name] is None, name
    assert down['vibration'] == {'x': None, 'y': None, 'z': None}
    assert 'cut by the end of the recording' in down['missing'][0]
    assert status == 0


def test_a_rate_too_low_for_the_weightings_gives_the_motion_only(tmp_path, capsys):
    t, force, _ = up_and_down(rate=100.0)
    write_imu_bag(tmp_path / 'bag', t, force)
    status, out, _ = run_cli('ride-quality', str(tmp_path / 'bag'), '--imu', TOPIC, '--json',
                             capsys=capsys)
    run = json.loads(out)['runs'][0]
    assert run['max_acceleration'] == pytest.approx(1.0, abs=0.003)
    assert run['vibration'] == {'x': None, 'y': None, 'z': None, 'z_non_constant': None}
    assert any('100 Hz is below the weightings' in why for why in run['missing'])
    write_imu_bag(tmp_path / 'slow', t[::5], force[::5])  # 20 Hz: not even the motion
    status, out, _ = run_cli('ride-quality', str(tmp_path / 'slow'), '--imu', TOPIC,
                             capsys=capsys)
    assert status == 1 and 'too low for the motion channel' in out


def test_nan_samples_leave_their_run_without_figures(tmp_path, capsys):
    t, force, _ = up_and_down()
    force[len(t) // 4, 2] = np.nan  # in the first run
    write_imu_bag(tmp_path / 'bag', t, force)
    status, out, _ = run_cli('ride-quality', str(tmp_path / 'bag'), '--imu', TOPIC, '--json',
                             capsys=capsys)
    first, second = json.loads(out)['runs']
    assert first['max_acceleration'] is None and 'a NaN sample at' in first['missing'][0]
    assert second['max_acceleration'] == pytest.approx(1.0, abs=0.002)
    assert '1 NaN sample(s)' in ' '.join(json.loads(out)['notes'])
    assert G > 9  # the rest level the runs were found about


def test_lost_samples_are_bridged_or_said(tmp_path, capsys):
    """Samples a loaded recorder lost: a gap of 0.04 s is bridged, one of 0.3 s is said.

    500 Hz, the gap 2 s into the first run (its speed-up's plateau). Bridged: the run's
    figures as without the gap (the jerk fitted on the real samples' times; the same reasons
    for what is not computed), the notes say it. Longer than 0.1 s: the run is found (across
    the bridge), its figures of the accelerometer are None and its ``missing`` names the
    gap; the second run is whole.
    """
    t, force, journey = up_and_down()
    write_imu_bag(tmp_path / 'whole', t, force)
    whole = json.loads(run_cli('ride-quality', str(tmp_path / 'whole'), '--imu', TOPIC,
                               '--json', capsys=capsys)[1])['runs'][0]
    at = int((3.0 + 2.0) * 500)  # the rest before the run is 3 s (support.ride_signals)
    for samples, bridged in ((20, True), (150, False)):
        keep = np.ones(t.size, dtype=bool)
        keep[at:at + samples] = False
        write_imu_bag(tmp_path / str(samples), t[keep], force[keep])
        status, out, _ = run_cli('ride-quality', str(tmp_path / str(samples)), '--imu', TOPIC,
                                 '--json', capsys=capsys)
        result = json.loads(out)
        first, second = result['runs']
        assert second['max_jerk'] == pytest.approx(1.0, rel=2e-3)
        gap = (samples + 1) / 500
        if bridged:
            assert status == 0, out
            assert f'imu: {t.size - samples} samples at 500 Hz, 2 run(s), 1 gap(s) bridged ' \
                   f'(the longest {gap:.3f} s, at {t[at - 1] + 1:.3f} s)' in result['notes']
            assert first['max_jerk'] == pytest.approx(1.0, rel=2e-3)
            assert first['max_acceleration'] == pytest.approx(1.0 + OVERSHOOT, abs=2e-5)
            assert first['distance'] == pytest.approx(20.0, rel=1e-3)
            assert first['missing'] == whole['missing']
        else:
            assert first['max_jerk'] is None and first['max_acceleration'] is None
            assert first['missing'] == [
                f'a gap of {gap:.3f} s in the samples (longer than the 0.1 s figures are taken '
                f'across) at {t[at - 1] + 1:.3f} s within the run: its figures are not computed']
            assert status == 0, out
