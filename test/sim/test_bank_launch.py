"""launch/bank.launch.py as launched: N lifts, each in its namespace, RMF names, a simulator each.

Evaluated with the stand-ins of the launch packages (test/support/launch_description.py),
as sim.launch.py is; no ROS started. test/e2e/test_bank_dispatch.py starts two of its lifts
for real, from the command lines launch_ros would run.
"""

from pathlib import Path
import re

import pytest
import yaml
from support.constants import REPO
from support.launch_description import command_line, describe, LaunchRefused

BANK_LAUNCH = REPO / 'launch' / 'bank.launch.py'


def installed_config():
    """Return the installed config's path (the default every lift reads)."""
    from ament_index_python.packages import get_package_share_directory
    return f'{get_package_share_directory("lift_kinematics")}/config/lift_kinematics.yaml'


def test_bank_launch_defaults_to_four_lifts_in_their_namespaces(tmp_path):
    """By default 4 lifts, /lift_1/lift_kinematics .. /lift_4/..., on the installed config."""
    description = describe(BANK_LAUNCH)
    assert description.values == {'lifts': '4', 'config': '', 'rmf': 'false', 'sim': 'false',
                                  'rviz': 'false', 'spacing': '3.0'}
    assert [(n.executable, n.namespace, n.name) for n in description.nodes] == [
        ('lift_kinematics_node', f'lift_{i}', 'lift_kinematics') for i in range(1, 5)]
    for node in description.nodes:
        assert node.parameters == [installed_config(), {}]
        assert node.remappings == []
    lines = [command_line(node, tmp_path) for node in description.nodes]
    assert [(line.namespace, line.name) for line in lines] == [
        (f'lift_{i}', 'lift_kinematics') for i in range(1, 5)]
    assert lines[0].executable.endswith('/lib/lift_kinematics/lift_kinematics_node')


def test_bank_launch_names_rmf_lifts_and_shares_a_building(tmp_path):
    """rmf:=true names lift i lift_i; config:= is every lift's parameters file."""
    building = tmp_path / 'building.yaml'
    building.write_text('/**:\n  ros__parameters: {}\n')
    nodes = describe(BANK_LAUNCH, lifts='2', rmf='true', config=str(building)).nodes
    assert [node.parameters for node in nodes] == [
        [str(building), {'rmf_lift_name': 'lift_1'}],
        [str(building), {'rmf_lift_name': 'lift_2'}]]


def test_bank_launch_gives_each_lift_a_simulator_on_its_own_clock():
    """sim:=true: a lift_sim_node per lift in its namespace, driving it, on its own clock."""
    nodes = describe(BANK_LAUNCH, lifts='3', sim='true').nodes
    assert [(n.executable, n.namespace) for n in nodes] == [
        (executable, f'lift_{i}') for i in range(1, 4)
        for executable in ('lift_sim_node', 'lift_kinematics_node')]
    for number in range(1, 4):
        sim, lift = nodes[2 * number - 2:2 * number]
        clock = ('/clock', f'/lift_{number}/clock')
        assert sim.remappings == [clock, ('lift_kinematics/joint_trajectory',
                                          f'/lift_{number}/lift_kinematics/joint_trajectory')]
        assert sim.parameters == [{'command': 'trajectory'}]
        assert lift.remappings == [clock]
        assert lift.parameters == [installed_config(), {
            'use_sim_time': True, 'measured_joint_states': f'/lift_{number}/joint_states',
            'publish_velocity_command': False}]


@pytest.mark.parametrize('lifts', ['0', '33', 'two', '-1', '2.0'])
def test_bank_launch_refuses_a_bad_number_of_lifts(lifts):
    with pytest.raises(ValueError, match=re.escape(f'lifts must be a whole number from 1 to '
                                                   f'32, not {lifts!r}')):
        describe(BANK_LAUNCH, lifts=lifts)


