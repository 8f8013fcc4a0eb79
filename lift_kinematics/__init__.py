"""Ideal lift kinematics (Peters): closed-form, time-optimal, jerk-limited lift motion.

The library (this package's ``kinematics`` and ``traffic`` modules) is pure numpy; the
ROS 2 node, bag tools and CLI sit on it in their own modules and are not imported here.
"""

from lift_kinematics.kinematics import (
    CONDITION_FULL_ACCELERATION, CONDITION_FULL_SPEED, CONDITION_NEITHER, Journey, LiftLimits,
    plan_journey, Sample)
from lift_kinematics.motion import Motion, MotionState, plan_move, plan_stop, stopping_position
from lift_kinematics.traffic import flight_time_table, FlightTime, journey_time

__all__ = [
    'CONDITION_FULL_ACCELERATION', 'CONDITION_FULL_SPEED', 'CONDITION_NEITHER', 'FlightTime',
    'Journey', 'LiftLimits', 'Sample', 'flight_time_table', 'journey_time', 'plan_journey',
    'Motion', 'MotionState', 'plan_move', 'plan_stop', 'stopping_position',
]
