"""With the four jerks and the deceleration limit unset or equal, every result is today's.

Today's results are those of c8ce3c7 (before issue 24): a digest of every float that
plan_journey (fields, samples at switch times and on a grid), journey_time,
flight_time_table, plan_move, plan_stop, stopping_position and arrival_times return over
seeded random limit sets, distances (every threshold and one float step either side) and
moving states. The digest was recorded by running this file's ``_outputs`` on c8ce3c7's
library; any change of any bit in any of those results changes it.
"""

import hashlib
import math

from lift_kinematics import (arrival_times, flight_time_table, journey_time, LiftLimits,
                             MotionState, plan_journey, plan_move, plan_stop, stopping_position)
import numpy as np
import pytest

from support.motion_cases import interior_states

# sha256 of _outputs(LiftLimits(v, a, j)) as c8ce3c7 computes it.
TODAY = 'dafccdd5fd5a7834c22ed24d9c63771f73fd2e7100cbffec0176103484911f5c'
LIMIT_SETS = 40
DISTANCES = 40  # random, per limit set, besides the thresholds and their neighbours
STATES = 12  # moving states per limit set


def _limit_sets():
    """(v, a, j) over a^2 <= v*j and a^2 > v*j (slow lifts), seeded."""
    rng = np.random.default_rng(20261225)
    return [(float(rng.uniform(0.1, 10.0)), float(rng.uniform(0.1, 2.5)),
             float(rng.uniform(0.1, 4.0))) for _ in range(LIMIT_SETS)]


def _outputs(make_limits):
    """Every float of today's calls for ``make_limits(v, a, j)``, as one bytes string."""
    out = []
    rng = np.random.default_rng(24)
    for v, a, j in _limit_sets():
        limits = make_limits(v, a, j)
        thresholds = [limits.full_speed_distance, limits.full_acceleration_distance]
        distances = [0.0]
        for value in thresholds:
            distances += [math.nextafter(value, -math.inf), value, math.nextafter(value, math.inf)]
        distances += (10.0 ** rng.uniform(-4.0, 3.0, DISTANCES)).tolist()
        distances += [-d for d in distances]
        for d in distances:
            journey = plan_journey(d, limits)
            out.append([journey.distance, journey.jerk_time, journey.constant_acceleration_time,
                        journey.cruise_time, journey.peak_acceleration, journey.peak_velocity,
                        journey.duration, float(ord(journey.condition))])
            grid = np.linspace(-0.1, journey.duration + 0.1, 37)
            times = np.concatenate([journey.switch_times, grid])
            out.extend(journey.sample(times)[1:])
        out.append(np.atleast_1d(journey_time(distances, limits, start_delay=0.3)))
        for row in flight_time_table(limits, floor_levels=np.cumsum(rng.uniform(2.5, 6.0, 9)),
                                     start_delay=0.2, door_close=2.0, door_open=1.5,
                                     advance_opening=0.1):
            out.append([row.distance, row.journey_time, row.shortest_time, row.longest_time,
                        row.peak_velocity, row.performance_time, *map(ord, row.condition)])
        states = interior_states(rng, limits, STATES)
        targets = rng.uniform(-60.0, 60.0, STATES)
        for state, target in zip(states, targets.tolist()):
            for motion in (plan_move(state, target, limits), plan_stop(state, limits)):
                out.append([motion.duration, motion.end_position, *motion.switch_times])
                out.extend(motion.sample(np.linspace(0.0, motion.duration, 23))[1:])
        p, v0, a0 = (np.array(x) for x in zip(*states))
        out.append(stopping_position(MotionState(p, v0, a0), limits))
        arrivals = arrival_times(MotionState(p[:, None], v0[:, None], a0[:, None]),
                                 targets, limits, shaft=(-55.0, 55.0))
        out.extend([arrivals.duration, arrivals.lowest, arrivals.highest,
                    arrivals.leaves_shaft.astype(float)])
    return b''.join(np.asarray(x, dtype=np.float64).tobytes() for x in out)


def _digest(make_limits):
    return hashlib.sha256(_outputs(make_limits)).hexdigest()


@pytest.mark.parametrize('make_limits', [
    LiftLimits,
    lambda v, a, j: LiftLimits(v, a, j, jerk_start=j, jerk_end_accel=j, jerk_start_decel=j,
                               jerk_stop=j, max_deceleration=a),
    lambda v, a, j: LiftLimits(v, a, j, jerk_stop=j, max_deceleration=a),
], ids=['unset', 'all-equal', 'some-equal'])
def test_results_are_todays_to_the_bit(make_limits):
    """Unset, or set equal to the single jerk and the acceleration: c8ce3c7's every bit."""
    assert _digest(make_limits) == TODAY