@pytest.mark.parametrize('arguments, says', [
    ({'rmf': 'yes'}, "argument 'rmf': 'yes' is not one of"),
    ({'sim': '1'}, "argument 'sim': '1' is not one of"),
    ({'namespace': '/a'}, "declares no argument ['namespace']"),
])
def test_bank_launch_refuses_arguments(arguments, says):
    with pytest.raises(LaunchRefused, match=re.escape(says)):
        describe(BANK_LAUNCH, **arguments)


def test_bank_launch_shows_the_bank_in_rviz_shafts_side_by_side():
    """rviz:=true: each lift in its own shaft frame, placed in world, and RViz on all of them."""
    nodes = describe(BANK_LAUNCH, lifts='3', rviz='true', spacing='2.5').nodes
    lifts, transforms, (rviz,) = nodes[:3], nodes[3:6], nodes[6:]
    assert [node.parameters[1] for node in lifts] == [
        {'frame_id': f'lift_{i}_shaft'} for i in range(1, 4)]
    assert [(t.package, t.executable, t.name, t.arguments) for t in transforms] == [
        ('tf2_ros', 'static_transform_publisher', f'lift_{i}_shaft_frame',
         ['--x', x, '--frame-id', 'world', '--child-frame-id', f'lift_{i}_shaft'])
        for i, x in ((1, '0.0'), (2, '2.5'), (3, '5.0'))]
    assert (rviz.package, rviz.executable, rviz.arguments[0]) == ('rviz2', 'rviz2', '-d')
    config = yaml.safe_load(Path(rviz.arguments[1]).read_text())
    Path(rviz.arguments[1]).unlink()
    manager = config['Visualization Manager']
    assert manager['Global Options']['Fixed Frame'] == 'world'
    markers = [d for d in manager['Displays'] if d['Class'] == 'rviz_default_plugins/MarkerArray']
    # Each lift's ~/markers, on the QoS the node publishes them with.
    assert [(d['Name'], d['Topic']) for d in markers] == [
        (f'lift_{i}', {'Value': f'/lift_{i}/lift_kinematics/markers', 'Depth': 10,
                       'Reliability Policy': 'Reliable', 'Durability Policy': 'Volatile',
                       'History Policy': 'Keep Last'}) for i in range(1, 4)]
    assert manager['Views']['Current']['Focal Point'] == {'X': 2.5, 'Y': 0.0, 'Z': 10.0}


def test_bank_rviz_qos_is_the_markers_publishers():
    """The displays' QoS is REFERENCE_QOS, on which ~/markers is published."""
    from lift_kinematics.ros.bank_view import bank_rviz
    from lift_kinematics.ros.qos import REFERENCE_QOS
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, ReliabilityPolicy
    topic = bank_rviz(1, 3.0, 'lift_kinematics')['Visualization Manager']['Displays'][2]['Topic']
    assert (REFERENCE_QOS.depth, REFERENCE_QOS.history, REFERENCE_QOS.reliability,
            REFERENCE_QOS.durability) == (topic['Depth'], HistoryPolicy.KEEP_LAST,
                                          ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE)
    assert (topic['History Policy'], topic['Reliability Policy'],
            topic['Durability Policy']) == ('Keep Last', 'Reliable', 'Volatile')


def test_shipped_bank_rviz_is_the_default_bank_view():
    """config/bank.rviz is what the launch writes for its default 4 lifts, 3 m apart."""
    from lift_kinematics.ros.bank_view import bank_rviz_text
    shipped = (REPO / 'config' / 'bank.rviz').read_text()
    assert shipped == bank_rviz_text(4, 3.0, 'lift_kinematics')
    defaults = describe(BANK_LAUNCH).values
    assert (defaults['lifts'], defaults['spacing'], defaults['rviz']) == ('4', '3.0', 'false')


@pytest.mark.parametrize('spacing', ['0', '-3', 'nan', 'inf', 'wide', '0.0'])
def test_bank_launch_refuses_a_bad_spacing(spacing):
    with pytest.raises(ValueError, match=re.escape(
            f'spacing must be a finite distance > 0 m, not {spacing!r}')):
        describe(BANK_LAUNCH, rviz='true', spacing=spacing)
