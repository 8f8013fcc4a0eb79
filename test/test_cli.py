"""Tests of the lift-kinematics command line (plan, sample, plot, table and its errors)."""

import io
import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from lift_kinematics import LiftLimits, plan_journey
from lift_kinematics.cli import main
from support.constants import REPO


def run(argv):
    """Run the CLI in-process; return (status, stdout text)."""
    out = io.StringIO()
    status = main(argv, out=out)
    return status, out.getvalue()


def test_plan_prints_the_paper_example():
    """`plan 8` with the default limits is the section 3.3 example."""
    status, text = run(['plan', '8'])
    assert status == 0
    assert 'condition:         A (full speed reached)' in text
    assert 't1=0.5  t2=2.5  t3=3  t4=3.2  t5=3.7  t6=5.7  t7=6.2' in text
    assert 'journey time:      6.2 s' in text


def test_plan_json_is_exact():
    """--json carries full float64 values equal to the library's."""
    status, text = run(['plan', '-5', '-v', '1.6', '-a', '0.8', '-j', '1.2', '--json'])
    journey = plan_journey(-5.0, LiftLimits(1.6, 0.8, 1.2))
    summary = json.loads(text)
    assert status == 0
    assert summary['condition'] == journey.condition
    assert summary['switch_times'] == journey.switch_times.tolist()
    assert summary['journey_time'] == journey.duration
    assert summary['distance'] == -5.0
    assert summary['peak_velocity'] == -journey.peak_velocity  # signed: down


def test_plan_down_prints_a_signed_peak_velocity():
    """`plan -8`: the paper's journey down, its peak velocity -2.5 m/s (up positive)."""
    status, text = run(['plan', '-8'])
    assert status == 0
    assert 'peak velocity:     -2.5 m/s\n' in text
    assert 'peak acceleration: 1 m/s^2\n' in text


def test_sample_csv_round_trips(tmp_path):
    """The CSV holds t,J,A,V,D at full precision, equal to sample_uniform."""
    target = tmp_path / 'journey.csv'
    status, text = run(['sample', '8', '--period', '0.05', '-o', str(target)])
    assert status == 0 and 'wrote 125 samples' in text
    table = np.loadtxt(target, delimiter=',', skiprows=1)
    expected = np.column_stack(plan_journey(8.0, LiftLimits(2.5, 1.0, 2.0)).sample_uniform(0.05))
    np.testing.assert_array_equal(table, expected)
    assert target.read_text().splitlines()[0] == 't,J,A,V,D'


def test_sample_csv_values_are_the_shortest_that_round_trip():
    """Each CSV value is repr() of its float64: 0.03, not 0.029999999999999999."""
    status, text = run(['sample', '8', '--period', '0.01'])
    assert status == 0
    rows = [line.split(',') for line in text.splitlines()[1:]]
    expected = np.column_stack(plan_journey(8.0, LiftLimits(2.5, 1.0, 2.0)).sample_uniform(0.01))
    assert len(rows) == len(expected)
    for row, values in zip(rows, expected):
        assert row == [repr(float(value)) for value in values]
    assert rows[3][0] == '0.03'


def test_sample_into_a_closed_pipe_ends_quietly():
    """`sample 100 | head -n 2`: the CLI ends on the closed pipe with 141, no traceback."""
    script = os.path.join(os.path.dirname(sys.executable), 'lift-kinematics')
    done = subprocess.run(f'{script} sample 100 --period 0.001 | head -n 2; '
                          'echo "status ${PIPESTATUS[0]}"', shell=True, executable='/bin/bash',
                          capture_output=True, text=True, timeout=120)
    assert done.stdout.splitlines() == ['t,J,A,V,D', '0.0,2.0,0.0,0.0,0.0', 'status 141']
    assert done.stderr == ''


