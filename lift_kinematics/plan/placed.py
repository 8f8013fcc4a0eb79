"""A ``plan_journey`` journey placed in the shaft: the motion interface in absolute positions.

The car and check-bag hold every motion they follow as a
:class:`~lift_kinematics.plan.motion.CarMotion`, with absolute positions: a
:class:`~lift_kinematics.plan.move.Motion` (a goal, re-target, cancel or stop) or a
:class:`PlacedJourney` (a ``~/plan_journey`` journey started at a position).

A journey's set-points keep the values the stream always gave it, bit for bit: position
start + D(t) and distance D(t) (not position - start, which can differ in its last bit).
Every quantity is SI (m, m/s, m/s^2, m/s^3, s) and float64.
"""

import numpy as np
from numpy.typing import ArrayLike

from lift_kinematics.plan.journey import LiftLimits, RestJourney, Sample
from lift_kinematics.plan.move import MotionState, StreamValues


class PlacedJourney:
    """``journey`` (a :class:`~lift_kinematics.Journey`) from rest at ``start_position`` (m).

    :ivar journey: the Journey (its D(t) is relative to the start)
    :ivar state: the MotionState it starts from: at rest at the start position
    :ivar end_position: start position + d, m
    """

    __slots__ = ('journey', 'state', 'end_position')

    def __init__(self, journey: RestJourney, start_position: float) -> None:
        """Place ``journey`` at ``start_position`` (m, float)."""
        self.journey = journey
        self.state = MotionState(start_position, 0.0, 0.0)
        self.end_position = start_position + journey.distance

    @property
    def limits(self) -> LiftLimits:
        """The LiftLimits it keeps."""
        return self.journey.limits

    @property
    def condition(self) -> str:
        """'A', 'B' or 'C'."""
        return self.journey.condition

    @property
    def duration(self) -> float:
        """Journey time T, s."""
        return self.journey.duration

    @property
    def switch_times(self) -> np.ndarray:
        """Phase boundary times t1..tn, s (read-only array)."""
        return self.journey.switch_times

    def __repr__(self) -> str:
        """Show the journey and where it starts."""
        return f'PlacedJourney({self.journey!r}, start_position={self.state.position!r})'

    def sample(self, time: ArrayLike) -> Sample:
        """Return J, A, V and the absolute position start + D(t) at ``time`` (s; array or not)."""
        s = self.journey.sample(time)
        return Sample(s.time, s.jerk, s.acceleration, s.velocity,
                      self.state.position + s.position)

    def stream_values(self, time: ArrayLike) -> StreamValues:
        """Return a set-point's (J, A, V, position, distance) at ``time``: distance is D(t)."""
        s = self.journey.sample(time)
        return s.jerk, s.acceleration, s.velocity, self.state.position + s.position, s.position

    def state_at(self, time: float) -> MotionState:
        """Return the :class:`MotionState` (floats) at ``time`` s, to re-plan from."""
        s = self.sample(float(time))
        return MotionState(float(s.position), float(s.velocity), float(s.acceleration))
