"""What ``~/journey`` says about a motion, and the motion rebuilt from what it says.

ROS-free and shared: the node announces each motion the car's stream follows with
:func:`announce`; check-bag rebuilds a recorded motion with :func:`rebuild` from the announced
kind, start state, target and limits, announces the rebuilt one and compares field by field,
then compares every set-point with the rebuilt motion's ``stream_values``. A motion is a
:class:`~lift_kinematics.plan.motion.CarMotion`, in absolute positions: a
:class:`~lift_kinematics.Motion` (a goal, re-target, cancel or stop) or a
:class:`~lift_kinematics.plan.placed.PlacedJourney` (a ``~/plan_journey`` journey).
The kinds of motion are the car's (:mod:`lift_kinematics.car.rules`).
Every quantity is SI (m, m/s, m/s^2, m/s^3, s) and float64.
"""

from typing import NamedTuple

from lift_kinematics.car.ratings import FOUR_JERK_NAMES
from lift_kinematics.car.rules import CANCEL, GOAL, JOURNEY, Kind, RETARGET, STOP
from lift_kinematics.plan.journey import LiftLimits, plan_journey
from lift_kinematics.plan.motion import CarMotion
from lift_kinematics.plan.move import MotionState, plan_move, plan_stop
from lift_kinematics.plan.placed import PlacedJourney

# The Journey message's constants for the kinds of motion, of the same names.
KIND_CODES = {JOURNEY: 1, GOAL: 2, RETARGET: 3, CANCEL: 4, STOP: 5}
KIND_NAMES = {code: kind for kind, code in KIND_CODES.items()}
# Kinds that start at rest by definition (a journey; a goal taken while the car rests).
FROM_REST = (JOURNEY, GOAL)


class Announcement(NamedTuple):
    """What ``~/journey`` says about one motion (see lift_kinematics_interfaces Journey)."""

    motion_id: int  # the stream's counter: 1, 2, ...
    kind: Kind  # JOURNEY, GOAL, RETARGET, CANCEL or STOP
    goal_floor: str  # the goal's floor (GOAL, RETARGET), the floor a CANCEL stops at, or ''
    start_ns: int  # start instant on the node clock (ns)
    start: MotionState  # exact state at start_ns (m, m/s, m/s^2)
    target: float  # where the motion ends at rest (m, absolute)
    distance: float  # JOURNEY: d; else target - start.position (m, signed)
    limits: LiftLimits  # the limits used
    condition: str  # 'A', 'B' or 'C' for a motion from rest, else ''
    duration: float  # s from start_ns to rest
    peak_velocity: float  # from rest: the journey's largest speed (m/s), else 0
    peak_acceleration: float  # from rest: the journey's largest |A| (m/s^2), else 0
    switch_times: tuple[float, ...]  # phase end times since the start (s); last: the duration


def announced_limits(message) -> LiftLimits:
    """Return the LiftLimits a ``~/journey`` message (or any object of its fields) announces.

    max_velocity, max_acceleration, max_jerk and the four jerks and b each as announced (a 0
    is refused by LiftLimits, naming it); a four-jerk field the message's type lacks (an
    older node's bag) is unset: one jerk, one acceleration limit.

    :raises ValueError: naming a field that is not finite and > 0
    """
    return LiftLimits(message.max_velocity, message.max_acceleration, message.max_jerk,
                      **{name: getattr(message, name, None) for name in FOUR_JERK_NAMES})


def largest_acceleration(journey) -> float:
    """Return a rest-to-rest journey's largest |A| (m/s^2): of its speed-up or its slow-down.

    A :class:`~lift_kinematics.plan.journey.FourJerkJourney` has a peak deceleration of its
    own (at most b); Peters' journey is symmetric.
    """
    return max(journey.peak_acceleration, getattr(journey, 'peak_deceleration', 0.0))


def announce(motion_id: int, kind: Kind, goal_floor: str, start_ns: int,
             motion: CarMotion) -> Announcement:
    """Return the :class:`Announcement` of ``motion``.

    A motion from rest (it has a condition) gets the peaks of the journey it follows.
    """
    journey = motion.journey
    start = motion.state
    distance = journey.distance if journey is not None else motion.end_position - start.position
    return Announcement(
        motion_id, kind, goal_floor, start_ns, start, motion.end_position, distance,
        motion.limits, motion.condition or '', motion.duration,
        journey.peak_velocity if journey else 0.0,
        largest_acceleration(journey) if journey else 0.0,
        tuple(motion.switch_times.tolist()))


def rebuild(kind: Kind, start: MotionState, target: float, distance: float,
            limits: LiftLimits) -> CarMotion:
    """Plan the motion an announcement describes, as the car planned it.

    JOURNEY: ``plan_journey(distance, limits)`` placed at the start position; STOP:
    ``plan_stop(start, limits)``, or ``plan_move(start, target, limits)`` for a stop the car
    brought to rest short of the shortest stop's end, inside the shaft; GOAL, RETARGET,
    CANCEL: ``plan_move(start, target, limits)``.

    :param start: the announced MotionState; :param target: m; :param distance: m
    :raises ValueError: for an unknown kind, a JOURNEY or GOAL that does not start at rest,
        or a motion the library refuses (its reason)
    """
    if kind not in KIND_CODES:
        raise ValueError(f'unknown kind of motion {kind!r}')
    if kind in FROM_REST and (start.velocity, start.acceleration) != (0.0, 0.0):
        raise ValueError(f'a {kind} starts at rest, but start_velocity is {start.velocity!r} '
                         f'm/s and start_acceleration {start.acceleration!r} m/s^2')
    if kind == JOURNEY:
        return PlacedJourney(plan_journey(distance, limits), start.position)
    if kind == STOP:  # the shortest stop, or one ending short of it inside the shaft
        stop = plan_stop(start, limits)
        return stop if stop.end_position == target else plan_move(start, target, limits)
    return plan_move(start, target, limits)