@pytest.mark.parametrize('distance', [8.0, -1.5])
def test_plot_draws_limits_peaks_and_ticks(distance):
    """Each panel: its curve, the limits dashed at ±j, ±a, ±v (d on D), its peak, time ticks."""
    from lift_kinematics.cli import draw_journey

    limits = LiftLimits(2.5, 1.0, 2.0)
    journey = plan_journey(distance, limits)
    sample = journey.sample_uniform(0.01)
    figure = draw_journey(journey, sample)
    expected = [('J', sample.jerk, 2.0, 'm/s³'), ('A', sample.acceleration, 1.0, 'm/s²'),
                ('V', sample.velocity, 2.5, 'm/s'), ('D', sample.position, None, 'm')]
    axes = figure.get_axes()
    assert len(axes) == 4
    for axis, (name, values, limit, unit) in zip(axes, expected):
        curve, *dashed = axis.get_lines()[:3 if limit is not None else 2]
        np.testing.assert_array_equal(curve.get_ydata(), values)
        levels = sorted(float(line.get_ydata()[0]) for line in dashed)
        assert levels == ([-limit, limit] if limit is not None else [distance])
        labels = [text.get_text() for text in axis.get_legend().get_texts()]
        if limit is not None:
            peak = np.max(np.abs(values))
            assert labels == [f'{name}, peak |{name}| = {peak:.4g} {unit}',
                              f'±{name.lower()} = {limit:g} {unit}']
        else:
            assert labels == [f'D, ends at {distance:g} m', f'd = {distance:g} m']
        assert all(label.get_visible() for label in axis.get_xticklabels())  # every panel
        switch = [line for line in axis.get_lines() if line.get_linestyle() == ':']
        assert [line.get_xdata()[0] for line in switch] == journey.switch_times.tolist()


def test_plot_writes_a_png_of_its_size_and_not_blank(tmp_path):
    """`plot` writes a PNG of 8 x 9 inches at --dpi, with the curves drawn on it."""
    import matplotlib.image

    target = tmp_path / 'journey.png'
    status, text = run(['plot', '3', '-o', str(target), '--dpi', '100'])
    assert status == 0 and text == f'wrote {target}\n'
    assert target.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    pixels = matplotlib.image.imread(target)
    assert pixels.shape == (9 * 100, 8 * 100, 4)
    rgb = pixels[..., :3]
    blue = (rgb[..., 2] > 0.5) & (rgb[..., 0] < 0.3)  # the curves (matplotlib's first colour)
    red = (rgb[..., 0] > 0.6) & (rgb[..., 1] < 0.4)  # the dashed limits
    assert blue.sum() > 2000 and red.sum() > 1000, (blue.sum(), red.sum())
    assert (rgb.min(axis=2) > 0.95).mean() > 0.5  # mostly white paper


def test_table_rows():
    """`table` lists 1..N floor runs with times from the library."""
    status, text = run(['table', '--interfloor-height', '3.5', '--floors', '3',
                        '--start-delay', '0.3', '--json'])
    rows = json.loads(text)
    assert status == 0 and [row['floors'] for row in rows] == [1, 2, 3]
    limits = LiftLimits(2.5, 1.0, 2.0)
    for row in rows:
        journey = plan_journey(3.5 * row['floors'], limits)
        assert row['journey_time'] == pytest.approx(journey.duration + 0.3, rel=1e-12)
        assert row['condition'] == journey.condition


def test_table_performance_time():
    """Peters' performance time, per row, from the library's journey times.

    Door close + flight time (with the start delay, counted once) - advance opening + door
    open.
    """
    status, text = run(['table', '--interfloor-height', '3.5', '--floors', '4',
                        '--start-delay', '0.3', '--door-close', '3', '--door-open', '2.5',
                        '--advance-opening', '0.5', '--json'])
    assert status == 0
    limits = LiftLimits(2.5, 1.0, 2.0)
    for row in json.loads(text):
        flight = plan_journey(3.5 * row['floors'], limits).duration
        assert row['performance_time'] == pytest.approx(3.0 + 0.3 + flight - 0.5 + 2.5,
                                                        rel=1e-12)
    status, text = run(['table', '--interfloor-height', '3.5', '--floors', '1'])
    header, columns, row = text.splitlines()
    assert header == ('# v=2.5 m/s a=1 m/s^2 j=2 m/s^3; door close 0 s, door open 0 s, '
                      'advance opening 0 s, start delay 0 s')
    assert columns.split()[-1] == 'perf_s'
    assert float(row.split()[-1]) == pytest.approx(
        plan_journey(3.5, limits).duration, abs=1e-4)  # no door times: the flight time


