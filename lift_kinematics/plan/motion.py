"""The motion interface: what the car, check-bag, the announcements and the knots ask of a motion.

Three kinds of motion implement it, by their members' names and types (mypy checks it, below):

- :class:`~lift_kinematics.plan.journey.Journey` (``plan_journey``): rest to rest, its
  positions D(t) relative to its start;
- :class:`~lift_kinematics.plan.placed.PlacedJourney`: a Journey started at a position;
- :class:`~lift_kinematics.plan.move.Motion` (``plan_move``, ``plan_stop``): from any state.

:class:`Trajectory` is what all three share and :func:`~lift_kinematics.plan.knots.
trajectory_knots` takes. :class:`CarMotion` is a trajectory in absolute positions, as the car
follows it (:mod:`lift_kinematics.car.rules`), announces it
(:mod:`lift_kinematics.car.announcement`) and check-bag rebuilds it
(:mod:`lift_kinematics.bags.check`): a PlacedJourney or a Motion. Callers take the interface
and never ask which kind they hold. Every quantity is SI (m, m/s, m/s^2, m/s^3, s), float64.
"""

from __future__ import annotations

from typing import Protocol, TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from lift_kinematics.plan.journey import Journey, LiftLimits, RestJourney, Sample
    from lift_kinematics.plan.move import Motion, MotionState, StreamValues
    from lift_kinematics.plan.placed import PlacedJourney


class Trajectory(Protocol):
    """A motion in its own time, t = 0 at its start: its phases and its state at any t."""

    @property
    def duration(self) -> float:
        """Time from the start to rest, s."""

    @property
    def switch_times(self) -> np.ndarray:
        """End time of each phase, s (read-only, increasing); the last is the duration."""

    def sample(self, time: ArrayLike) -> Sample:
        """Return J, A, V and the position at ``time`` (s; a number or an array)."""


class CarMotion(Trajectory, Protocol):
    """A trajectory in absolute positions from an exact start state, as the car follows it."""

    @property
    def state(self) -> MotionState:
        """The state it starts from (time 0)."""

    @property
    def end_position(self) -> float:
        """Where it ends at rest, m."""

    @property
    def limits(self) -> LiftLimits:
        """The limits it keeps."""

    @property
    def condition(self) -> str | None:
        """From rest, the journey's condition 'A', 'B' or 'C'; else None."""

    @property
    def journey(self) -> RestJourney | None:
        """From rest, the ``plan_journey`` journey it follows (its distance, peaks); else None."""

    def stream_values(self, time: ArrayLike) -> StreamValues:
        """Return a set-point's (J, A, V, position, distance from the start) at ``time`` s."""

    def state_at(self, time: float) -> MotionState:
        """Return the state (floats) at ``time`` s, to re-plan from."""


if TYPE_CHECKING:  # each kind of motion implements its interface (mypy reports it if not)
    _TRAJECTORIES: tuple[type[Trajectory], ...] = (Journey, PlacedJourney, Motion)
    _CAR_MOTIONS: tuple[type[CarMotion], ...] = (PlacedJourney, Motion)
