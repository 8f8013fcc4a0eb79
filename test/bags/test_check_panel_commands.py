"""A power door's ~/velocity_command: each message paired once, all its columns, in process.

The bag (:mod:`support.power_door_bag`): a center door opens while the car rests; the
recorder holds one command back past the next set-point two ticks after a changed one, and
the tick after that comes late (its step leaves room for a tick the recorder may have lost).
Paired column by column, as check-bag did, the left panel's column failed and its report
followed log order: it failed a second, right value of the burst too and counted a set-point
lost (CI: test/e2e/test_bag_power_door.py::test_a_panel_velocity_command_off_its_motion_fails
on a real bag, "2 differ"). Paired once, the car's and the panels' columns together, and
reported by the fewest values that differ, exactly the changed message fails.
"""

import shutil

from lift_kinematics.bags.read import num
from support.bag_records import write_records
from support.bags import check_report
from support.power_door_bag import NODE, opening_ticks, power_door_records

TOPIC = f'{NODE}/velocity_command'


def _tick():
    """Return the tick whose left-panel command is changed: mid-opening."""
    ticks = opening_ticks()
    return ticks[len(ticks) // 2]


def _check(tmp_path, changed=None):
    tick = _tick()
    path = tmp_path / 'door'
    shutil.rmtree(path, ignore_errors=True)
    records = power_door_records(changed, burst=(tick + 2,), late=(tick + 4,))
    return check_report(write_records(path, records), allow_no_journey=True)


def _line(text, name):
    (line,) = [line for line in text.splitlines() if line.startswith(f'  {name}: ')
               and ' values equal ' in line]
    return line


def test_the_bag_with_its_burst_and_late_tick_passes(tmp_path):
    report, text = _check(tmp_path)
    assert not report.problems, text
    for name in (TOPIC, f'{TOPIC} lift_car_door_left', f'{TOPIC} lift_car_door_right'):
        assert _line(text, name).startswith(
            f'  {name}: 150 of 150 values equal the velocity of their own set-point'), text


def test_one_panel_value_off_fails_that_message_alone(tmp_path):
    tick = _tick()
    velocity = [r.message.data for r in power_door_records() if r.topic == TOPIC][tick][1]
    assert velocity > 0.1  # the panels move
    report, text = _check(tmp_path, (tick, 0.05))
    column = f'{TOPIC} lift_car_door_left'
    (problem,) = report.problems  # the left panel's only: the car's and the right's pass
    head = (f'{column} values that differ from the velocity of their own set-point (1): '
            f'message #{tick} on {column} (log time ')
    assert problem.startswith(head), text
    assert (f'found {num(velocity + 0.05)} m/s, but its set-point has {num(velocity)} m/s '
            f'(message #{tick} on {NODE}/reference ') in problem, text
    assert _line(text, column).endswith('; 1 differ'), text  # no set-point counted lost
    for name in (TOPIC, f'{TOPIC} lift_car_door_right'):
        assert 'differ' not in _line(text, name) and ' lost' not in _line(text, name), text