def write_config(path, parameters):
    """Write a node parameter file with ``parameters`` under /**: ros__parameters."""
    path.write_text(json.dumps({'/**': {'ros__parameters': parameters}}))  # JSON is YAML
    return str(path)


def test_table_takes_the_configs_ratings_unless_options_say(tmp_path):
    """--config's max_velocity, max_acceleration, max_jerk make the table; -v/-a/-j win."""
    heights = [0.0, 3.5, 7.0, 10.5]
    config = write_config(tmp_path / 'slow.yaml', {
        'max_velocity': 1.0, 'max_acceleration': 0.5, 'max_jerk': 0.8,
        'floor_heights': heights, 'door_open_time': 2.0, 'door_close_time': 3.0})
    status, text = run(['table', '--config', config, '--json'])
    assert status == 0
    slow = LiftLimits(1.0, 0.5, 0.8)
    rows = json.loads(text)
    assert [row['journey_time'] for row in rows] == [
        plan_journey(3.5 * n, slow).duration for n in (1, 2, 3)]
    _, text = run(['table', '--config', config, '-v', '2.0', '--json'])
    assert [row['journey_time'] for row in json.loads(text)] == [
        plan_journey(3.5 * n, LiftLimits(2.0, 0.5, 0.8)).duration for n in (1, 2, 3)]
    _, text = run(['table', '--config', config, '-j', '1.5', '--start-delay', '0.3'])
    assert text.splitlines()[0] == (
        f'# v=1 m/s a=0.5 m/s^2 j=1.5 m/s^3 (from --config {config} where not given); '
        'door close 3 s, door open 2 s, advance opening 0 s, start delay 0.3 s')


def test_table_refuses_a_configs_rating_that_is_no_number(tmp_path):
    """A rating in the file that is not a number is a one-line error naming it."""
    config = write_config(tmp_path / 'bad.yaml', {'max_velocity': 'fast',
                                                  'floor_heights': [0.0, 3.0]})
    with pytest.raises(SystemExit) as exit_:
        main(['table', '--config', config], out=io.StringIO())
    assert exit_.value.code == 2


def test_table_reads_floors_from_a_node_config(tmp_path):
    """--config takes floor_heights from the node's YAML: the same rows as --levels."""
    heights = [-4.0, 0.0, 4.5, 8.0, 11.5, 16.0]
    config = write_config(tmp_path / 'building.yaml', {
        'max_velocity': 2.5, 'floor_names': ['B', 'G', '1', '2', '3', '4'],
        'floor_heights': heights})
    doors = ['--door-close', '2', '--door-open', '1']  # else --config gives the node's
    status, from_config = run(['table', '--config', config, *doors, '--json'])
    assert status == 0
    _, from_levels = run(['table', '--levels', *map(str, heights), *doors, '--json'])
    assert json.loads(from_config) == json.loads(from_levels)
    assert len(json.loads(from_config)) == len(heights) - 1


@pytest.mark.parametrize('parameters, message', [
    ({'max_velocity': 2.5}, 'has no floor_heights'),
    ({'floor_heights': 'high'}, 'floor_heights must be a list of numbers'),
    ({'floor_heights': [0.0, 3.0], 'floor_names': ['G']}, 'same length'),
    ({'floor_heights': [0.0, 3.0, 2.0]}, 'strictly ascending'),
])
def test_table_config_errors(tmp_path, capsys, parameters, message):
    """A parameter file without usable floors is a one-line error, exit status 2."""
    config = write_config(tmp_path / 'node.yaml', parameters)
    with pytest.raises(SystemExit) as exit_:
        main(['table', '--config', config], out=io.StringIO())
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert message in err and 'Traceback' not in err


