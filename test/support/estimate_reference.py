"""The estimate of a goal worked out floor by floor: the reference of Car.estimates.

:func:`reference_estimate` is what the car answered before the estimates of many floors
became one vectorised computation: a copy of the car takes the goal, with ``open_door``,
by ``go_to_floor`` itself (the same plan from the exact state now, the same checks, the
same door), and the estimate is read off the copy: arrival at the end of the goal's motion
(``Segment.end_ns``, after the door closed if it had to), or now at the floor the car rests
at; the door OPEN when the copy's door, told to open at arrival, says; a refused goal's
refusal as the error. :func:`reference_controller_estimate` adds the controller's rule
for a measured car, floor by floor as the controller applied it.
"""

import copy

from lift_kinematics.car.ratings import resolve_limits
from lift_kinematics.car.rules import Estimate, SUCCEEDED


def reference_estimate(car, floor, now_ns, **limits):
    """Return the Estimate of a goal to ``floor`` at ``now_ns`` on a copy of ``car``."""
    car._settle(now_ns)
    trial = copy.copy(car)
    trial._goal, trial._outcomes = copy.copy(car._goal), {}
    outcome = trial.go_to_floor(object(), floor, now_ns, open_door=True, **limits)
    if outcome is not None:  # refused, or at the floor with the door open already
        return Estimate(floor, outcome.message, -1, -1) if outcome.status != SUCCEEDED \
            else Estimate(floor, '', now_ns, now_ns)
    moves = trial._goal is not None and trial._goal.moves  # go_to_floor took the goal
    arrival_ns = trial._segment().end_ns() if moves else now_ns
    return Estimate(floor, '', arrival_ns, trial.door.open(arrival_ns).end_ns)


def reference_controller_estimate(controller, floors, now_ns, **limits):
    """Return the controller's estimates of ``floors`` at ``now_ns``, floor by floor.

    The car's (:func:`reference_estimate`), with arrival now at a floor the measured car
    is level at (only at rest, for a known floor and limits the ratings allow).
    """
    car, measured = controller._car, controller._measured
    estimates = []
    for floor in floors:
        estimate = reference_estimate(car, floor, now_ns, **limits)
        level = None
        if measured is not None and not car.moving(now_ns):
            try:
                resolve_limits(car.ratings, **limits)
            except ValueError:
                pass
            else:
                level = measured.level_at_once(car.floors, floor,
                                               car.reference(now_ns).position)
        if not estimate.error and level:
            estimate = estimate._replace(arrival_ns=now_ns)
        estimates.append(estimate)
    return estimates
