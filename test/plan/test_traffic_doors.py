"""Tests of the door times in `lift-kinematics table`'s performance time (issue 15, section 4).

Performance time (Peters 2012) = door close + flight time (with the start delay) - advance
opening + door open; with --config the door times are the node's door_close_time and
door_open_time. The expected rows are recomputed here from plan_journey, one run at a time.
"""

import io
import json
import math

import numpy as np
import pytest
import yaml

from lift_kinematics import LiftLimits, plan_journey
from lift_kinematics.plan import defaults
from lift_kinematics.cli import main
from lift_kinematics.plan.door_times import MAX_DOOR_TIME
from lift_kinematics.plan.traffic import flight_time_table
from support.constants import CONFIG

PAPER = LiftLimits(2.5, 1.0, 2.0)
HEIGHTS = [-4.0, 0.0, 4.5, 8.0, 11.5, 16.0]


def table(argv):
    """Run `table ... --json` in process; return its rows (status 0 asserted)."""
    out = io.StringIO()
    assert main(['table', *argv, '--json'], out=out) == 0
    return json.loads(out.getvalue())


def write_config(path, **parameters):
    """Write a node parameter file: HEIGHTS and ``parameters`` under /**: ros__parameters."""
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': {
        'floor_heights': HEIGHTS, **parameters}}}))
    return str(path)


def expected_performance(heights, door_close, door_open, start_delay=0.0, advance=0.0):
    """Return each n-floor row's performance time, from plan_journey run by run."""
    heights = np.asarray(heights)
    rows = []
    for n in range(1, len(heights)):
        flights = [plan_journey(d, PAPER).duration + start_delay
                   for d in heights[n:] - heights[:-n]]
        rows.append(door_close + sum(flights) / len(flights) - advance + door_open)
    return rows


def performance(rows):
    """Return the performance times of table rows."""
    return [row['performance_time'] for row in rows]


def test_shipped_config_gives_the_node_defaults():
    """config/lift_kinematics.yaml holds the library's door defaults; the table uses them."""
    with open(CONFIG, encoding='utf-8') as stream:
        parameters = yaml.safe_load(stream)['/**']['ros__parameters']
    assert (parameters['door_open_time'], parameters['door_close_time']) == \
        (defaults.DOOR_OPEN_TIME, defaults.DOOR_CLOSE_TIME) == (2.5, 3.0)
    rows = table(['--config', str(CONFIG)])
    assert performance(rows) == pytest.approx(
        expected_performance(parameters['floor_heights'], 3.0, 2.5), rel=1e-12)


def test_config_door_times_with_start_delay_and_advance_opening(tmp_path):
    """The file's door times (1.8 s open, 2.2 s close) with a start delay and advance opening."""
    config = write_config(tmp_path / 'node.yaml', door_open_time=1.8, door_close_time=2.2)
    rows = table(['--config', config, '--start-delay', '0.3', '--advance-opening', '0.5'])
    assert performance(rows) == pytest.approx(
        expected_performance(HEIGHTS, 2.2, 1.8, start_delay=0.3, advance=0.5), rel=1e-12)


def test_options_override_the_config(tmp_path):
    """--door-close given wins over the file's; the door open time still comes from it."""
    config = write_config(tmp_path / 'node.yaml', door_open_time=1.8, door_close_time=2.2)
    rows = table(['--config', config, '--door-close', '4'])
    assert performance(rows) == pytest.approx(expected_performance(HEIGHTS, 4.0, 1.8),
                                              rel=1e-12)
    rows = table(['--config', config, '--door-open', '0', '--door-close', '0'])
    assert performance(rows) == [row['journey_time'] for row in rows]


def test_config_without_door_times_uses_the_node_defaults(tmp_path):
    """A file that does not set them: the node's defaults (2.5 s open, 3.0 s close)."""
    rows = table(['--config', write_config(tmp_path / 'node.yaml')])
    assert performance(rows) == pytest.approx(
        expected_performance(HEIGHTS, defaults.DOOR_CLOSE_TIME, defaults.DOOR_OPEN_TIME),
        rel=1e-12)


def test_whole_numbers_in_the_config_are_seconds(tmp_path):
    """door_open_time: 2 (a YAML integer) is 2 s, as the node takes whole numbers."""
    config = write_config(tmp_path / 'node.yaml', door_open_time=2, door_close_time=3)
    assert performance(table(['--config', config])) == pytest.approx(
        expected_performance(HEIGHTS, 3.0, 2.0), rel=1e-12)


def test_without_config_or_options_the_flight_time_alone():
    """--levels and no door option: the performance time is the journey time, exactly."""
    rows = table(['--levels', *map(str, HEIGHTS)])
    assert performance(rows) == [row['journey_time'] for row in rows]


@pytest.mark.parametrize('parameters, message', [
    ({'door_open_time': 'slow'},
     "door_open_time must be a number of seconds, got 'slow' (str)"),
    ({'door_close_time': -1.0}, 'door_close_time must be >= 0, got -1.0'),
    ({'door_open_time': math.nan}, 'door_open_time must be finite, got nan'),
    ({'door_close_time': True}, 'door_close_time must be a number of seconds, got True'),
    ({'door_open_time': float(np.nextafter(MAX_DOOR_TIME, math.inf))},
     'door_open_time must be at most 3600 s'),
])
def test_bad_door_times_in_the_config_are_one_line_errors(tmp_path, capsys, parameters,
                                                          message):
    """A bad door time in --config names the file and the parameter; status 2, no traceback."""
    config = write_config(tmp_path / 'node.yaml', **parameters)
    with pytest.raises(SystemExit) as exit_:
        main(['table', '--config', config], out=io.StringIO())
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert f'--config {config}: {message}' in err and 'Traceback' not in err
    assert len(err.strip().splitlines()) == 1


def test_door_times_at_the_bound():
    """flight_time_table takes a door time of MAX_DOOR_TIME and refuses the next float."""
    rows = flight_time_table(PAPER, interfloor_height=3.5, floors=1, door_open=MAX_DOOR_TIME)
    assert rows[0].performance_time == rows[0].journey_time + MAX_DOOR_TIME
    with pytest.raises(ValueError, match='door_open must be at most 3600 s'):
        flight_time_table(PAPER, interfloor_height=3.5, floors=1,
                          door_open=np.nextafter(MAX_DOOR_TIME, math.inf))
    with pytest.raises(TypeError, match='door_close must be a number of seconds'):
        flight_time_table(PAPER, interfloor_height=3.5, floors=1, door_close='3')
