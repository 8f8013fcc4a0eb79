"""launch/bank.launch.py as launched: N lifts, each in its namespace, RMF names, a simulator each.

Evaluated with the stand-ins of the launch packages (test/support/launch_description.py),
as sim.launch.py is; no ROS started. test/e2e/test_bank_dispatch.py starts two of its lifts
for real, from the command lines launch_ros would run.
"""

import re

import pytest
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
    assert description.values == {'lifts': '4', 'config': '', 'rmf': 'false', 'sim': 'false'}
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
