"""A lift car's rated limits and what a request may ask for (pure Python, no ROS).

The car's ratings (rated speed v, acceleration a, jerk j) bind every journey: a request may
ask for gentler limits, never for more. A requested limit of 0 means "the rating". This is
the one place the rule lives; the node's ``~/plan_journey`` uses it, and so should any other
way of starting a journey.
"""

import numbers

from lift_kinematics.plan.journey import LiftLimits

LIMIT_NAMES = ('max_velocity', 'max_acceleration', 'max_jerk')
_UNITS = {'max_velocity': 'm/s', 'max_acceleration': 'm/s^2', 'max_jerk': 'm/s^3'}


def resolve_limits(ratings: LiftLimits, max_velocity: float = 0.0,
                   max_acceleration: float = 0.0, max_jerk: float = 0.0) -> LiftLimits:
    """Return the limits a request asks for, checked against the car's ``ratings``.

    :param ratings: the car's rated limits (LiftLimits)
    :param max_velocity: requested v (m/s); 0 means the rating
    :param max_acceleration: requested a (m/s^2); 0 means the rating
    :param max_jerk: requested j (m/s^3); 0 means the rating
    :return: LiftLimits with each field the request's value, or the rating where it gave 0
    :raises ValueError: naming the field, the value and the rating if a value is above its
        rating, or naming field and value if it is not finite and > 0 (from LiftLimits)
    """
    requested = {'max_velocity': max_velocity, 'max_acceleration': max_acceleration,
                 'max_jerk': max_jerk}
    for name, value in requested.items():
        rating = getattr(ratings, name)
        if isinstance(value, numbers.Real) and value > rating:  # NaN is not > anything
            unit = _UNITS[name]
            raise ValueError(f'{name} {float(value)!r} {unit} is above the rating of this car, '
                             f'{rating!r} {unit} (parameter {name})')
    # LiftLimits names a field that is not a finite number > 0.
    return LiftLimits(**{name: getattr(ratings, name) if value == 0.0 else value
                         for name, value in requested.items()})
