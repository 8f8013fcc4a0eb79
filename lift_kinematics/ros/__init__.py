"""The ROS 2 node and everything that touches rclpy or messages.

The node, its entry point, the stream, the outputs, QoS, topic names, the RMF message import
and the signal handling. It translates between messages and :mod:`lift_kinematics.car`,
where the rules live.
"""
