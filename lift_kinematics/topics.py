"""The node's topics as a recorder and a checker see them, and the bag commands' defaults.

Pure Python (no rclpy, no rosbags), so the command line can build its parser from these
names without loading either. The QoS of the topics is in :mod:`lift_kinematics.qos`.
"""

INTERFACE_PACKAGE = 'lift_kinematics_interfaces'
REFERENCE_TYPE = 'lift_kinematics_interfaces/msg/LiftReference'
JOURNEY_TYPE = 'lift_kinematics_interfaces/msg/Journey'
VELOCITY_TYPE = 'std_msgs/msg/Float64'
# The node's private topics (relative to its fully qualified name) and their types.
TOPIC_TYPES = {
    'reference': REFERENCE_TYPE,
    'reference_velocity': VELOCITY_TYPE,
    'journey': JOURNEY_TYPE,
}
CUSTOM_TYPES = (REFERENCE_TYPE, JOURNEY_TYPE)
DEFAULT_NODE = '/lift_kinematics'

STORAGES = ('mcap', 'sqlite3')
DEFAULT_STORAGE = 'mcap'
# The node publishes journey.sample(t) itself, so a faithful bag matches to rounding (0 in
# practice); the same absolute bound applies to every quantity (m, m/s, m/s^2, m/s^3, s).
DEFAULT_TOLERANCE = 1e-9
# s a step between consecutive set-points may exceed the stream's period by (check-bag)
DEFAULT_MAX_GAP = 0.5
