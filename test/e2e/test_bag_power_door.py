"""A power door in bags (issue 26): check-bag rebuilds each door motion and checks its panels.

A real node with ``door_width`` (a center door, quick limits) recorded through a door cycle
(a goal to floor 1 opening the door, a goal back to G): check-bag rebuilds both door motions
from the car states at their start and passes the bag; the same bag with one joint state's
panel moved by 1 mm, or one door trajectory's knot, fails there; with the closing said 1 s
late (support.mutations.door_closed_late) it fails as a car that moved while the panels were
open.
"""

import dataclasses
import re

from lift_kinematics.bags.read import num
from lift_kinematics.ros import topics
import pytest
from support.bag_records import read_records, stamp_ns, write_records
from support.bags import check_report, copy_bag, fresh_lift, NODE, record_door_cycle
from support.mutations import door_closed_late

DOOR = {'door_width': 0.4, 'door_type': 'center', 'door_max_velocity': 0.5,
        'door_max_acceleration': 1.0, 'door_max_jerk': 10.0}


@pytest.fixture(scope='module')
def lift(start_lift_node, ros_probe):
    """Return the module's node (the recorder's default name), with a quick power door."""
    return fresh_lift(start_lift_node, ros_probe, NODE[1:], **DOOR)


@pytest.fixture(scope='module')
def recorded(lift, tmp_path_factory):
    """Record a door cycle; return the bag's path."""
    path = tmp_path_factory.mktemp('power_door') / 'door'
    record_door_cycle(lift, path, topics.DEFAULT_STORAGE)
    return path


def test_a_recorded_power_door_passes(recorded):
    report, text = check_report(recorded)
    assert not report.problems, text
    assert 'power door: 2 door motions rebuilt (travel 0.2 m)' in text, text
    # Each panel's ~/velocity_command column is paired and checked, exactly while it moves.
    for joint in ('lift_car_door_left', 'lift_car_door_right'):
        (line,) = [line for line in text.splitlines()
                   if line.startswith(f'  {NODE}/velocity_command {joint}: ')
                   and 'checked exactly' in line]
        assert int(line.split(': ')[1].split(' checked exactly')[0]) > 0, line


def test_a_panel_off_its_motion_fails(recorded, tmp_path):
    topic = NODE + '/joint_states'
    moved = []

    def shift(name, index, message):
        if name != topic or moved or not 0.0 < message.position[1] < 0.2:
            return message
        moved.append(index)
        position = message.position.copy()
        position[1] += 1e-3
        return dataclasses.replace(message, position=position)

    report, text = check_report(copy_bag(recorded, tmp_path / 'shifted', shift))
    assert moved and report.problems, text
    assert any(p.startswith('door panels that differ from their rebuilt door motion (1): '
                            f'joint state #{moved[0]} lift_car_door_left') for p in
               report.problems), text


def test_a_door_trajectory_off_its_knots_fails(recorded, tmp_path):
    topic = NODE + '/joint_trajectory'
    changed = []

    def bend(name, index, message):
        if name != topic or changed or not any(p.positions[1] for p in message.points):
            return message
        changed.append(index)
        point = message.points[1]
        positions = point.positions.copy()
        positions[2] += 1e-3
        points = list(message.points)
        points[1] = dataclasses.replace(point, positions=positions)
        return dataclasses.replace(message, points=points)

    report, text = check_report(copy_bag(recorded, tmp_path / 'bent', bend))
    assert changed, text
    assert any('its points are not the knots of its door motion' in p
               for p in report.problems), text


def test_a_car_that_moves_while_the_panels_are_open_fails(recorded, tmp_path):
    records = read_records(recorded)
    late = write_records(tmp_path / 'late', door_closed_late(1_000_000_000)(records))
    report, text = check_report(late)
    (moved,) = [p for p in report.problems if p.startswith(
        '~/reference set-points that move while a door panel is open by more than the door '
        'lock tolerance (')]
    first = float(moved.split(': the panels ', 1)[1].split(' m open', 1)[0])
    assert first > 0.005, text  # the car started with the rebuilt panels wide open


def test_a_panel_velocity_command_off_its_motion_fails(recorded, tmp_path):
    topic = NODE + '/velocity_command'
    changed = []

    def speed_up(name, index, message):
        # Mid-motion, by more than the panels' velocity changes from a tick to the next: no
        # tick the recorder might have lost between two set-points has it either.
        if name != topic or changed or not message.data[1] > 0.1:
            return message
        changed.append((index, float(message.data[1])))
        data = message.data.copy()
        data[1] += 0.05
        return dataclasses.replace(message, data=data)

    report, text = check_report(copy_bag(recorded, tmp_path / 'sped_up', speed_up))
    assert changed, text
    (index, value), column = changed[0], f'{topic} lift_car_door_left'
    (problem,) = report.problems  # the left panel's only: the car's and the right's pass
    head = (f'{column} values that differ from the velocity of their own set-point (1): '
            f'message #{index} on {column} (log time ')
    assert problem.startswith(head), text
    assert f'found {num(value + 0.05)} m/s, but its set-point has {num(value)} m/s' in problem
    # The set-point named is the tick's: its joint state has that panel velocity.
    stamp = int(re.search(r'stamp (\d+) ns\)$', problem).group(1))
    (state,) = [r.message for r in read_records(recorded) if r.topic == NODE + '/joint_states'
                and stamp_ns(r.message.header.stamp) == stamp]
    assert state.velocity[1] == value
