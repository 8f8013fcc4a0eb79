"""Launch lift_kinematics_node with its config file (launch_ros conventions).

``ros2 launch lift_kinematics lift_kinematics.launch.py [node_name:=car_2] [namespace:=/bank_a]``

Launch arguments:

- ``namespace`` (default ''): the node's namespace, e.g. ``/bank_a``;
- ``node_name`` (default ``lift_kinematics``): the node's name, e.g. ``car_2``;
- ``config`` (default: the installed ``config/lift_kinematics.yaml``): parameters file;
- ``use_sim_time`` (default ``false``): ``true`` under a simulator that publishes /clock.

The config's ``/**`` key applies to any name and namespace. For ros2_control remaps see the
README, "Simulators and ros2_control".
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    """Return the launch description: the arguments and the node."""
    default_config = PathJoinSubstitution(
        [FindPackageShare('lift_kinematics'), 'config', 'lift_kinematics.yaml'])
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value='',
                              description='namespace of the node'),
        DeclareLaunchArgument('node_name', default_value='lift_kinematics',
                              description='name of the node'),
        DeclareLaunchArgument('config', default_value=default_config,
                              description='parameters file of the node'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='follow /clock (true under a simulator)'),
        Node(
            package='lift_kinematics',
            executable='lift_kinematics_node',
            name=LaunchConfiguration('node_name'),
            namespace=LaunchConfiguration('namespace'),
            parameters=[LaunchConfiguration('config'),
                        {'use_sim_time': LaunchConfiguration('use_sim_time')}],
            output='screen',
        ),
    ])
