"""The ROS-free lift car, over :mod:`lift_kinematics.plan` with a clock passed in.

Its rules (goals, preempts, cancels, stops, the shaft), the door, the ratings, the controller
around them, the measured car's supervision, what ``~/journey`` announces and the Open-RMF
session rules and adapter, where the car rests at start-up. No rclpy, no messages.
"""