@pytest.mark.parametrize('argv, message', [
    (['plan', 'nan'], 'distance must be finite'),
    (['plan', 'inf'], 'distance must be finite'),
    (['plan', '8', '-v', '0'], '--max-velocity must be > 0'),
    (['plan', '8', '-j', '-2'], '--max-jerk must be > 0'),
    (['plan', 'up'], "invalid float value: 'up'"),
    (['sample', '100', '--period', '1e-9'], 'exceed the cap'),
    (['sample', '8', '--period', '0'], '--period must be > 0, got 0.0'),
    (['sample', '8', '--max-samples', '0'], "--max-samples: must be a whole number >= 1, got '0'"),
    (['table', '--levels', '0', '3', '2'], 'strictly ascending'),
    (['table', '--interfloor-height', '3'], '--interfloor-height needs --floors N'),
    (['table', '--interfloor-height', '3', '--floors', '0'],
     '--floors must be a whole number from 1 to 1000, got 0'),
    (['table', '--levels', '0', 'nan'], '--levels must be finite, got nan at index 1'),
    (['table', '--interfloor-height', '3', '--floors', '2', '--start-delay', '-1'],
     '--start-delay must be >= 0'),
    (['table', '--interfloor-height', '3', '--floors', '2', '--door-open', '-1'],
     '--door-open must be >= 0'),
    (['table', '--interfloor-height', '3', '--floors', '2', '--advance-opening', '9'],
     '--advance-opening 9.0 s is longer than the 1-floor journey time'),
    (['table', '--config', '/nonexistent/node.yaml'], 'cannot read --config'),
    (['sample', '8', '-o', '/nonexistent/dir/x.csv'], 'No such file or directory'),
    (['plot', '0', '-o', 'x.png'], 'a journey of 0 m does not move the car: nothing to plot'),
    ([], 'required: COMMAND'),
])
def test_bad_arguments_are_one_line_errors(argv, message, capsys):
    """Every bad argument exits with status 2 and a message, never a traceback."""
    with pytest.raises(SystemExit) as exit_:
        main(argv, out=io.StringIO())
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert message in err and 'Traceback' not in err


