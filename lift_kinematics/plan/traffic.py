"""Journey-time formulae for lift traffic analysis (Peters, section 4.2), vectorised.

The paper's closed forms, with the condition-B denominator corrected to j*sqrt(a) (the
paper prints sqrt(a*j); README, "Corrections to the paper's text") and the a^2 > v*j regime
added:

- A (d >= v*(a/j + v/a)):      T = d/v + a/j + v/a
- B (2a^3/j^2 <= d < ...):     T = a/j + sqrt(a^3 + 4*d*j^2) / (j*sqrt(a))
- C (d < 2a^3/j^2):            T = (32*d/j)^(1/3)
- a^2 > v*j: A for d >= 2*v*sqrt(v/j) with T = d/v + 2*sqrt(v/j), else C.

CIBSE Guide D recommends adding a start-up delay of 0.2 to 0.5 s for motor start and
deviations from the optimum profile (``start_delay``).

Peters' "Lift performance time" (2012) is a trip's time from the doors starting to close to
the doors open at the next stop: door closing + start delay + flight time - advance door
opening + door opening (``flight_time_table``'s ``performance_time``; the start delay
counted once, inside the journey time).
"""

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from lift_kinematics.plan.door_times import check_door_time
from lift_kinematics.plan.journey import journey_durations, LiftLimits, plan_journey


def _finite_array(name: str, values: object) -> np.ndarray:
    """Return ``values`` as a float64 array, or raise ValueError naming the first bad entry."""
    try:
        array = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as error:
        raise ValueError(f'{name} must be real numbers: {error}') from None
    bad = ~np.isfinite(array)
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        where = f' at index {index[0] if len(index) == 1 else index}' if index else ''
        raise ValueError(f'{name} must be finite, got {float(array[bad].flat[0])!r}{where}')
    return array


def journey_time(distances: ArrayLike, limits: LiftLimits,
                 start_delay: float = 0.0) -> float | np.ndarray:
    """Time-optimal journey time in s for each distance in m (sign ignored).

    Equal to ``plan_journey(d, limits).duration`` (+ the delay) to the float step: the same
    thresholds and formulas, vectorised (:func:`lift_kinematics.plan.journey.journey_durations`).

    :param distances: d, scalar or array in m
    :param limits: a :class:`LiftLimits`
    :param start_delay: s added to every non-zero journey (CIBSE: 0.2 to 0.5 s), >= 0
    :return: float for a scalar, else a float64 array of the same shape
    :raises ValueError: for a non-finite distance or a negative/non-finite start delay
    """
    if not isinstance(limits, LiftLimits):
        raise TypeError(f'limits must be a LiftLimits, got {type(limits).__name__}')
    delay = float(_finite_array('start_delay', start_delay))
    if delay < 0.0:
        raise ValueError(f'start_delay must be >= 0, got {delay!r}')
    given = _finite_array('distances', distances)
    d = np.abs(given.reshape(-1))
    time = journey_durations(d, limits)
    if delay:
        time[d > 0.0] += delay
    if not np.all(np.isfinite(time)):
        index = int(np.argmin(np.isfinite(time)))
        raise ValueError(f'journey of {d[index]!r} m at these limits takes longer than float64 '
                         'can hold')
    return float(time[0]) if given.ndim == 0 else time.reshape(given.shape)


# Most floors a table covers: the table plans every n-floor run, N^2/2 journeys for N floors.
MAX_FLOORS = 1000


class FlightTime(NamedTuple):
    """One row of a flight-time table: the journey over ``floors`` floors."""

    floors: int  # n, floors travelled
    distance: float  # m (mean over all n-floor runs for unequal floor heights)
    journey_time: float  # s, including the start delay (mean over all n-floor runs)
    shortest_time: float  # s, quickest n-floor run (equal to journey_time for equal floors)
    longest_time: float  # s, slowest n-floor run
    condition: str  # 'A', 'B', 'C', or e.g. 'A/B' when the n-floor runs differ
    peak_velocity: float  # m/s, highest peak speed over the n-floor runs
    # s, door closing + journey_time - advance door opening + door opening (Peters 2012)
    performance_time: float


