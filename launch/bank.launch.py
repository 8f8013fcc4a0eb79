"""Launch a bank of lifts: N lift nodes, each in its namespace, optionally RMF lifts, simulated.

``ros2 launch lift_kinematics bank.launch.py [lifts:=4] [rmf:=true] [sim:=true]
[config:=building.yaml]``

Launch arguments:

- ``lifts`` (default ``4``, 1 to 32): how many lifts; lift i (1..N) is the node
  ``/lift_<i>/lift_kinematics``, its topics and services under ``/lift_<i>/lift_kinematics/``;
- ``config`` (default: the installed ``config/lift_kinematics.yaml``): the parameters file
  every lift reads (a shared building: its ``/**`` key applies to every lift; a block keyed
  ``/lift_2/lift_kinematics:`` gives one lift its own floors or limits);
- ``rmf`` (default ``false``): ``true`` makes lift i the Open-RMF lift ``lift_<i>``
  (``rmf_lift_name``; docs/rmf.md), all serving the one ``/lift_requests`` and publishing
  the one ``/lift_states``, as RMF expects a building's lifts;
- ``sim`` (default ``false``): ``true`` starts a MuJoCo car (``lift_sim_node``) per lift in
  its namespace, following its ``~/joint_trajectory``; each simulator's clock is its lift's
  own (``/lift_<i>/clock``, remapped from ``/clock`` in both), the lift on sim time and
  following its car's ``/lift_<i>/joint_states``;
- ``rviz`` (default ``false``): ``true`` shows the bank in RViz (``rviz2``, with ``tf2_ros``'s
  ``static_transform_publisher``: both in a desktop install): lift i's ``frame_id`` is
  ``lift_<i>_shaft``, placed in ``world`` at x = (i - 1) * ``spacing``, and RViz opens a
  configuration for the N lifts (lift_kinematics/ros/bank_view.py; ``config/bank.rviz`` is
  the 4-lift one) with each lift's ``~/markers``;
- ``spacing`` (default ``3.0``, m, > 0): the distance between neighbouring shafts in RViz.
"""

import tempfile

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from lift_kinematics.ros.bank_view import (
    bank_rviz_text, checked_spacing, DEFAULT_LIFTS, DEFAULT_SPACING_M, lift_namespace,
    shaft_frame, shaft_offset, WORLD_FRAME)

PACKAGE = 'lift_kinematics'
NODE_NAME = 'lift_kinematics'  # every lift's node name; its namespace tells them apart
MAX_LIFTS = 32
BOOLEANS = ['true', 'false']


def bank_view(lifts, spacing):
    """Return the static transforms of the ``lifts`` shafts and RViz on their configuration.

    The configuration is written for this launch to a file of its own (``/tmp``), kept.
    """
    transforms = [
        Node(package='tf2_ros', executable='static_transform_publisher',
             name=f'{lift_namespace(number)}_shaft_frame',
             arguments=['--x', repr(shaft_offset(number, spacing)), '--frame-id', WORLD_FRAME,
                        '--child-frame-id', shaft_frame(number)], output='screen')
        for number in range(1, lifts + 1)]
    with tempfile.NamedTemporaryFile('w', prefix='bank_', suffix='.rviz',
                                     delete=False) as config:
        config.write(bank_rviz_text(lifts, spacing, NODE_NAME))
    return [*transforms, Node(package='rviz2', executable='rviz2', name='bank_rviz',
                              arguments=['-d', config.name], output='screen')]


def launch_lifts(context):
    """Return every lift's node (and simulator) for the launch arguments of ``context``."""
    text = LaunchConfiguration('lifts').perform(context)
    if not text.isdigit() or not 1 <= int(text) <= MAX_LIFTS:
        raise ValueError(f'lifts must be a whole number from 1 to {MAX_LIFTS}, not {text!r}')
    config = LaunchConfiguration('config').perform(context) or \
        f'{get_package_share_directory(PACKAGE)}/config/lift_kinematics.yaml'
    rmf = LaunchConfiguration('rmf').perform(context) == 'true'
    sim = LaunchConfiguration('sim').perform(context) == 'true'
    rviz = LaunchConfiguration('rviz').perform(context) == 'true'
    spacing = checked_spacing(LaunchConfiguration('spacing').perform(context))
    nodes = []
    for number in range(1, int(text) + 1):
        namespace = lift_namespace(number)
        parameters = {}
        if rmf:
            parameters['rmf_lift_name'] = namespace
        if rviz:
            parameters['frame_id'] = shaft_frame(number)
        clock = []
        if sim:
            parameters.update(use_sim_time=True,
                              measured_joint_states=f'/{namespace}/joint_states',
                              publish_velocity_command=False)
            clock = [('/clock', f'/{namespace}/clock')]
            nodes.append(Node(
                package=PACKAGE, executable='lift_sim_node', name='lift_sim',
                namespace=namespace, parameters=[{'command': 'trajectory'}],
                remappings=[*clock, ('lift_kinematics/joint_trajectory',
                                     f'/{namespace}/{NODE_NAME}/joint_trajectory')],
                output='screen'))
        nodes.append(Node(
            package=PACKAGE, executable='lift_kinematics_node', name=NODE_NAME,
            namespace=namespace, parameters=[config, parameters], remappings=clock,
            output='screen'))
    return nodes + (bank_view(int(text), spacing) if rviz else [])


def generate_launch_description():
    """Return the launch description: the arguments, then the lifts."""
    return LaunchDescription([
        DeclareLaunchArgument('lifts', default_value=str(DEFAULT_LIFTS),
                              description=f'how many lifts (1 to {MAX_LIFTS})'),
        DeclareLaunchArgument('config', default_value='',
                              description='parameters file of every lift (default: the '
                              'installed config/lift_kinematics.yaml)'),
        DeclareLaunchArgument('rmf', default_value='false', choices=BOOLEANS,
                              description='lift i is the Open-RMF lift lift_i'),
        DeclareLaunchArgument('sim', default_value='false', choices=BOOLEANS,
                              description='a MuJoCo car per lift, the lift following it'),
        DeclareLaunchArgument('rviz', default_value='false', choices=BOOLEANS,
                              description='the bank in RViz, shafts side by side'),
        DeclareLaunchArgument('spacing', default_value=repr(DEFAULT_SPACING_M),
                              description='m between neighbouring shafts in RViz (> 0)'),
        OpaqueFunction(function=launch_lifts),
    ])
