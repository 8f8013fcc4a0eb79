"""Library defaults: the limits of the paper's worked example (section 3.3), SI units.

The node takes its defaults from config/lift_kinematics.yaml, which holds the same values.
"""

MAX_VELOCITY = 2.5  # v, m/s
MAX_ACCELERATION = 1.0  # a, m/s^2
MAX_JERK = 2.0  # j, m/s^3
SAMPLE_PERIOD = 0.01  # s
