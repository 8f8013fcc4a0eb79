"""Bags of lift_kinematics nodes: recording, reading, checking, re-indexing.

``check-bag`` holds a bag against the closed form; the message types rosbags needs live in
:mod:`lift_kinematics.bags.typestore`.
"""
