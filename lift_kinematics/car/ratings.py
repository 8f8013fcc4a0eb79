"""A lift car's rated limits and what a request may ask for (pure Python, no ROS).

The car's ratings (rated speed v, acceleration a, jerk j; four jerks j1..j4 and a
deceleration limit b, issue 24) bind every journey: a request may ask for gentler limits,
never for more. A requested limit of 0 means "the rating". This is the one place the rule
lives; the node's ``~/plan_journey``, goals and estimates use it, and so should any other way
of starting a journey.

The four jerks and b (:data:`FOUR_JERK_NAMES`), as ratings (the node's parameters of the same
names): 0 = ``max_jerk`` (a jerk) or ``max_acceleration`` (b), and each jerk at most
``max_jerk``, the car's largest jerk (:func:`rated_limits`). As a request
(:func:`resolve_limits`):

- each field 0 = its rating, and never above it (refused, naming the field);
- the request's ``max_jerk`` (its own, or the rating) caps every jerk: a jerk left 0 is
  ``min(its rating, max_jerk)``, a jerk asked above the request's ``max_jerk`` is refused
  (naming both), so an old client that sends only ``max_jerk`` gets no jerk above it;
- ``max_deceleration`` left 0 is the rating b where the car rates one, else it is the
  request's ``max_acceleration``, as an unrated b is the acceleration limit.
"""

import numbers
from typing import Mapping

from lift_kinematics.plan.journey import FOUR_JERK_FIELDS, LiftLimits

LIMIT_NAMES = ('max_velocity', 'max_acceleration', 'max_jerk')
# The four jerks and the deceleration limit: ratings and request fields of these names.
FOUR_JERK_NAMES = (*FOUR_JERK_FIELDS, 'max_deceleration')
RATING_NAMES = LIMIT_NAMES + FOUR_JERK_NAMES  # every limit of a request, every rating
_UNITS = {'max_velocity': 'm/s', 'max_acceleration': 'm/s^2', 'max_jerk': 'm/s^3',
          'max_deceleration': 'm/s^2', **dict.fromkeys(FOUR_JERK_FIELDS, 'm/s^3')}


def rated_limits(values: Mapping[str, float]) -> LiftLimits:
    """Return the car's ratings from the node's parameters of :data:`RATING_NAMES`.

    :param values: {name: value}; a four-jerk name left out or 0 is ``max_jerk`` (a jerk) or
        ``max_acceleration`` (``max_deceleration``)
    :raises ValueError: naming the field: a value not finite and > 0 (from LiftLimits), or a
        jerk above ``max_jerk``
    """
    given = {name: values.get(name, 0.0) for name in FOUR_JERK_NAMES}
    limits = LiftLimits(**{name: values[name] for name in LIMIT_NAMES},
                        **{name: value for name, value in given.items() if value != 0.0})
    for name in FOUR_JERK_FIELDS:
        value = given[name]
        if isinstance(value, numbers.Real) and value > limits.max_jerk:
            raise ValueError(f'{name} {float(value)!r} m/s^3 is above max_jerk '
                             f'{limits.max_jerk!r} m/s^3, the largest jerk of this car (raise '
                             f'max_jerk first, or set {name} 0 for max_jerk)')
    return limits


def rating_of(ratings: LiftLimits, name: str) -> float:
    """Return the rating ``name`` of ``ratings`` as a number: an unset jerk or b resolved."""
    if name in FOUR_JERK_FIELDS:
        return ratings.jerks[FOUR_JERK_FIELDS.index(name)]
    return ratings.deceleration if name == 'max_deceleration' else getattr(ratings, name)


def limit_values(limits: LiftLimits) -> dict[str, float]:
    """Return {name: value} of every limit of :data:`RATING_NAMES`, each resolved (no None)."""
    return {name: rating_of(limits, name) for name in RATING_NAMES}


def four_jerk_fields(limits: LiftLimits) -> dict[str, float]:
    """Return {name: value} of :data:`FOUR_JERK_NAMES` as ``limits`` use them (each resolved)."""
    return {name: rating_of(limits, name) for name in FOUR_JERK_NAMES}


def resolve_limits(ratings: LiftLimits, max_velocity: float = 0.0,
                   max_acceleration: float = 0.0, max_jerk: float = 0.0,
                   jerk_start: float = 0.0, jerk_end_accel: float = 0.0,
                   jerk_start_decel: float = 0.0, jerk_stop: float = 0.0,
                   max_deceleration: float = 0.0) -> LiftLimits:
    """Return the limits a request asks for, checked against the car's ``ratings``.

    :param ratings: the car's rated limits (LiftLimits)
    :param max_velocity: requested v (m/s); 0 means the rating
    :param max_acceleration: requested a (m/s^2); 0 means the rating
    :param max_jerk: requested j (m/s^3); 0 means the rating; it caps the four jerks
    :param jerk_start: requested j1 (m/s^3); 0: the rating, capped at the request's j
    :param jerk_end_accel: requested j2 (m/s^3), as jerk_start
    :param jerk_start_decel: requested j3 (m/s^3), as jerk_start
    :param jerk_stop: requested j4 (m/s^3), as jerk_start
    :param max_deceleration: requested b (m/s^2); 0: the rating b, or with none rated the
        request's a
    :return: LiftLimits of the request (see the module docstring for the rule)
    :raises ValueError: naming the field, the value and the rating if a value is above its
        rating, a jerk above the request's max_jerk, or a field and value that is not
        finite and > 0 (from LiftLimits)
    """
    requested = {'max_velocity': max_velocity, 'max_acceleration': max_acceleration,
                 'max_jerk': max_jerk, 'jerk_start': jerk_start,
                 'jerk_end_accel': jerk_end_accel, 'jerk_start_decel': jerk_start_decel,
                 'jerk_stop': jerk_stop, 'max_deceleration': max_deceleration}
    for name, value in requested.items():
        if value is None:  # LiftLimits would take None for "unset"
            raise ValueError(f'{name} must be a real number, got None')
        rating = rating_of(ratings, name)
        if isinstance(value, numbers.Real) and value > rating:  # NaN is not > anything
            unit = _UNITS[name]
            raise ValueError(f'{name} {float(value)!r} {unit} is above the rating of this car, '
                             f'{rating!r} {unit} (parameter {name})')
    # LiftLimits names a field that is not a finite number > 0.
    limits = LiftLimits(**{name: getattr(ratings, name) if requested[name] == 0.0
                           else requested[name] for name in LIMIT_NAMES})
    jerk = limits.max_jerk
    fields = {}
    for name in FOUR_JERK_FIELDS:
        value = requested[name]
        if value == 0.0:
            value = min(rating_of(ratings, name), jerk)
        elif isinstance(value, numbers.Real) and value > jerk:
            raise ValueError(f'{name} {float(value)!r} m/s^3 is above this request\'s max_jerk '
                             f'{jerk!r} m/s^3, which caps every jerk')
        fields[name] = value
    asked = requested['max_deceleration']
    # 0: the rated b, or with none rated the request's a (None).
    deceleration = ratings.max_deceleration if asked == 0.0 else asked
    return LiftLimits(limits.max_velocity, limits.max_acceleration, jerk, **fields,
                      max_deceleration=deceleration)
