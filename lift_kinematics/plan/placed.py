"""A ``plan_journey`` journey placed in the shaft: the motion interface in absolute positions.

The car and check-bag hold every motion they follow as one kind of object, with absolute
positions: a :class:`~lift_kinematics.plan.move.Motion` (a goal, re-target, cancel or stop) or a
:class:`PlacedJourney` (a ``~/plan_journey`` journey started at a position). Both have
``state``, ``end_position``, ``limits``, ``condition``, ``duration``, ``switch_times``,
``sample(t)`` (absolute position), :meth:`stream_values` (what a set-point carries) and
``state_at(t)``.

A journey's set-points keep the values the stream always gave it, bit for bit: position
start + D(t) and distance D(t) (not position - start, which can differ in its last bit).
Every quantity is SI (m, m/s, m/s^2, m/s^3, s) and float64.
"""

from lift_kinematics.plan.journey import Sample
from lift_kinematics.plan.move import MotionState


class PlacedJourney:
    """``journey`` (a :class:`~lift_kinematics.Journey`) from rest at ``start_position`` (m).

    :ivar journey: the Journey (its D(t) is relative to the start)
    :ivar state: the MotionState it starts from: at rest at the start position
    :ivar end_position: start position + d, m
    """

    __slots__ = ('journey', 'state', 'end_position')

    def __init__(self, journey, start_position):
        """Place ``journey`` at ``start_position`` (m, float)."""
        self.journey = journey
        self.state = MotionState(start_position, 0.0, 0.0)
        self.end_position = start_position + journey.distance

    limits = property(lambda self: self.journey.limits, doc='The LiftLimits it keeps.')
    condition = property(lambda self: self.journey.condition, doc="'A', 'B' or 'C'.")
    duration = property(lambda self: self.journey.duration, doc='Journey time T, s.')
    switch_times = property(lambda self: self.journey.switch_times,
                            doc='Phase boundary times t1..tn, s (read-only array).')

    def __repr__(self):
        """Show the journey and where it starts."""
        return f'PlacedJourney({self.journey!r}, start_position={self.state.position!r})'

    def sample(self, time):
        """Return J, A, V and the absolute position start + D(t) at ``time`` (s; array or not)."""
        s = self.journey.sample(time)
        return Sample(s.time, s.jerk, s.acceleration, s.velocity,
                      self.state.position + s.position)

    def stream_values(self, time):
        """Return a set-point's (J, A, V, position, distance) at ``time``: distance is D(t)."""
        s = self.journey.sample(time)
        return s.jerk, s.acceleration, s.velocity, self.state.position + s.position, s.position

    def state_at(self, time):
        """Return the :class:`MotionState` (floats) at ``time`` s, to re-plan from."""
        s = self.sample(float(time))
        return MotionState(float(s.position), float(s.velocity), float(s.acceleration))
