"""The node's topics as a recorder and a checker see them, and the bag commands' defaults.

Pure Python (no rclpy, no rosbags), so the command line can build its parser from these
names without loading either. The QoS of the topics is in :mod:`lift_kinematics.ros.qos`.
"""

from lift_kinematics.car.parameters import PARAMETERS

INTERFACE_PACKAGE = 'lift_kinematics_interfaces'
REFERENCE_TYPE = 'lift_kinematics_interfaces/msg/LiftReference'
JOURNEY_TYPE = 'lift_kinematics_interfaces/msg/Journey'
VELOCITY_TYPE = 'std_msgs/msg/Float64'
# The standard outputs (lift_kinematics.ros.outputs); each can be switched off on the node.
JOINT_STATE_TYPE = 'sensor_msgs/msg/JointState'
COMMAND_TYPE = 'std_msgs/msg/Float64MultiArray'
TRAJECTORY_TYPE = 'trajectory_msgs/msg/JointTrajectory'
CAR_STATE_TYPE = 'lift_kinematics_interfaces/msg/CarState'
# An accelerometer (lift_sim_node's ~/imu, a real car's): `record --imu` records it.
IMU_TYPE = 'sensor_msgs/msg/Imu'
# The node's topics a bag holds: the core ones every node publishes...
CORE_TOPICS = {
    'reference': REFERENCE_TYPE,
    'reference_velocity': VELOCITY_TYPE,
    'journey': JOURNEY_TYPE,
}
# ... and the standard outputs, which an older node's bag lacks. ~/markers is not recorded: it
# draws the reference car (its position is ~/joint_states') and would add a MarkerArray with
# texts ten times a second to every bag, with nothing for check-bag to compare.
OUTPUT_TOPICS = {
    'joint_states': JOINT_STATE_TYPE,
    'velocity_command': COMMAND_TYPE,
    'joint_trajectory': TRAJECTORY_TYPE,
}
# ... and the car's state, with its door (check-bag checks that no set-point moves while the
# door is not closed), which an older node's bag lacks.
STATE_TOPICS = {'car_state': CAR_STATE_TYPE}
# Private names (relative to the node's fully qualified name) and types of all of them.
TOPIC_TYPES = {**CORE_TOPICS, **OUTPUT_TOPICS, **STATE_TOPICS}
CUSTOM_TYPES = (REFERENCE_TYPE, JOURNEY_TYPE, CAR_STATE_TYPE)
DEFAULT_NODE = '/lift_kinematics'
# The measured car's sensor_msgs/JointState topic check-bag looks for (a simulator's, or
# joint_state_broadcaster's); `record --joint-states` records it.
MEASURED_TOPIC = '/joint_states'
# The node's default joint_name parameter, the joint check-bag expects unless told another.
DEFAULT_JOINT_NAME = PARAMETERS['joint_name'].default

STORAGES = ('mcap', 'sqlite3')
DEFAULT_STORAGE = 'mcap'
# The node publishes journey.sample(t) itself, so a faithful bag matches to rounding (0 in
# practice); the same absolute bound applies to every quantity (m, m/s, m/s^2, m/s^3, s).
DEFAULT_TOLERANCE = 1e-9
# m, m/s: the bound on a ~/joint_trajectory's quintic interpolation at the set-points of its
# motion (check-bag takes the larger of it and the tolerance). The knots carry the exact
# switch-time states on times rounded to the ns, which stretches each segment's time base by
# < 1 ns: a position error below v * 1 ns (5e-9 m at 5 m/s), a velocity error below a * 1 ns.
TRAJECTORY_TOLERANCE = 1e-8
# s a step between consecutive set-points may exceed the stream's period by (check-bag)
DEFAULT_MAX_GAP = 0.5