def test_console_script_runs():
    """The installed entry point works end to end as a subprocess."""
    script = os.path.join(os.path.dirname(sys.executable), 'lift-kinematics')
    if not os.path.exists(script):
        pytest.skip('lift-kinematics console script not installed in this environment')
    done = subprocess.run([script, 'plan', '1', '--json'], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)['condition'] == 'B'
    bad = subprocess.run([script, 'plan', 'nan'], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and 'Traceback' not in bad.stderr


def test_version_is_the_packages():
    """``lift-kinematics --version``: the version setup.py and package.xml give, exit 0."""
    done = subprocess.run([sys.executable, '-m', 'lift_kinematics.cli', '--version'],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert re.search(r"version='([^']+)'", (REPO / 'setup.py').read_text())[1] == \
        re.search(r'<version>([^<]+)</version>', (REPO / 'package.xml').read_text())[1] == \
        done.stdout.removeprefix('lift-kinematics ').rstrip('\n')


# --- four jerks (issue 24) ---------------------------------------------------------------------
FOUR_OPTIONS = ['-v', '1.6', '-a', '0.6', '-j', '1.4', '--jerk-start', '0.5',
                '--jerk-end-accel', '1.4', '--jerk-start-decel', '1.2', '--jerk-stop', '0.8',
                '--max-deceleration', '0.5']
FOUR_LIMITS = LiftLimits(1.6, 0.6, 1.4, jerk_start=0.5, jerk_end_accel=1.4,
                         jerk_start_decel=1.2, jerk_stop=0.8, max_deceleration=0.5)


@pytest.mark.parametrize('distance', [20.0, -3.0, 0.7])
def test_plan_json_with_four_jerks_is_the_librarys(distance):
    status, text = run(['plan', str(distance), *FOUR_OPTIONS, '--json'])
    journey = plan_journey(distance, FOUR_LIMITS)
    summary = json.loads(text)
    assert status == 0
    assert summary['phase_times'] == list(journey.phase_times)
    assert summary['switch_times'] == journey.switch_times.tolist()
    assert (summary['journey_time'], summary['case'], summary['condition']) == (
        journey.duration, journey.case, journey.condition)
    assert summary['peak_deceleration'] == journey.peak_deceleration
    assert [summary[name] for name in ('jerk_start', 'jerk_end_accel', 'jerk_start_decel',
                                       'jerk_stop', 'max_deceleration')] == [
        0.5, 1.4, 1.2, 0.8, 0.5]


def test_four_jerk_options_of_0_are_the_one_jerk_output():
    """0 (the node's 'as max_jerk') or not given: today's output, every character."""
    zeros = [arg for name in ('--jerk-start', '--jerk-end-accel', '--jerk-start-decel',
                              '--jerk-stop', '--max-deceleration') for arg in (name, '0')]
    assert run(['plan', '8', *zeros]) == run(['plan', '8'])
    status, text = run(['plan', '20', *FOUR_OPTIONS])
    assert status == 0 and 'four jerks:        j1=0.5  j2=1.4  j3=1.2  j4=0.8 m/s^3  b=0.5' in text
    assert 'case:              full speed' in text and 'peak deceleration: 0.5 m/s^2' in text


@pytest.mark.parametrize('option', ['--jerk-start', '--jerk-stop', '--max-deceleration'])
def test_a_bad_four_jerk_option_is_named(option, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(['plan', '8', option, '-1'], out=io.StringIO())
    assert exit_.value.code == 2
    assert f'error: {option} must be > 0, got -1.0' in capsys.readouterr().err


@pytest.mark.parametrize('distance', [20.0, -20.0, 0.7, 0.05])
def test_plot_draws_each_phase_s_jerk_and_names_the_phases(distance):
    """J: dashed at +j1, -j2, -j3, +j4 (signed as the journey goes); A: +a, -b; phases named."""
    from lift_kinematics.cli import draw_journey

    journey = plan_journey(distance, FOUR_LIMITS)
    figure = draw_journey(journey, journey.sample_uniform(0.01))
    jerk_axis, acceleration_axis = figure.get_axes()[:2]
    sign = 1.0 if distance > 0 else -1.0
    for axis, levels in ((jerk_axis, [0.5, -1.4, -1.2, 0.8]),
                         (acceleration_axis, [0.6, -0.5])):
        dashed = [float(line.get_ydata()[0]) for line in axis.get_lines()
                  if line.get_linestyle() == '--']
        assert dashed == [sign * level for level in levels]
    names = [text.get_text() for text in jerk_axis.texts if text.get_color() == 'tab:green']
    wanted = [name for name, length in zip(('j1', 'a', 'j2', 'v', 'j3', 'b', 'j4'),
                                           journey.phase_times) if length > 0.0]
    assert names == wanted
    assert len(names) == {20.0: 7, 0.7: 6, 0.05: 4}[abs(distance)]  # cruise; flat; ramps


def test_table_reads_the_four_jerks_from_the_config(tmp_path):
    config = tmp_path / 'car.yaml'
    config.write_text('/**:\n  ros__parameters:\n    max_velocity: 1.6\n'
                      '    max_acceleration: 0.6\n    max_jerk: 1.4\n    jerk_start: 0.5\n'
                      '    jerk_start_decel: 1.2\n    jerk_stop: 0.8\n    max_deceleration: 0.5\n'
                      '    jerk_end_accel: 0.0\n    floor_heights: [0.0, 3.5, 7.0, 10.5]\n')
    status, text = run(['table', '--config', str(config), '--json'])
    assert status == 0
    from lift_kinematics import flight_time_table
    rows = flight_time_table(FOUR_LIMITS, floor_levels=[0.0, 3.5, 7.0, 10.5], door_close=3.0,
                             door_open=2.5)
    assert json.loads(text) == [row._asdict() for row in rows]
    status, text = run(['table', '--config', str(config), '--jerk-stop', '0'])
    assert status == 0 and 'j1..j4=0.5/1.4/1.2/1.4 m/s^3 b=0.5 m/s^2' in text


def test_table_takes_a_power_doors_motion_durations_from_the_config(tmp_path):
    """With door_width in --config the door times are the door motion's (issue 26)."""
    heights = [0.0, 3.5, 7.0]
    config = write_config(tmp_path / 'power_door.yaml', {
        'floor_heights': heights, 'door_width': 0.8, 'door_type': 'side'})
    status, text = run(['table', '--config', config, '--json'])
    assert status == 0
    door = plan_journey(0.8, LiftLimits(0.3, 0.1, 0.2)).duration
    rows = json.loads(text)
    assert [row['performance_time'] for row in rows] == [
        door + plan_journey(3.5 * n, LiftLimits(2.5, 1.0, 2.0)).duration + door
        for n in (1, 2)]
    bad = write_config(tmp_path / 'contradicts.yaml', {
        'floor_heights': heights, 'door_width': 0.8, 'door_open_time': 1.0})
    with pytest.raises(SystemExit) as exit_:
        main(['table', '--config', bad], out=io.StringIO())
    assert exit_.value.code == 2