def flight_time_table(limits: LiftLimits, floor_levels: ArrayLike | None = None,
                      interfloor_height: float | None = None, floors: int | None = None,
                      start_delay: float = 0.0, door_close: float = 0.0,
                      door_open: float = 0.0, advance_opening: float = 0.0
                      ) -> list[FlightTime]:
    """Journey time, performance time, condition and peak speed of 1, 2, ... N floor runs.

    Give either ``floor_levels`` (m, ascending, one per floor) or ``interfloor_height`` (m)
    with ``floors`` (N, the number of floors to run over). For unequal floor heights every
    n-floor run (floor i to i+n) is planned and the row gives their mean, shortest and
    longest time.

    :param start_delay: s added to every journey time (CIBSE: 0.2 to 0.5 s), >= 0
    :param door_close: door closing time in s (the door's ``door_close_time``, typically
        :data:`lift_kinematics.plan.defaults.DOOR_CLOSE_TIME`), 0 to
        :data:`lift_kinematics.plan.door_times.MAX_DOOR_TIME`
    :param door_open: door opening time in s (``door_open_time``, typically
        :data:`lift_kinematics.plan.defaults.DOOR_OPEN_TIME`), 0 to MAX_DOOR_TIME
    :param advance_opening: s before the car stops that the doors start to open, 0 to
        MAX_DOOR_TIME and no longer than any run's journey time
    :return: list of :class:`FlightTime`, one per n = 1..N
    :raises ValueError: for a missing, non-finite, negative (non-positive for heights) or
        non-ascending input, or an advance opening longer than a run
    :raises TypeError: for a door time that is not a real number
    """
    door_close = check_door_time('door_close', door_close)
    door_open = check_door_time('door_open', door_open)
    advance_opening = check_door_time('advance_opening', advance_opening)
    if (floor_levels is None) == (interfloor_height is None):
        raise ValueError('give either floor_levels or interfloor_height (with floors)')
    if floor_levels is None:
        height = float(_finite_array('interfloor_height', interfloor_height))
        if height <= 0.0:
            raise ValueError(f'interfloor_height must be > 0, got {height!r}')
        if (isinstance(floors, bool) or not isinstance(floors, (int, np.integer))
                or not 1 <= floors <= MAX_FLOORS):
            raise ValueError(f'floors must be a whole number from 1 to {MAX_FLOORS}, '
                             f'got {floors!r}')
        levels = height * np.arange(int(floors) + 1, dtype=np.float64)
    else:
        if floors is not None:
            raise ValueError('floors goes with interfloor_height, not floor_levels')
        levels = _finite_array('floor_levels', floor_levels)
        if levels.ndim != 1 or not 2 <= levels.size <= MAX_FLOORS + 1:
            raise ValueError(f'floor_levels needs 2 to {MAX_FLOORS + 1} levels in a flat list')
        if np.any(np.diff(levels) <= 0.0):
            raise ValueError('floor_levels must be strictly ascending')
    rows = []
    for n in range(1, levels.size):
        distances = levels[n:] - levels[:-n]
        times = np.atleast_1d(journey_time(distances, limits, start_delay))
        journeys = [plan_journey(d, limits) for d in distances]
        conditions = sorted({journey.condition for journey in journeys})
        if advance_opening > times.min():
            raise ValueError(f'advance_opening {advance_opening!r} s is longer than the '
                             f'{n}-floor journey time {float(times.min()):.6g} s')
        mean_time = float(times.mean())
        rows.append(FlightTime(n, float(distances.mean()), mean_time,
                               float(times.min()), float(times.max()), '/'.join(conditions),
                               max(journey.peak_velocity for journey in journeys),
                               door_close + mean_time - advance_opening + door_open))
    return rows
