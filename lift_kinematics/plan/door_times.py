"""Door times (s) as the library takes them: validated once, for traffic tables and the car.

The door's motion itself (CLOSED, OPENING, OPEN, CLOSING at exact instants) is the car's:
:mod:`lift_kinematics.car.door`.
"""

import math
import numbers

# Longest door time accepted (s): no lift door takes an hour, and it keeps every instant the
# door computes far inside the int64 nanoseconds of a ROS clock.
MAX_DOOR_TIME = 3600.0


def check_door_time(name: str, value: object) -> float:
    """Return a door time in s as a float: finite, 0 to MAX_DOOR_TIME.

    :param name: the parameter's name, for the error
    :raises TypeError: for a bool or anything not a real number
    :raises ValueError: for NaN, an infinity, a negative time or one above MAX_DOOR_TIME
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f'{name} must be a number of seconds, got {value!r} '
                        f'({type(value).__name__})')
    try:
        value = float(value)
    except OverflowError:
        raise ValueError(f'{name} must be at most {MAX_DOOR_TIME:g} s, got {value!r}') from None
    if not math.isfinite(value):
        raise ValueError(f'{name} must be finite, got {value!r}')
    if value < 0.0:
        raise ValueError(f'{name} must be >= 0, got {value!r}')
    if value > MAX_DOOR_TIME:
        raise ValueError(f'{name} must be at most {MAX_DOOR_TIME:g} s, got {value!r}')
    return value
