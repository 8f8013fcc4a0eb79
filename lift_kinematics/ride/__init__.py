"""Ride quality of a lift run from its acceleration, after ISO 18738-1 (numpy, scipy; no ROS)."""
