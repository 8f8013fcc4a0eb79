"""A power door in bags (issue 26): check-bag rebuilds each door motion and checks its panels.

A real node with ``door_width`` (a center door, quick limits) recorded through a door cycle
(a goal to floor 1 opening the door, a goal back to G): check-bag rebuilds both door motions
from the car states at their start and passes the bag; the same bag with one joint state's
panel moved by 1 mm, or one door trajectory's knot, fails there; with the closing said 1 s
late (support.mutations.door_closed_late) it fails as a car that moved while the panels were
open.
"""

import dataclasses

from lift_kinematics.ros import topics
import pytest
from support.bag_records import read_records, write_records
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
