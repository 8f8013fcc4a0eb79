"""Library defaults: the limits of the paper's worked example (section 3.3), SI units.

The node's parameters of the same names (lowercase) default to these
(:mod:`lift_kinematics.car.parameters`); config/lift_kinematics.yaml holds the same values.
"""

MAX_VELOCITY = 2.5  # v, m/s
MAX_ACCELERATION = 1.0  # a, m/s^2
MAX_JERK = 2.0  # j, m/s^3
SAMPLE_PERIOD = 0.01  # s

# The door (car and landing door together; lift_kinematics.car.door), s. Typical times of a
# two-panel side-opening door 800 mm wide in lift traffic analysis (CIBSE Guide D, section 3,
# and Barney, Elevator Traffic Handbook, the table of door operating times): opening 2.5 s,
# closing 3.0 s (closing is slower: the kinetic-energy limit on a closing door).
DOOR_OPEN_TIME = 2.5  # door_open_time, s
DOOR_CLOSE_TIME = 3.0  # door_close_time, s
