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
  following its car's ``/lift_<i>/joint_states``.
"""

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'lift_kinematics'
NODE_NAME = 'lift_kinematics'  # every lift's node name; its namespace tells them apart
MAX_LIFTS = 32
BOOLEANS = ['true', 'false']


def lift_namespace(number):
    """Return the namespace of lift ``number`` (1..N): ``lift_<number>``."""
    return f'lift_{number}'


def launch_lifts(context):
    """Return every lift's node (and simulator) for the launch arguments of ``context``."""
    text = LaunchConfiguration('lifts').perform(context)
    if not text.isdigit() or not 1 <= int(text) <= MAX_LIFTS:
        raise ValueError(f'lifts must be a whole number from 1 to {MAX_LIFTS}, not {text!r}')
    config = LaunchConfiguration('config').perform(context) or \
        f'{get_package_share_directory(PACKAGE)}/config/lift_kinematics.yaml'
    rmf = LaunchConfiguration('rmf').perform(context) == 'true'
    sim = LaunchConfiguration('sim').perform(context) == 'true'
    nodes = []
    for number in range(1, int(text) + 1):
        namespace = lift_namespace(number)
        parameters = {}
        if rmf:
            parameters['rmf_lift_name'] = namespace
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
    return nodes


def generate_launch_description():
    """Return the launch description: the arguments, then the lifts."""
    return LaunchDescription([
        DeclareLaunchArgument('lifts', default_value='4',
                              description=f'how many lifts (1 to {MAX_LIFTS})'),
        DeclareLaunchArgument('config', default_value='',
                              description='parameters file of every lift (default: the '
                              'installed config/lift_kinematics.yaml)'),
        DeclareLaunchArgument('rmf', default_value='false', choices=BOOLEANS,
                              description='lift i is the Open-RMF lift lift_i'),
        DeclareLaunchArgument('sim', default_value='false', choices=BOOLEANS,
                              description='a MuJoCo car per lift, the lift following it'),
        OpaqueFunction(function=launch_lifts),
    ])
